"""Least-squares identification of the base parameters from sampled trajectories.

Stacking the regressor over N samples, τ_k = Y_B(θ_k, θ̇_k, θ̈_k) β + ρ_k gives

    [τ_1; ...; τ_N] = W β + ρ,   W = [Y_B(1); ...; Y_B(N)]   (N·n x b),

and β̂ = argmin ‖Σ^-½ (W β - τ)‖ with Σ = diag of the joints' noise variances σ_j². Its
covariance is (Wᵀ Σ⁻¹ W)⁻¹ when σ_j are known; otherwise σ² = ‖ρ‖² / (N n - b) (one noise
for all joints), or, with noise="joints", Gautier's two steps: ordinary least squares,
σ_j² = ‖ρ_j‖² / (N - b / n) from joint j's residuals, then the weighted fit.
"""

from dataclasses import dataclass

import numpy as np

from ..descriptions.symbols import MAGNITUDE
from ..errors import SerialdynError, describe
from ..evaluation.numeric import as_states


@dataclass(frozen=True)
class Estimate:
    """β̂ with its standard deviations; condition: the 2-norm condition number of the
    stacked (weighted) regressor; noise: the σ_j used (given or estimated); residual: the
    rms torque error per joint (sd.identify_energy: the rms energy error of its windows, (1,))."""

    names: tuple
    values: np.ndarray
    std: np.ndarray
    covariance: np.ndarray
    condition: float
    noise: np.ndarray
    residual: np.ndarray


def identify(base, theta, dtheta, ddtheta, tau, noise=None):
    """β̂ from N samples (θ, θ̇, θ̈, τ; arrays N x n) for ``base`` (reg.base, or a Regressor,
    whose base is used). noise: None (one unknown σ for all joints), "joints" (one unknown σ_j
    per joint, Gautier's two steps) or n known standard deviations σ_j."""
    base = base_of(base)
    n, b = base.regressor.n, base.b
    samples = sampled(n, (("theta", theta), ("dtheta", dtheta), ("ddtheta", ddtheta), ("tau", tau)))
    count = samples[0].shape[0]
    if count * n < b:
        raise SerialdynError(f"theta: {count} samples of {n} joints for {b} base parameters; expected at least "
                             f"{-(-b // n)} samples")
    W, y = base.evaluate(*samples[:3]), samples[3].reshape(-1)
    sigma = joint_noise(noise, n)
    if isinstance(sigma, str):
        first = weighted_fit(W, y, np.ones(n), n)
        sigma = np.sqrt(np.sum(first[2].reshape(count, n) ** 2, axis=0) / (count - b / n))
        # A joint fitted exactly (noise-free or zero torques) weighs as round-off, not 1/tiny,
        # which overflowed W / σ
        floor = np.finfo(float).eps * max(sigma.max(), np.abs(y).max())
        sigma = np.maximum(sigma, floor) if floor > 0 else np.ones(n)
    known = sigma is not None
    beta, covariance, residual, condition = weighted_fit(W, y, np.ones(n) if sigma is None else sigma, n)
    if not known:
        variance = residual @ residual / max(count * n - b, 1)
        covariance, sigma = covariance * variance, np.full(n, np.sqrt(variance))
    rms = np.sqrt(np.mean(residual.reshape(count, n) ** 2, axis=0))
    return Estimate(base.names, beta, np.sqrt(np.diag(covariance)), covariance, condition, sigma, rms)


def base_of(base):
    """reg.base, or a Regressor's base, checked."""
    base = getattr(base, "base", base)
    if not hasattr(base, "K") or not hasattr(base, "evaluate"):
        raise SerialdynError(f"base: {describe(base)} is not base parameters; expected reg.base or sd.regressor(eom)")
    return base


def sampled(n, fields):
    """The (field, value) pairs as arrays N x n, as many samples each as the first."""
    samples = [as_states(x, n, field)[0].reshape(-1, n) for field, x in fields]
    count = samples[0].shape[0]
    for (field, _), array in zip(fields[1:], samples[1:]):
        if array.shape[0] != count:
            raise SerialdynError(f"{field}: {array.shape[0]} samples where {fields[0][0]} has {count}; "
                                 f"expected {count}")
    return samples


def joint_noise(noise, n):
    """None, "joints", or the n positive σ_j as an array."""
    if noise is None or (isinstance(noise, str) and noise == "joints"):
        return noise
    try:
        sigma = np.asarray(noise, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        sigma = None
    # Bounded as a description's numbers, so that the weights 1/σ_j and the covariance stay finite.
    if sigma is None or sigma.shape != (n,) or not np.all((1 / MAGNITUDE <= sigma) & (sigma <= MAGNITUDE)):
        raise SerialdynError(f"noise: {describe(noise)} is not a noise model; expected None, \"joints\" or "
                             f"{n} positive standard deviations from {1 / MAGNITUDE:g} to {MAGNITUDE:g}")
    return sigma


def weighted_fit(W, y, sigma, n):
    """row_fit with the rows of joint j divided by σ_j."""
    return row_fit(W, y, np.tile(1.0 / sigma, W.shape[0] // n))


def row_fit(W, y, weights):
    """(β̂, (W̃ᵀ W̃)⁻¹, the residual y - W β̂, cond W̃), W̃ = W with row k times weights_k.

    By the SVD of W̃ = U S Vᵀ: β̂ = V S⁻¹ Uᵀ ỹ and (W̃ᵀ W̃)⁻¹ = V S⁻² Vᵀ.
    """
    U, s, Vt = np.linalg.svd(W * weights[:, None], full_matrices=False)
    if s[-1] <= s[0] * 1e-14:
        raise SerialdynError(f"theta: the samples do not excite every base parameter (condition number "
                             f"{s[0] / max(s[-1], 1e-300):.1e}); expected a richer trajectory")
    beta = Vt.T @ ((U.T @ (y * weights)) / s)
    covariance = (Vt.T / s ** 2) @ Vt
    return beta, covariance, y - W @ beta, float(s[0] / s[-1])
