"""∂τ/∂θ and ∂τ/∂θ̇ by analytical recursions in the world frame (after Carpentier and
Mansard, RSS 2018, Pinocchio's computeRNEADerivatives), in SX.

Every vector is spatial and on the world's axes at its origin O: a motion m = [ω; v_O], a
force f = [n_O; f], with the products

    m₁ × m₂ = [ω₁ × ω₂; ω₁ × v₂ + v₁ × ω₂],   m ×* f = [ω × n + v × f; ω × f].

Joint k moves along S_k (revolute [z_k; p_k × z_k], prismatic [0; z_k]). Body i moves at
v_i = v_{i-1} + S_i θ̇_i and accelerates at a_i = a_{i-1} + S_i θ̈_i + (v_i × S_i) θ̇_i, with
a_0 = [0; -g] (gravity as an acceleration of the base, as in newton_euler); it needs the
wrench f_i = Y_i a_i + v_i ×* Y_i v_i, and τ_a = S_aᵀ F_a with F_a = Σ_{b ≥ a} f_b.

A change of θ_k moves the bodies b ≥ k rigidly about S_k, and a rigid motion changes a
body's world quantities by the cross product with S_k: the part of ∂F_a/∂θ_k that is
S_k ×* F_a cancels in τ_a against ∂S_a/∂θ_k = S_k × S_a. What remains comes from the
velocity and acceleration of body k-1, which do not move with θ_k (λ = k - 1; ``carries``):

    c_k = v_λ × S_k,   c'_k = a_λ × S_k - c_k × v_λ
    ∂τ_a/∂θ_k  = S_aᵀ (Y_a c'_k + Ẏ_a c_k + c_k ×* H_a)                         k ≤ a
    ∂τ_a/∂θ_k  = S_aᵀ (S_k ×* F_k + Y_k c'_k + Ẏ_k c_k + c_k ×* H_k)            k > a
    ∂τ_a/∂θ̇_k = S_aᵀ (Ẏ_a S_k + 2 Y_a c_k + S_k ×* H_a)                         k ≤ a
    ∂τ_a/∂θ̇_k = S_aᵀ (Ẏ_k S_k + 2 Y_k c_k + S_k ×* H_k)                         k > a

where Y_a, Ẏ_a and H_a sum over the bodies b ≥ a their spatial inertias Y_b, the rates
Ẏ_b = v_b ×* Y_b - Y_b v_b× at which those change, and momenta h_b = Y_b v_b. For k ≤ a the
entries are dot products of vectors of a alone with vectors of k alone (``columns``), so the
n² entries cost two 6-vector dot products each, and the rest is O(n).
"""

from dataclasses import dataclass

import casadi as ca

from ..geometry.rotations import skew
from .crba import Additive, Composite
from .kinematics import joint_placement
from .spatial import symmetric


def motion_cross(m1, m2):
    """m₁ × m₂ of two motions [ω; v]."""
    return ca.vertcat(ca.cross(m1[:3], m2[:3]), ca.cross(m1[:3], m2[3:]) + ca.cross(m1[3:], m2[:3]))


def force_cross(m, f):
    """m ×* f of a motion [ω; v] and a force [n; f]."""
    return ca.vertcat(ca.cross(m[:3], f[:3]) + ca.cross(m[3:], f[3:]), ca.cross(m[:3], f[3:]))


def times(inertia, m):
    """Y m = [J ω + h × v; ω × h + m v] of a spatial inertia (crba.Composite: m, h = m c and J
    about the origin, here the world's) and a motion [ω; v]."""
    return ca.vertcat(*inertia.wrench(m[:3], m[3:]))


@dataclass(frozen=True)
class InertiaRate(Additive):
    """Ẏ = v ×* Y - Y v× of an inertia moving at v = [ω; u]: symmetric, [[A, [p]x], [-[p]x, 0]]
    with A = [ω]x J - J [ω]x - ([u]x [h]x + [h]x [u]x) and p = ω × h + m u the linear momentum."""

    turning: ca.SX
    momentum: ca.SX

    def __matmul__(self, m):
        """Ẏ m = [A ω + p × v; -p × ω]."""
        return ca.vertcat(self.turning @ m[:3] + ca.cross(self.momentum, m[3:]), -ca.cross(self.momentum, m[:3]))


@dataclass(frozen=True)
class Body:
    """What the forward pass knows of body i: S_i, v_{i-1}, a_{i-1}, and body i's own Y_i, Ẏ_i,
    h_i = Y_i v_i and f_i = Y_i a_i + v_i ×* h_i."""

    axis: ca.SX
    parent_velocity: ca.SX
    parent_acceleration: ca.SX
    inertia: Composite
    rate: InertiaRate
    momentum: ca.SX
    wrench: ca.SX


def world_inertia(body, rotation, origin):
    """Y_i of a body whose frame is at ``origin`` with ``rotation``: c = R c_i + o,
    J = R I_i Rᵀ + m [c]x [c]xᵀ (I_i about the mass centre)."""
    centre = rotation @ body.com + origin
    c = skew(centre)
    return Composite(body.mass, body.mass * centre, symmetric(rotation @ body.inertia @ rotation.T + body.mass * c @ c.T))


def inertia_rate(inertia, velocity, momentum):
    """Ẏ = v ×* Y - Y v× (see InertiaRate), from h = Y v's linear part."""
    spin, u, h = velocity[:3], velocity[3:], inertia.moment
    turned = skew(spin) @ inertia.inertia
    mixed = u @ h.T
    return InertiaRate(symmetric(turned + turned.T - mixed - mixed.T + 2 * ca.dot(u, h) * ca.SX.eye(3)), momentum[3:])


def joint_axis(joint, rotation, origin):
    """S_i on the world's axes: [z; o × z] (revolute) or [0; z] (prismatic), z = R a_i."""
    z = rotation @ joint.axis
    return ca.vertcat(z, ca.cross(origin, z)) if joint.kind == "revolute" else ca.vertcat(ca.SX.zeros(3), z)


def forward_pass(chain, theta, dtheta, ddtheta):
    """Base to tip: each body's Body, with v_0 = 0 and a_0 = [0; -g]."""
    rotation, origin = ca.SX.eye(3), ca.SX.zeros(3)
    velocity, acceleration = ca.SX.zeros(6), ca.vertcat(ca.SX.zeros(3), -chain.gravity)
    out = []
    for i, (joint, body) in enumerate(zip(chain.joints, chain.bodies)):
        local_rotation, translation = joint_placement(joint, theta[i])
        origin, rotation = origin + rotation @ translation, rotation @ local_rotation
        axis = joint_axis(joint, rotation, origin)
        parent_velocity, parent_acceleration = velocity, acceleration
        velocity = velocity + axis * dtheta[i]
        acceleration = acceleration + axis * ddtheta[i] + motion_cross(velocity, axis) * dtheta[i]
        inertia = world_inertia(body, rotation, origin)
        momentum = times(inertia, velocity)
        out.append(Body(axis, parent_velocity, parent_acceleration, inertia,
                        inertia_rate(inertia, velocity, momentum), momentum,
                        times(inertia, acceleration) + force_cross(velocity, momentum)))
    return out


def composites(bodies):
    """Tip to base, per a: (Y_a, Ẏ_a, H_a, F_a) summed over the bodies b ≥ a."""
    out, total = [None] * len(bodies), None
    for a in reversed(range(len(bodies))):
        b = bodies[a]
        own = (b.inertia, b.rate, b.momentum, b.wrench)
        total = own if total is None else tuple(x + y for x, y in zip(own, total))
        out[a] = total
    return out


def carries(body):
    """(c_k, c'_k) = (v_λ × S_k, a_λ × S_k - c_k × v_λ): what θ_k changes beyond the rigid motion."""
    velocity = motion_cross(body.parent_velocity, body.axis)
    return velocity, motion_cross(body.parent_acceleration, body.axis) - motion_cross(velocity, body.parent_velocity)


def columns(bodies):
    """(∂τ/∂θ, ∂τ/∂θ̇) as n x n SX, rigid bodies only (see the module docstring)."""
    n, summed = len(bodies), composites(bodies)
    carried = [carries(b) for b in bodies]
    axes = [b.axis for b in bodies]
    # Vectors of a alone, so that each entry k ≤ a is two dot products: S_aᵀ Y_a = (Y_a S_a)ᵀ,
    # S_aᵀ Ẏ_a = (Ẏ_a S_a)ᵀ and S_aᵀ (m ×* H) = -mᵀ (S_a ×* H).
    weighted = [times(Y, S) for S, (Y, _, _, _) in zip(axes, summed)]
    turning = [rate @ S - force_cross(S, H) for S, (_, rate, H, _) in zip(axes, summed)]
    # The whole ∂F_k/∂θ_k and ∂F_k/∂θ̇_k, for the rows a < k.
    moved = [force_cross(S, F) + times(Y, c2) + rate @ c + force_cross(c, H)
             for S, (c, c2), (Y, rate, H, F) in zip(axes, carried, summed)]
    sped = [D + 2 * force_cross(S, H) + 2 * times(Y, c) for S, D, (c, _), (Y, _, H, _) in zip(axes, turning, carried, summed)]
    wrt_theta, wrt_dtheta = ca.SX(n, n), ca.SX(n, n)
    for a in range(n):
        for k in range(n):
            if k <= a:
                c, c2 = carried[k]
                wrt_theta[a, k] = ca.dot(weighted[a], c2) + ca.dot(turning[a], c)
                wrt_dtheta[a, k] = ca.dot(axes[k], turning[a]) + 2 * ca.dot(weighted[a], c)
            else:
                wrt_theta[a, k], wrt_dtheta[a, k] = ca.dot(axes[a], moved[k]), ca.dot(axes[a], sped[k])
    return wrt_theta, wrt_dtheta


def tau_derivatives(chain, theta, dtheta, ddtheta, friction):
    """(∂τ/∂θ, ∂τ/∂θ̇ + ∂friction/∂θ̇) of ``chain``; the rotors' J θ̈ adds nothing to either."""
    wrt_theta, wrt_dtheta = columns(forward_pass(chain, theta, dtheta, ddtheta))
    return wrt_theta, wrt_dtheta + ca.jacobian(friction, dtheta)
