"""Physically consistent standard parameters from an estimate of the base parameters.

A body's ten parameters are those of a rigid body (a non-negative mass density) exactly
when its pseudo-inertia is positive semidefinite (Wensing, Kim and Slotine, 2017):

    P = [[Σ, h], [hᵀ, m]],   Σ = ½ tr(J) 1 - J   (J the inertia about the frame's origin),

which holds for P = U Uᵀ with U upper triangular. The log-Cholesky parametrisation
(Rucker and Wensing, 2022) writes U from ten free numbers,

    U = e^α [[e^d1, s12, s13, t1], [0, e^d2, s23, t2], [0, 0, e^d3, t3], [0, 0, 0, 1]],

so every choice is a physical body (with m = e^2α > 0). The standard parameters π(x) are
then fitted to the base parameters' estimate by CasADi's IPOPT,

    min (K π(x) - β̂)ᵀ cov(β̂)⁻¹ (K π(x) - β̂) + w Σ_k ((π_k(x) - π⁰_k) / s_k)²,

a Mahalanobis distance to the estimate, plus a small pull (weight w) towards a prior π⁰
(CAD values) that fixes the directions the data cannot see, s_k the prior's scale; the
joints' friction and armature bounded below by 0.
"""

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..descriptions.symbols import MAGNITUDE
from ..errors import SerialdynError, checked_count, describe
from .base import BaseParameters
from .estimation import Estimate

JOINT_KEYS = ("FV", "FC", "IA")


@dataclass(frozen=True)
class PhysicalParameters:
    """π: the standard parameters (p,), each body's pseudo-inertia positive definite;
    beta: K π; distance: the Mahalanobis distance of K π from β̂ (about √b when the fit is
    as good as the estimate's uncertainty allows); status: IPOPT's return status (a body
    driven to the boundary P ⪰ 0, as a prior outside it drives it, sends log-Cholesky
    numbers towards -∞ and may end at the iteration limit with the fit done)."""

    names: tuple
    values: np.ndarray
    beta: np.ndarray
    distance: float
    status: str


def pseudo_inertia(pi_body):
    """P (4 x 4) of a body's ten standard parameters (numpy or SX)."""
    lib = ca if isinstance(pi_body, ca.SX) else np
    m, h = pi_body[0], pi_body[1:4]
    xx, xy, yy, xz, yz, zz = (pi_body[k] for k in range(4, 10))
    J = [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]
    half = 0.5 * (xx + yy + zz)
    rows = [[(half if r == c else 0) - J[r][c] for c in range(3)] + [h[r]] for r in range(3)] + [[h[0], h[1], h[2], m]]
    return ca.blockcat(rows) if lib is ca else np.array(rows, dtype=float)


def body_from_cholesky(x):
    """π of one body from its ten log-Cholesky numbers x = (α, d1, d2, d3, s12, s23, s13, t1, t2, t3)."""
    alpha, d1, d2, d3, s12, s23, s13, t1, t2, t3 = (x[k] for k in range(10))
    U = ca.exp(alpha) * ca.blockcat([[ca.exp(d1), s12, s13, t1], [0, ca.exp(d2), s23, t2],
                                     [0, 0, ca.exp(d3), t3], [0, 0, 0, 1]])
    P = U @ U.T
    sigma, h, m = P[:3, :3], P[:3, 3], P[3, 3]
    J = ca.trace(sigma) * ca.SX.eye(3) - sigma
    return ca.vertcat(m, h, J[0, 0], J[0, 1], J[1, 1], J[0, 2], J[1, 2], J[2, 2])


def cholesky_of_body(pi_body, floor):
    """The log-Cholesky numbers of a body (its pseudo-inertia raised to at least ``floor``
    times the identity, so that massless or flat bodies start inside)."""
    P = pseudo_inertia(pi_body)
    P = P + max(floor - np.linalg.eigvalsh(P).min(), 0.0) * np.eye(4)
    flip = np.eye(4)[::-1]
    U = flip @ np.linalg.cholesky(flip @ P @ flip) @ flip    # upper triangular, P = U Uᵀ
    scale = U[3, 3]
    V = U / scale
    return np.array([np.log(scale), *np.log(np.diag(V)[:3]), V[0, 1], V[1, 2], V[0, 2], V[0, 3], V[1, 3], V[2, 3]])


def physical_parameters(estimate, base, prior=None, weight=1e-6, iterations=500):
    """A physically consistent π reproducing ``estimate`` (sd.identify's) of ``base``.

    prior: standard parameters to pull the unidentifiable directions towards (default: the
    chain's own, reg.values); weight: that pull's weight against the data's."""
    if not isinstance(base, BaseParameters):
        raise SerialdynError(f"base: {describe(base)} is not base parameters; expected reg.base")
    if not isinstance(estimate, Estimate) or estimate.names != base.names:
        raise SerialdynError(f"estimate: {describe(estimate)} is not an estimate of these base parameters; "
                             "expected sd.identify(base, ...) of the same base")
    reg = base.regressor
    n, p = reg.n, reg.p
    try:
        prior = reg.values if prior is None else np.asarray(prior, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        prior = np.asarray(None)
    if prior.shape != (p,) or not np.all(np.abs(prior) <= MAGNITUDE):
        raise SerialdynError(f"prior: {describe(prior)} is not a set of standard parameters; expected {p} finite "
                             f"numbers of magnitude at most {MAGNITUDE:g}")
    checked_count(iterations, "iterations", 1)
    if not (isinstance(weight, (int, float)) and np.isfinite(weight) and weight > 0):
        raise SerialdynError(f"weight: {describe(weight)} is not a weight; expected a positive number")
    joint = [k for k, name in enumerate(reg.names) if name.rstrip("0123456789") in JOINT_KEYS]
    x_body, x_joint = ca.SX.sym("x", 10 * n), ca.SX.sym("f", len(joint))
    pieces = [body_from_cholesky(x_body[10 * i:10 * i + 10]) for i in range(n)]
    pi = ca.vertcat(*pieces, x_joint)
    information = np.linalg.inv(estimate.covariance)
    gap = ca.mtimes(ca.DM(base.K), pi) - estimate.values
    scale = np.maximum(np.abs(prior), 1e-3 * np.abs(prior).max())
    pull = (pi - prior) / scale
    objective = ca.bilin(ca.DM(information), gap, gap) + weight * ca.sumsqr(pull) * base.b
    floor = 1e-6 * max(np.abs(prior[:10 * n]).max(), 1e-12)
    start = np.concatenate([cholesky_of_body(prior[10 * i:10 * i + 10], floor) for i in range(n)]
                           + [np.maximum(prior[joint], 0.0)])
    x = ca.vertcat(x_body, x_joint)
    solver = ca.nlpsol("physical", "ipopt", {"x": x, "f": objective},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.max_iter": iterations, "ipopt.sb": "yes"})
    lbx = np.concatenate([np.full(10 * n, -np.inf), np.zeros(len(joint))])
    solution = solver(x0=start, lbx=lbx)
    values = np.array(ca.Function("pi", [x], [pi])(solution["x"])).reshape(-1)
    beta = base.K @ values
    distance = float(np.sqrt((beta - estimate.values) @ information @ (beta - estimate.values)))
    return PhysicalParameters(reg.names, values, beta, distance, solver.stats()["return_status"])
