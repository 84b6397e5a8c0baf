"""The seed's per-body objects and the energies built from them.

    M_i = diag(I_i, m_i 1)    inertia dyad
    W_i = diag(Ω_i, 0)        angular-velocity dyad, Ω_i = [ω_i]x
    μ_i = M_i t_i             momentum screw
    T   = ½ Σ t_iᵀ M_i t_i (+ ½ Σ J_i θ̇_i², the reflected rotor inertias)
    V   = -Σ m_i gᵀ c_i
"""

import casadi as ca

from ..geometry.rotations import skew


def inertia_dyad(body):
    """M_i = [[I_i, 0], [0, m_i 1]]."""
    return ca.diagcat(body.inertia, body.mass * ca.SX.eye(3))


def angular_velocity_dyad(link):
    """W_i = [[Ω_i, 0], [0, 0]]."""
    return ca.diagcat(skew(link.omega), ca.SX.zeros(3, 3))


def momentum(body, link):
    """μ_i = M_i t_i = [I_i ω_i; m_i ċ_i]."""
    return ca.vertcat(body.inertia @ link.omega, body.mass * link.cdot)


def quadratic_form(A, x):
    """xᵀ A x for symmetric A, each square and each product once.

    Differentiating x·(A x) as written gives A x + Aᵀ x, two copies of one vector; squares
    differentiate to a single term, which keeps ∂T/∂θ̇ and all that follows smaller.
    """
    n = x.shape[0]
    total = ca.SX(0)
    for k in range(n):
        total += A[k, k] * x[k] ** 2
        for j in range(k + 1, n):
            if not A[k, j].is_zero():
                total += 2 * A[k, j] * x[k] * x[j]
    return total


def kinetic_energy(chain, links, dtheta):
    """T = ½ Σ t_iᵀ M_i t_i = ½ Σ (ω_iᵀ I_i ω_i + m_i ‖ċ_i‖²), plus the rotors' ½ J_i θ̇_i²."""
    T = ca.SX(0)
    for body, link in zip(chain.bodies, links):
        T += 0.5 * (quadratic_form(body.inertia, link.omega) + body.mass * ca.sumsqr(link.cdot))
    for i, joint in enumerate(chain.joints):
        if not joint.armature.is_zero():
            T += 0.5 * joint.armature * dtheta[i] ** 2
    return T


def potential_energy(chain, links):
    """V = -Σ m_i g · c_i, with c_i the mass centre in the world frame."""
    V = ca.SX(0)
    for body, link in zip(chain.bodies, links):
        V -= body.mass * (link.height + ca.dot(link.gravity, body.com))
    return V


def rayleigh_dissipation(chain, dtheta):
    """D = Σ (½ b_i θ̇_i² + f_i |θ̇_i|), whose gradient ∂D/∂θ̇ is the friction torque.

    The dissipated power is Π^D = θ̇ᵀ ∂D/∂θ̇ = Σ (b_i θ̇_i² + f_i |θ̇_i|), so the seed's
    φ_n = ∂Π^A/∂θ̇ - ∂Π^D/∂θ̇ would double the viscous term; D is the right potential.
    """
    D = ca.SX(0)
    for i, joint in enumerate(chain.joints):
        D += 0.5 * joint.viscous * dtheta[i] ** 2 + joint.coulomb * ca.fabs(dtheta[i])
    return D


def friction_torque(chain, dtheta):
    """∂D/∂θ̇ = b_i θ̇_i + f_i sign(θ̇_i), written out so that sign(0) = 0 exactly."""
    return ca.vertcat(*(j.viscous * dtheta[i] + j.coulomb * ca.sign(dtheta[i])
                        for i, j in enumerate(chain.joints)))
