"""The regressor τ = Y π: derivation, base parameters and evaluation, against Pinocchio's
computeJointTorqueRegressor from Python, in one run.

    python benchmarks/regressor.py [--robots panda xarm7 ...] [--states 1000] [--rounds 5]

Per robot of example-robot-data (``sd.from_urdf``, friction columns not asked): the time to
build Y (``sd.regressor``, median of --rounds fresh derivations), its CasADi instruction
count beside that of the π-Jacobian of a Newton–Euler τ written in π (the formulation not
taken), the time of ``reg.base`` and the base count, the base regressor's instruction
count, and the time per state of Y at --states random states: Pinocchio's
computeJointTorqueRegressor called in a Python loop, serialdyn's CasADi (``reg.evaluate``,
one mapped call) and compiled C (``eom.compile().regressor``, one batch call; its columns
include friction and armature, 13 per joint against 10). The two sides' Y are checked equal
first. Python-level times: each includes its interpreter overhead, as a user's script would.
"""

import argparse
import statistics
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin

import serialdyn as sd
from serialdyn.mechanics.crba import Composite, carry
from serialdyn.mechanics.newton_euler import motions

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from pin_oracle import EXAMPLE_ROBOTS, Oracle  # noqa: E402

ROBOTS = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_link7"),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "wrist_3_link"),
    "kinova": ("kinova_description/robots/kinova.urdf", "j2s6s200_link_6"),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", "link7"),
    "z1": ("z1_description/urdf/z1.urdf", "gripperMover"),
}


def jacobian_formulation(eom):
    """Y as ∂τ/∂π of the Newton–Euler τ with π as symbols: the alternative measured."""
    chain, pi = eom.chain, ca.SX.sym("pi", 10 * eom.n)
    moving = motions(chain, eom.theta, eom.dtheta, eom.ddtheta, -chain.gravity)
    moment, force, torques = ca.SX.zeros(3), ca.SX.zeros(3), [None] * eom.n
    for i in reversed(range(eom.n)):
        if i + 1 < eom.n:
            moment, force = carry(moving[i + 1].rotation, moving[i + 1].translation, moment, force)
        p, m = pi[10 * i:10 * i + 10], moving[i]
        J = ca.blockcat([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])
        n_body, f_body = Composite(p[0], p[1:4], J).wrench(m.domega, m.accel)
        moment = moment + n_body + ca.cross(m.omega, J @ m.omega)
        force = force + f_body + ca.cross(m.omega, ca.cross(m.omega, p[1:4]))
        joint = chain.joints[i]
        torques[i] = ca.dot(joint.axis, moment if joint.kind == "revolute" else force)
    return ca.jacobian(ca.vertcat(*torques), pi)


def instructions(eom, expression):
    return ca.Function("f", [eom.theta, eom.dtheta, eom.ddtheta], [expression]).n_instructions()


def median_time(action, rounds):
    times = []
    for _ in range(rounds):
        start = time.perf_counter()
        result = action()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def measure(name, count, rounds):
    path, tip = ROBOTS[name]
    chain = sd.from_urdf(EXAMPLE_ROBOTS / path, tip=tip, snap=0)
    derive_time, (eom, reg) = median_time(lambda: (lambda e: (e, sd.regressor(e)))(sd.derive(chain)), rounds)
    base_time, base = median_time(lambda: sd.regressor(eom).base, rounds)
    oracle = Oracle.from_urdf(EXAMPLE_ROBOTS / path, tip, friction=False)
    rng = np.random.default_rng(1)
    theta, dtheta, ddtheta = (rng.uniform(-s, s, (count, eom.n)) for s in (np.pi, 2.0, 3.0))
    qs = [oracle.q(t) for t in theta]

    def pinocchio():
        return [pin.computeJointTorqueRegressor(oracle.model, oracle.data, q, v, a).copy()
                for q, v, a in zip(qs, dtheta, ddtheta)]

    fast = eom.compile()
    theirs = np.vstack(pinocchio())
    ours = reg.evaluate(theta, dtheta, ddtheta)
    compiled = fast.regressor(theta, dtheta, ddtheta)[:, :10 * eom.n]
    for label, value in (("CasADi", ours), ("C", compiled)):
        error = np.abs(value - theirs).max() / np.abs(theirs).max()
        assert error < 1e-10, f"{name}: {label} Y differs from Pinocchio's by {error:.1e}"
    pin_time = median_time(pinocchio, rounds)[0] / count
    casadi_time = median_time(lambda: reg.evaluate(theta, dtheta, ddtheta), rounds)[0] / count
    c_time = median_time(lambda: fast.regressor(theta, dtheta, ddtheta), rounds)[0] / count
    return dict(robot=name, n=eom.n, derive=derive_time, Y=instructions(eom, reg.Y),
                jacobian=instructions(eom, jacobian_formulation(eom)), base=base_time, b=base.b, p=reg.p,
                base_Y=instructions(eom, base.Y), pinocchio=pin_time, casadi=casadi_time, c=c_time)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=list(ROBOTS), choices=list(ROBOTS))
    parser.add_argument("--states", type=int, default=1000)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    print("| robot | n | Y derived (s) | Y instr. | π-Jacobian instr. | base (s) | b / p | base Y instr. "
          "| Pinocchio (µs/state) | CasADi (µs/state) | C (µs/state) |")
    print("| --- " * 11 + "|")
    for name in args.robots:
        r = measure(name, args.states, args.rounds)
        print(f"| {r['robot']} | {r['n']} | {r['derive']:.3f} | {r['Y']} | {r['jacobian']} | {r['base']:.3f} "
              f"| {r['b']} / {r['p']} | {r['base_Y']} | {1e6 * r['pinocchio']:.1f} | {1e6 * r['casadi']:.1f} "
              f"| {1e6 * r['c']:.2f} |", flush=True)


if __name__ == "__main__":
    main()
