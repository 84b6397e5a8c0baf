"""Periodic excitation trajectories, after Swevers et al. (1997): a finite Fourier series
per joint, with θ, θ̇ and θ̈ analytic,

    θ_j(t)  = q_j + Σ_l a_jl / (ω l) sin(ω l t) - b_jl / (ω l) cos(ω l t)
    θ̇_j(t) = Σ_l a_jl cos(ω l t) + b_jl sin(ω l t)
    θ̈_j(t) = Σ_l -a_jl ω l sin(ω l t) + b_jl ω l cos(ω l t),   ω = 2π / period,

and the coefficients optimised, by CasADi's IPOPT, for the information the samples carry
about β: maximise log det(Wᵀ W) of the base regressor stacked over the samples (D-optimal;
unchanged by the parameters' units, so no scaling is chosen), within joint and velocity
limits at the samples. The condition number of W is reported and usually falls by orders
of magnitude from a random start; minimising it directly is not smooth.

Cost: one SX graph of W over the samples (samples x the base regressor's instructions)
and its b x b Gram matrix; IPOPT with a limited-memory Hessian. A 3-joint arm at 60
samples: about a second; a 7-joint arm at 40: tens of seconds (docs/identification.md).
"""

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import SerialdynError, describe


@dataclass(frozen=True)
class FourierTrajectory:
    """θ(t) as a Fourier series: a, b (n x L coefficients of θ̇), offset q (n), period."""

    a: np.ndarray
    b: np.ndarray
    offset: np.ndarray
    period: float

    def sample(self, t):
        """(θ, θ̇, θ̈) at the times t (a number or finite numbers), each (len(t), n)."""
        try:
            times = np.asarray(t, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            times = None
        if times is None or not times.size or not np.all(np.isfinite(times)):
            raise SerialdynError(f"t: {describe(t)} is not times; expected a finite number or a list of them")
        return _series(times, self.a, self.b, self.offset, self.period, np)


def _series(t, a, b, offset, period, lib):
    """θ, θ̇, θ̈ at times t, each (len(t), n), for numpy (``lib`` np) or CasADi coefficients."""
    dot = (lambda m, v: m @ v) if lib is np else ca.mtimes
    w = 2 * np.pi / period * np.arange(1, a.shape[1] + 1)
    theta, dtheta, ddtheta = [], [], []
    for time in t:
        s, c = np.sin(w * time), np.cos(w * time)
        theta.append(offset + dot(a, s / w) - dot(b, c / w))
        dtheta.append(dot(a, c) + dot(b, s))
        ddtheta.append(dot(b, c * w) - dot(a, s * w))
    if lib is np:
        return np.vstack(theta), np.vstack(dtheta), np.vstack(ddtheta)
    return tuple(ca.horzcat(*rows).T for rows in (theta, dtheta, ddtheta))


def excitation(base, lower, upper, velocity, harmonics=5, period=10.0, samples=60, seed=0, iterations=100):
    """A Fourier trajectory for ``base`` (reg.base) that maximises log det(Wᵀ W) within
    lower <= θ <= upper and |θ̇| <= velocity at ``samples`` times over one period.
    Returns (trajectory, condition number of W at the samples before and after)."""
    n = base.regressor.n
    lower, upper, velocity = (_limits(x, n, field) for x, field in
                              ((lower, "lower"), (upper, "upper"), (velocity, "velocity")))
    if not np.all(upper > lower):
        raise SerialdynError(f"upper: {describe(upper.tolist())} is not above lower {describe(lower.tolist())}; "
                             "expected upper > lower for every joint")
    for field, value, low in (("harmonics", harmonics, 1), ("samples", samples, 2), ("iterations", iterations, 1)):
        checked_count(value, field, low)
    if not (isinstance(period, (int, float)) and np.isfinite(period) and period > 0):
        raise SerialdynError(f"period: {describe(period)} is not a period; expected a positive number of seconds")
    a, b, q = ca.SX.sym("a", n, harmonics), ca.SX.sym("b", n, harmonics), ca.SX.sym("q", n)
    t = np.arange(samples) * period / samples
    theta, dtheta, ddtheta = _series(t, a, b, q, period, ca)
    f = base.function()
    W = ca.vertcat(*(f(theta[k, :].T, dtheta[k, :].T, ddtheta[k, :].T) for k in range(samples)))
    x = ca.vertcat(ca.vec(a), ca.vec(b), q)
    gram = W.T @ W
    objective = -_log_det(gram / samples)
    constraints = ca.vertcat(ca.vec(theta), ca.vec(dtheta))
    lbg = np.concatenate([np.repeat(lower, samples), np.repeat(-velocity, samples)])
    ubg = np.concatenate([np.repeat(upper, samples), np.repeat(velocity, samples)])
    start = _start(np.random.default_rng(seed), n, harmonics, period, lower, upper, velocity)
    solver = ca.nlpsol("excitation", "ipopt", {"x": x, "f": objective, "g": constraints},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.max_iter": iterations,
                        "ipopt.hessian_approximation": "limited-memory", "ipopt.sb": "yes"})
    W_of = ca.Function("W", [x], [W])
    result = np.array(solver(x0=start, lbg=lbg, ubg=ubg)["x"]).reshape(-1)
    before, after = (np.linalg.cond(np.array(W_of(v))) for v in (start, result))
    split = n * harmonics
    trajectory = FourierTrajectory(result[:split].reshape(harmonics, n).T, result[split:2 * split].reshape(harmonics, n).T,
                                   result[2 * split:], float(period))
    return trajectory, before, after


def checked_count(value, field, low):
    """``value`` if it is an integer >= ``low``, else an error naming ``field``."""
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise SerialdynError(f"{field}: {describe(value)} is not a count; expected an integer >= {low}")
    return value


def _log_det(A):
    """log det A = 2 Σ log L_jj for A = L Lᵀ (symmetric positive definite)."""
    n = A.shape[0]
    L = [[None] * n for _ in range(n)]
    total = ca.SX(0)
    for j in range(n):
        d = A[j, j] - sum((L[j][k] ** 2 for k in range(j)), ca.SX(0))
        L[j][j] = ca.sqrt(d)
        total += ca.log(d)
        for i in range(j + 1, n):
            L[i][j] = (A[i, j] - sum((L[i][k] * L[j][k] for k in range(j)), ca.SX(0))) / L[j][j]
    return total


def _start(rng, n, harmonics, period, lower, upper, velocity):
    """Random coefficients that keep θ and θ̇ within the limits: amplitudes split evenly."""
    omega = 2 * np.pi / period
    w = omega * np.arange(1, harmonics + 1)
    reach = np.minimum(0.5 * (upper - lower) / np.sum(1 / w) / np.sqrt(2), velocity / harmonics / np.sqrt(2))
    a = rng.uniform(-0.5, 0.5, (n, harmonics)) * reach[:, None]
    b = rng.uniform(-0.5, 0.5, (n, harmonics)) * reach[:, None]
    return np.concatenate([a.T.reshape(-1), b.T.reshape(-1), 0.5 * (upper + lower)])


def _limits(value, n, field):
    try:
        array = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
    except (TypeError, ValueError):
        array = None
    if array is None or not np.all(np.isfinite(array)):
        raise SerialdynError(f"{field}: {describe(value)} is not a limit; expected a number or {n} numbers")
    if field == "velocity" and not np.all(array > 0):
        raise SerialdynError(f"{field}: {describe(value)} is not a speed limit; expected positive numbers")
    return array
