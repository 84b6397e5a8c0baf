"""Operational-space quantities from numbers: Λ = (J I⁻¹ Jᵀ)⁻¹ and its bias, for one state
or a stack of states (numpy's batched linear algebra), refusing where J loses rank."""

import numbers

import numpy as np

from ..errors import SerialdynError, describe

# J I⁻¹ Jᵀ whose condition number exceeds this has lost rank to round-off.
RANK_CONDITION = 1e10


def task_rows(rows, field="rows"):
    """The rows of [ω; v] a task uses (all six by default), as an index list."""
    if rows is None:
        return list(range(6))
    chosen = list(rows) if isinstance(rows, (list, tuple, range, np.ndarray)) else None
    if not chosen or any(not isinstance(r, numbers.Integral) or isinstance(r, bool) or not 0 <= r < 6
                         for r in chosen) or len(set(chosen)) != len(chosen):
        raise SerialdynError(f"{field}: {describe(rows)}; expected distinct row indices 0..5 of [ω; v]")
    return [int(r) for r in chosen]


def inverse_inertia_times(inertia, matrix):
    """I⁻¹ M by Cholesky, for stacks of states: I is (..., n, n), M (..., n, k); an error
    where I is not positive definite (a massless tip body)."""
    try:
        factor = np.linalg.cholesky(inertia)
    except np.linalg.LinAlgError:
        raise SerialdynError("theta: I(theta) is not positive definite here, so J I⁻¹ Jᵀ is undefined; expected "
                             "a chain (and params) in which every joint moves some mass or rotational inertia") from None
    return np.linalg.solve(np.swapaxes(factor, -1, -2), np.linalg.solve(factor, matrix))


def operational_space_inertia(jacobian, inertia, damping=0.0):
    """Λ = (J I⁻¹ Jᵀ + λ² 1)⁻¹, with λ = ``damping``; an error where λ = 0 and J has lost rank."""
    inverse = jacobian @ inverse_inertia_times(inertia, np.swapaxes(jacobian, -1, -2))
    if damping:
        inverse = inverse + damping ** 2 * np.eye(inverse.shape[-1])
    condition = np.linalg.cond(inverse)
    if np.any(~(condition < RANK_CONDITION)):
        worst = float(np.max(condition))
        raise SerialdynError(
            f"jacobian: J I⁻¹ Jᵀ{' + λ²1' if damping else ''} has condition number {worst:.3g} here (J has lost "
            "rank: a singular pose, or more task rows than joints); expected rows= naming fewer task directions, "
            "or a damping= that lifts it"
        )
    return np.linalg.inv(inverse)


def operational_space_bias(lam, jacobian, inertia, bias, jacobian_dot_dtheta):
    """μ = Λ (J I⁻¹ b − J̇ θ̇), so that Λ ẍ + μ = F with b = h − ½γ + ∂V/∂θ + friction
    and F the task wrench (τ = Jᵀ F)."""
    accel = (jacobian @ inverse_inertia_times(inertia, bias[..., None]))[..., 0] - jacobian_dot_dtheta
    return (lam @ accel[..., None])[..., 0]
