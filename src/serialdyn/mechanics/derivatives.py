"""Partial derivatives of the inverse and forward dynamics, for optimal control.

Differentiating the Euler–Lagrange form τ = I(θ) θ̈ + h - ½ γ + ∂V/∂θ + friction(θ̇):

    ∂τ/∂θ  = ∂(I θ̈)/∂θ + ∂(h - ½ γ)/∂θ + ∂²V/∂θ²       (friction depends on θ̇ alone)
    ∂τ/∂θ̇ = ∂(h - ½ γ)/∂θ̇ + ∂friction/∂θ̇ = 2 C + diag(b)
    ∂τ/∂θ̈ = I

(h - ½ γ = C θ̇ is quadratic in θ̇ with Christoffel symbols symmetric in their two velocity
indices, hence the 2 C; see newton_euler.coriolis_matrix). The forward dynamics
θ̈ = FD(θ, θ̇, τ) is defined by τ(θ, θ̇, FD(θ, θ̇, τ)) = τ; differentiating this identity,

    ∂τ/∂x + I ∂θ̈/∂x = 0   =>   ∂θ̈/∂x = -I⁻¹ ∂τ/∂x at θ̈ = FD(θ, θ̇, τ),  x = θ or θ̇
    I ∂θ̈/∂τ = 1            =>   ∂θ̈/∂τ = I⁻¹

so the forward dynamics' derivatives are the inverse dynamics' ones, solved with the same
Cholesky factor of I that gives θ̈ (Carpentier and Mansard, RSS 2018).

Coulomb friction f sign(θ̇) is constant on each side of θ̇_i = 0, so its derivative is 0
there; at θ̇_i = 0 exactly, where it has none, we take 0 as well (CasADi's derivative of
sign): only the viscous b_i enters ∂τ/∂θ̇.
"""

import casadi as ca

from .linalg import factored_solve


def tau_wrt_theta(tau, theta):
    """∂τ/∂θ = ∂(I θ̈)/∂θ + ∂(h - ½ γ)/∂θ + ∂²V/∂θ², forward mode through τ's expression
    (n directional derivatives, each as cheap as τ)."""
    return ca.jacobian(tau, theta)


def tau_wrt_dtheta(tau, dtheta):
    """∂τ/∂θ̇ = ∂(h - ½ γ)/∂θ̇ + ∂friction/∂θ̇, forward mode through τ's expression."""
    return ca.jacobian(tau, dtheta)


def tau_wrt_dtheta_by_coriolis_matrix(C, friction, dtheta):
    """∂τ/∂θ̇ = 2 C + ∂friction/∂θ̇ = 2 C + diag(b), from a Coriolis matrix C of Christoffel
    symbols."""
    return 2 * C + ca.jacobian(friction, dtheta)


def at_acceleration(expression, ddtheta, value):
    """``expression`` with θ̈ replaced by ``value`` (θ̈ = FD(θ, θ̇, τ) for the forward
    dynamics' derivatives)."""
    return ca.substitute(expression, ddtheta, value)


def ddtheta_wrt(factor, tau_wrt_x):
    """∂θ̈/∂x = -I⁻¹ ∂τ/∂x (∂τ/∂x taken at θ̈ = FD), I = L Lᵀ given as its factor L
    (linalg.cholesky_factor): one pair of triangular solves per column."""
    return -ca.horzcat(*(factored_solve(factor, tau_wrt_x[:, k]) for k in range(tau_wrt_x.shape[1])))


def ddtheta_wrt_tau(factor):
    """∂θ̈/∂τ = I⁻¹, I = L Lᵀ given as its factor L."""
    return -ddtheta_wrt(factor, ca.SX.eye(len(factor)))
