"""Identification without accelerations: the energy theorem over windows of a trajectory.

The power the actuators supply, Π^A = θ̇ᵀ τ, is stored in H = T + V or dissipated by the
joints' friction, Π^D (the seed's power balance): dH/dt = Π^A - Π^D. Over a window
[t_a, t_b], with H = y_H π and Π^D = y_D π,

    ∫ θ̇ᵀ τ dt = H(t_b) - H(t_a) + ∫ Π^D dt = (Δy_H,B + ∫ y_D,B dt) β,

linear in the base parameters β, with measured θ, θ̇ and τ only (Gautier and Khalil's
energy model). It groups the standard parameters by the same K as τ = Y_B β
(BaseParameters.y_H), and it loses none: if (Δy_H,B + ∫ y_D,B dt) β' vanished on every
motion, θ̇ᵀ Y_B β' would vanish at every state; Y_B β' is the τ of the Lagrangian y_L β',
so its inertia (θ̇ᵀ I' θ̈ = 0 for all θ̇, θ̈), then its Coriolis terms, then its gravity and
friction (of degrees 1, 2 and |·| in θ̇) vanish, Y_B β' = 0 and β' = 0. What the energy
model cannot see is what τ cannot: a column constant in the state (as V's of a body whose
frame origin stays on the first axis), which every difference cancels.

The integrals are by the ``rule`` on the samples (the trapezoid rule, or Simpson's on an
even number of intervals), in windows of ``window`` intervals one after the other; their
error, O(h²) or O(h⁴) in the sampling step h, is what limits noise-free data. With
independent noise of σ_j on joint j's torque, a window's ∫ θ̇ᵀ τ carries the variance
Σ_i w_i² Σ_j θ̇_ij² σ_j² (w_i the rule's weights), and the windows are weighted
by its inverse (neighbours share one end sample, whose small correlation is ignored).
"""

import numpy as np

from ..descriptions.symbols import MAGNITUDE
from ..errors import SerialdynError, checked_count, describe
from .estimation import Estimate, base_of, joint_noise, row_fit, sampled


def identify_energy(base, t, theta, dtheta, tau, window=10, noise=None, rule="trapezoid"):
    """β̂ from N samples (times t, N; θ, θ̇, τ, N x n) without accelerations, by the energy
    theorem over windows of ``window`` sample intervals (samples after the last whole window
    are unused). noise: None (one unknown σ for all joints' torques) or n known σ_j; rule:
    "trapezoid" or "simpson" (an even window). Returns an sd.Estimate whose residual is the
    rms energy residual of the windows, (1,)."""
    base = base_of(base)
    n, b = base.regressor.n, base.b
    theta, dtheta, tau = sampled(n, (("theta", theta), ("dtheta", dtheta), ("tau", tau)))
    times = sample_times(t, theta.shape[0])
    windows = window_weights(times, window_edges(window, theta.shape[0], b, rule), rule)
    sigma = joint_noise(noise, n)
    if isinstance(sigma, str):
        raise SerialdynError(f"noise: {describe(noise)} is not a noise model of energies (a window's residual "
                             f"mixes the joints); expected None or {n} positive standard deviations")
    known = sigma is not None
    sigma = np.ones(n) if sigma is None else sigma
    stored, dissipation = base.energy(theta, dtheta)
    power = np.sum(dtheta * tau, axis=1)
    W = np.array([stored[end] - stored[start] + w @ dissipation[start:end + 1] for start, end, w in windows])
    y = np.array([w @ power[start:end + 1] for start, end, w in windows])
    variance = np.array([np.sum((w[:, None] * dtheta[start:end + 1] * sigma) ** 2) for start, end, w in windows])
    # A window at rest (no power, no noise) weighs like the quietest others, not 1/0.
    variance = np.maximum(variance, 1e-12 * variance.max()) if variance.max() > 0 else np.ones_like(variance)
    beta, covariance, residual, condition = row_fit(W, y, 1 / np.sqrt(variance))
    if not known:
        scale = np.sum(residual ** 2 / variance) / max(len(y) - b, 1)
        covariance, sigma = covariance * scale, np.full(n, np.sqrt(scale))
    rms = np.array([np.sqrt(np.mean(residual ** 2))])
    return Estimate(base.names, beta, np.sqrt(np.diag(covariance)), covariance, condition, sigma, rms)


def sample_times(t, count):
    """t as ``count`` strictly increasing times within ±MAGNITUDE (as the states)."""
    try:
        times = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        times = None
    if (times is None or times.shape != (count,) or not np.all(np.abs(times) <= MAGNITUDE)
            or np.any(np.diff(times) <= 0)):
        raise SerialdynError(f"t: {describe(t)} is not a time line; expected {count} strictly increasing finite "
                             "times, one per sample")
    return times


def window_edges(window, count, b, rule):
    """The sample indices where windows of ``window`` intervals begin and end."""
    if rule not in RULES:
        raise SerialdynError(f"rule: {describe(rule)} is not a quadrature rule; expected one of {list(RULES)}")
    window = checked_count(window, "window", 1)
    if rule == "simpson" and window % 2:
        raise SerialdynError(f"window: {window} is odd; expected an even count of sample intervals for Simpson's rule")
    edges = np.arange(0, count, window)
    if len(edges) - 1 < b:
        raise SerialdynError(f"theta: {count} samples make {max(len(edges) - 1, 0)} windows of {window} intervals "
                             f"for {b} base parameters; expected at least {b * window + 1} samples")
    return edges


def window_weights(times, edges, rule):
    """(start, end, w) per window: ∫ f dt over it ≈ Σ_i w_i f_i on samples start..end."""
    return [(start, end, RULES[rule](times[start:end + 1])) for start, end in zip(edges[:-1], edges[1:])]


def trapezoid(times):
    """The trapezoid rule's weights on the samples at ``times``: error O(h²)."""
    half = 0.5 * np.diff(times)
    weights = np.zeros(len(times))
    weights[:-1] += half
    weights[1:] += half
    return weights


def simpson(times):
    """Composite Simpson's weights on an odd number of samples, pairs of intervals h0, h1 of
    any lengths: (h0 + h1)/6 (2 - h1/h0), (h0 + h1)³/(6 h0 h1), (h0 + h1)/6 (2 - h0/h1),
    h/3, 4h/3, h/3 for equal steps; error O(h⁴)."""
    steps = np.diff(times)
    h0, h1 = steps[0::2], steps[1::2]
    both = h0 + h1
    weights = np.zeros(len(times))
    weights[0:-1:2] += both / 6 * (2 - h1 / h0)
    weights[1::2] += both ** 3 / (6 * h0 * h1)
    weights[2::2] += both / 6 * (2 - h0 / h1)
    return weights


RULES = {"trapezoid": trapezoid, "simpson": simpson}
