"""A minimum-effort point-to-point motion of the Panda, with casadi.Opti and IPOPT.

    pip install example-robot-data      # the Panda's URDF
    python examples/min_effort_panda.py [--intervals 20] [--duration 1.0]

From the "ready" pose at rest to another pose at rest in a fixed time T, minimising
∫ τᵀτ dt. Direct multiple shooting on K intervals of dt = T/K with the torque held on each,
the joints integrated by semi-implicit Euler:

    θ̇_{k+1} = θ̇_k + dt FD(θ_k, θ̇_k, τ_k),   θ_{k+1} = θ_k + dt θ̇_{k+1}

The forward dynamics FD is serialdyn's casadi.Function, and its Jacobian, which IPOPT needs
for the constraints, is serialdyn's "forward_dynamics_derivatives" (∂θ̈/∂θ = -I⁻¹ ∂τ/∂θ at
θ̈ = FD, ∂θ̈/∂θ̇, ∂θ̈/∂τ = I⁻¹), handed to CasADi as the Function's custom Jacobian. The same
problem is then solved with the Jacobian by central finite differences instead, and the
two are compared: iterations, time, optimum. IPOPT approximates the Hessian (L-BFGS) in both,
so that only the first derivatives differ.
"""

import argparse
import importlib.metadata
import time

import casadi as ca
import numpy as np

import serialdyn as sd

READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
GOAL = np.array([0.8, -0.3, -0.4, -1.8, 0.3, 1.9, 0.2])


def panda():
    robots = importlib.metadata.distribution("example-robot-data").locate_file(
        "cmeel.prefix/share/example-robot-data/robots")
    return sd.derive(sd.from_urdf(robots / "panda_description/urdf/panda.urdf", tip="panda_hand"))


def dynamics(eom, jacobian):
    """θ̈ = FD(θ, θ̇, τ) as a casadi.Function whose Jacobian is serialdyn's derivatives
    (``jacobian="serialdyn"``) or central finite differences of FD (``"finite differences"``)."""
    theta, dtheta, tau = eom.theta, eom.dtheta, eom.tau_in
    inputs, names = [theta, dtheta, tau], ["theta", "dtheta", "tau"]
    fd = ca.Function("fd", inputs, [eom.forward_dynamics_expr], names, ["ddtheta"])
    wrt = (eom.function("forward_dynamics_derivatives")(theta, dtheta, tau) if jacobian == "serialdyn"
           else central_differences(fd, eom.n))
    custom = ca.Function("jac_ddtheta", inputs + [ca.SX.sym("out", eom.n)], list(wrt),
                         names + ["out_ddtheta"], [f"jac_ddtheta_{x}" for x in names])
    return ca.Function("ddtheta", inputs, [eom.forward_dynamics_expr], names, ["ddtheta"],
                       {"custom_jacobian": custom, "jac_penalty": 0})


def central_differences(fd, n, step=1e-6):
    """[∂θ̈/∂θ, ∂θ̈/∂θ̇, ∂θ̈/∂τ] as [FD(x + h e_j) - FD(x - h e_j)] / 2h, 6n calls of FD
    (h = 1e-6: about the cube root of the rounding error, relative to the inputs' scale of 1)."""
    x = [fd.sx_in(k) for k in range(3)]
    out = []
    for k in range(3):
        columns = []
        for j in range(n):
            shift = ca.SX.zeros(n)
            shift[j] = step
            plus = fd(*[x[i] + shift if i == k else x[i] for i in range(3)])
            minus = fd(*[x[i] - shift if i == k else x[i] for i in range(3)])
            columns.append((plus - minus) / (2 * step))
        out.append(ca.horzcat(*columns))
    return out


def solve(eom, jacobian, intervals=20, duration=1.0, start=READY, goal=GOAL):
    """{"iterations", "seconds", "cost", "tau", "theta", "status"} of one solve."""
    n, dt = eom.n, duration / intervals
    fd = dynamics(eom, jacobian)
    opti = ca.Opti()
    theta, dtheta, tau = opti.variable(n, intervals + 1), opti.variable(n, intervals + 1), opti.variable(n, intervals)
    for k in range(intervals):
        opti.subject_to(dtheta[:, k + 1] == dtheta[:, k] + dt * fd(theta[:, k], dtheta[:, k], tau[:, k]))
        opti.subject_to(theta[:, k + 1] == theta[:, k] + dt * dtheta[:, k + 1])
    opti.subject_to(theta[:, 0] == start)
    opti.subject_to(dtheta[:, 0] == 0)
    opti.subject_to(theta[:, -1] == goal)
    opti.subject_to(dtheta[:, -1] == 0)
    opti.minimize(dt * ca.sumsqr(tau))
    # A guess that moves in a straight line in joint space, holding the arm against gravity.
    path = np.linspace(start, goal, intervals + 1).T
    opti.set_initial(theta, path)
    opti.set_initial(tau, np.column_stack([eom.evaluate("gravity", theta=q) for q in path[:, :-1].T]))
    opti.solver("ipopt", {"print_time": False},
                {"print_level": 0, "sb": "yes", "hessian_approximation": "limited-memory", "max_iter": 500,
                 "tol": 1e-6})
    begin = time.perf_counter()
    solution = opti.solve()
    seconds = time.perf_counter() - begin
    stats = solution.stats()
    return {"iterations": stats["iter_count"], "seconds": seconds, "status": stats["return_status"],
            "cost": float(solution.value(opti.f)), "tau": solution.value(tau), "theta": solution.value(theta)}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--intervals", type=int, default=20)
    parser.add_argument("--duration", type=float, default=1.0)
    args = parser.parse_args(argv)
    eom = panda()
    results = {}
    for jacobian in ("serialdyn", "finite differences"):
        results[jacobian] = result = solve(eom, jacobian, args.intervals, args.duration)
        print(f"{jacobian:>18}: {result['status']}, {result['iterations']} iterations, "
              f"{result['seconds']:.2f} s, cost {result['cost']:.6f} N²m²s")
    exact, approximate = results["serialdyn"], results["finite differences"]
    print(f"largest torque difference between the two optima: "
          f"{np.max(np.abs(exact['tau'] - approximate['tau'])):.2e} Nm")
    return results


if __name__ == "__main__":
    main()
