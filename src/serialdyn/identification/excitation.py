"""Periodic excitation trajectories, after Swevers et al. (1997): a finite Fourier series
per joint, with θ, θ̇ and θ̈ analytic,

    θ_j(t)  = q_j + Σ_l a_jl / (ω l) sin(ω l t) - b_jl / (ω l) cos(ω l t)
    θ̇_j(t) = Σ_l a_jl cos(ω l t) + b_jl sin(ω l t)
    θ̈_j(t) = Σ_l -a_jl ω l sin(ω l t) + b_jl ω l cos(ω l t),   ω = 2π / period,

and the coefficients optimised, by CasADi's IPOPT, within joint and velocity limits at the
samples, for the base regressor W stacked over the samples by one of two criteria:

- "condition" (the default): its condition number, as Gautier and Khalil (1992) and Swevers
  et al. ask. cond W = (λ_max / λ_min)^½ of A = WᵀW / N is not smooth where eigenvalues
  cross, so a smooth bound is minimised: (tr Aᵏ tr A⁻ᵏ)^(1/2k), between cond W and b^(1/k)
  cond W (k = ``SHARPNESS``).
- "log_det": maximise log det(Wᵀ W) (D-optimal; unchanged by the parameters' units but for a
  constant, so no scaling is chosen).

The condition number of W is reported before and after.

Cost: one SX graph of W over the samples (samples x the base regressor's instructions); the
criterion on its b x b matrix A (condition: as MX, A⁻¹ by a dense solve, A⁴ and A⁻⁴ by two
squarings each; log_det: an SX Cholesky); IPOPT with a limited-memory Hessian. The planar 3R
at 60 samples: 0.5 s by condition, 0.2 s by log_det; the Panda at 30 samples and 30
iterations: 0.5 s and 1.6 s (docs/identification.md).
"""

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import SerialdynError, checked_count, describe

# The power k of the condition number's smooth bound (_log_condition), at most b^(1/k) times
# cond W: 1.66 for the Panda's 57 base parameters at k = 8. A larger k bounds more tightly but
# reached no better a condition number on the Panda (100 iterations: 60, 53, 53 at k = 2, 8, 32;
# 30 iterations: 50 to 91 for k from 2 to 32, 54 at 8): the optimiser's path matters more.
SHARPNESS = 8
# Bounds that keep one call finite in time: the problem grows as samples x harmonics, and
# samples=10**9 had run for more than ten minutes before it was stopped. Published excitation
# designs use 5 to 20 harmonics and some hundreds of samples.
MAX_HARMONICS, MAX_SAMPLES, MAX_ITERATIONS = 50, 2000, 3000   # the last IPOPT's own max_iter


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


def excitation(base, lower, upper, velocity, harmonics=5, period=10.0, samples=60, seed=0, iterations=100,
               criterion="condition"):
    """A Fourier trajectory for ``base`` (reg.base) that minimises the condition number of W
    (criterion "condition", by its smooth bound) or maximises log det(Wᵀ W) ("log_det"), W the
    base regressor at ``samples`` times over one period, within lower <= θ <= upper and
    |θ̇| <= velocity at those times. Returns (trajectory, condition number of W at the
    samples before and after)."""
    n = base.regressor.n
    lower, upper, velocity = (_limits(x, n, field) for x, field in
                              ((lower, "lower"), (upper, "upper"), (velocity, "velocity")))
    if not np.all(upper > lower):
        raise SerialdynError(f"upper: {describe(upper.tolist())} is not above lower {describe(lower.tolist())}; "
                             "expected upper > lower for every joint")
    for field, value, low, high in (("harmonics", harmonics, 1, MAX_HARMONICS), ("samples", samples, 2, MAX_SAMPLES),
                                    ("iterations", iterations, 1, MAX_ITERATIONS)):
        checked_count(value, field, low, high)
    if not (isinstance(criterion, str) and criterion in CRITERIA):
        raise SerialdynError(f"criterion: {describe(criterion)} is not an excitation criterion; expected one of "
                             f"{sorted(CRITERIA)}")
    if not (isinstance(period, (int, float)) and np.isfinite(period) and period > 0):
        raise SerialdynError(f"period: {describe(period)} is not a period; expected a positive number of seconds")
    a, b, q = ca.SX.sym("a", n, harmonics), ca.SX.sym("b", n, harmonics), ca.SX.sym("q", n)
    t = np.arange(samples) * period / samples
    theta, dtheta, ddtheta = _series(t, a, b, q, period, ca)
    f = base.function()
    W = ca.vertcat(*(f(theta[k, :].T, dtheta[k, :].T, ddtheta[k, :].T) for k in range(samples)))
    x = ca.vertcat(ca.vec(a), ca.vec(b), q)
    W_of = ca.Function("W", [x], [W])
    constraints = ca.Function("g", [x], [ca.vertcat(ca.vec(theta), ca.vec(dtheta))])
    lbg = np.concatenate([np.repeat(lower, samples), np.repeat(-velocity, samples)])
    ubg = np.concatenate([np.repeat(upper, samples), np.repeat(velocity, samples)])
    start = _start(np.random.default_rng(seed), n, harmonics, period, lower, upper, velocity)
    X = ca.MX.sym("x", x.numel())
    W_X = W_of(X)
    objective = CRITERIA[criterion](W_X.T @ W_X / samples)
    solver = ca.nlpsol("excitation", "ipopt", {"x": X, "f": objective, "g": constraints(X)},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.max_iter": iterations,
                        "ipopt.hessian_approximation": "limited-memory", "ipopt.sb": "yes"})
    result = np.array(solver(x0=start, lbg=lbg, ubg=ubg)["x"]).reshape(-1)
    before, after = (np.linalg.cond(np.array(W_of(v))) for v in (start, result))
    split = n * harmonics
    trajectory = FourierTrajectory(result[:split].reshape(harmonics, n).T, result[split:2 * split].reshape(harmonics, n).T,
                                   result[2 * split:], float(period))
    return trajectory, before, after


def _log_det(A):
    """log det A = 2 Σ log L_jj for A = L Lᵀ (symmetric positive definite), as SX."""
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


def _log_condition(A):
    """(log tr Aᵏ + log tr A⁻ᵏ) / 2k, k = ``SHARPNESS``, for A = WᵀW / N: the log of a smooth
    bound on cond W. (tr Aᵏ)^(1/k) tends to λ_max from above and (tr A⁻ᵏ)^(-1/k) to λ_min from
    below, each within a factor b^(1/k), so cond W ≤ exp(this) ≤ b^(1/k) cond W."""
    inverse = ca.solve(A, ca.MX.eye(A.shape[0]))
    return (ca.log(_trace_power(A, SHARPNESS)) + ca.log(_trace_power(inverse, SHARPNESS))) / (2 * SHARPNESS)


def _trace_power(A, k):
    """tr Aᵏ of a symmetric A, k a power of 2: A squared until A^(k/2), then ‖A^(k/2)‖_F²."""
    while k > 2:
        A, k = A @ A, k // 2
    return ca.sumsqr(A)


def _negative_log_det(A):
    """-log det A for an MX A, by the SX Cholesky of a b x b symbol (_log_det)."""
    symbol = ca.SX.sym("A", A.shape)
    return -ca.Function("log_det", [symbol], [_log_det(symbol)])(A)


CRITERIA = {"condition": _log_condition, "log_det": _negative_log_det}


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
