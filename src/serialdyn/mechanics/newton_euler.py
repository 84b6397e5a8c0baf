"""Recursive Newton–Euler: joint torques from the seed's body equations, one link at a time.

Each body's Newton–Euler equations, in the seed's form,

    M_i ṫ_i = -W_i M_i t_i + w_i^W + w_i^C,

give the wrench w_i = M_i ṫ_i + W_i M_i t_i that the rest of the world must exert on body i
to move it as the joints prescribe. Base to tip, ṫ_i = [ω̇_i; c̈_i] follows from the
parent's (all vectors of body i in frame i, so each step multiplies by one joint's rotation
only); tip to base, the joint wrench carries body i's wrench plus what its child needs, and
the joint torque is that wrench's component along the joint axis.

Gravity enters as an acceleration -g of the base: a body accelerating at c̈ - g under no
gravity needs the same wrench as one accelerating at c̈ under gravity, so w_i^W holds only
the joints' wrenches and the recursion never forms the weights separately.
"""

from dataclasses import dataclass

import casadi as ca

from .crba import body_composite, carry
from .energy import friction_torque
from .kinematics import joint_placement, joint_rate


@dataclass(frozen=True)
class Motion:
    """What the forward pass knows of body i, in frame i.

    rotation, translation: frame i relative to frame i-1 (R_i, p_i); omega, domega: ω_i and
    ω̇_i; accel: acceleration of the origin of frame i (gravity's -g included).
    """

    rotation: ca.SX
    translation: ca.SX
    omega: ca.SX
    domega: ca.SX
    accel: ca.SX


def unnamed(kind, i, value):
    """The identity: the recursions' ``named`` hook, which a printer replaces by one that
    names each link's vectors (ω_i, v̇_i, forces and moments) as they are formed."""
    return value


def motions(chain, theta, dtheta, ddtheta, base_accel, named=unnamed):
    """The forward pass, base to tip (a_i the joint axis, in frame i):

        ω_i = R_iᵀ ω_{i-1} + a_i θ̇_i                                      (revolute)
        ω̇_i = R_iᵀ ω̇_{i-1} + ω_i × a_i θ̇_i + a_i θ̈_i                      (revolute)
        v̇_i = R_iᵀ (v̇_{i-1} + ω̇_{i-1} × p_i + ω_{i-1} × (ω_{i-1} × p_i))
              + 2 ω_i × a_i θ̇_i + a_i θ̈_i                                 (prismatic)

    with v̇_0 = ``base_accel`` and ω_0 = ω̇_0 = 0; ``named(kind, i, vector)`` sees each of
    ω_i, v̇_i, ω̇_i ("omega", "accel", "domega") as it is formed.
    """
    omega, domega, accel = ca.SX.zeros(3), ca.SX.zeros(3), base_accel
    out = []
    for i, joint in enumerate(chain.joints):
        motion = motion_step(joint, theta[i], dtheta[i], ddtheta[i], omega, domega, accel,
                             lambda kind, value, i=i: named(kind, i, value))
        omega, domega, accel = motion.omega, motion.domega, motion.accel
        out.append(motion)
    return tuple(out)


def motion_step(joint, q, dq, ddq, omega, domega, accel, named=lambda kind, value: value):
    """One step of ``motions``: body i's Motion from its joint's q, q̇, q̈ and the parent's
    ω, ω̇, v̇ (``named(kind, vector)`` sees each of ω_i, v̇_i, ω̇_i as it is formed)."""
    rotation, translation = joint_placement(joint, q)
    spin, slide = joint_rate(joint, dq)
    dspin, dslide = joint_rate(joint, ddq)
    carried = accel + ca.cross(domega, translation) + ca.cross(omega, ca.cross(omega, translation))
    omega_i = named("omega", rotation.T @ omega + spin)
    accel_i = named("accel", rotation.T @ carried + 2 * ca.cross(omega_i, slide) + dslide)
    domega_i = named("domega", rotation.T @ domega + ca.cross(omega_i, spin) + dspin)
    return Motion(rotation, translation, omega_i, domega_i, accel_i)


def body_wrench(body, motion):
    """w_i = M_i ṫ_i + W_i M_i t_i, moved from the mass centre to the origin of frame i.

    With M_i^o = [[J, [h]x], [[h]xᵀ, m 1]] (see crba) and ṫ_i^o = [ω̇_i; v̇_i]:

        n_i = J ω̇_i + h × v̇_i + ω_i × J ω_i,   f_i = m v̇_i + ω̇_i × h + ω_i × (ω_i × h)

    the moment about the origin and the force; the same as [I_i ω̇_i + ω_i × I_i ω_i; m_i c̈_i]
    at the mass centre, in fewer operations.
    """
    composite, omega = body_composite(body), motion.omega
    moment, force = composite.wrench(motion.domega, motion.accel)
    return (moment + ca.cross(omega, composite.inertia @ omega),
            force + ca.cross(omega, ca.cross(omega, composite.moment)))


def joint_wrenches(chain, moving, named=unnamed):
    """The backward pass, tip to base: the wrench joint i transmits to body i, in frame i,

        f_i = f_i^body + R_{i+1} f_{i+1}
        n_i = n_i^body + R_{i+1} n_{i+1} + p_{i+1} × R_{i+1} f_{i+1}

    (``named`` sees n_i^body, f_i^body, n_i, f_i as "body_moment", "body_force", "moment", "force").
    """
    moment, force = ca.SX.zeros(3), ca.SX.zeros(3)
    out = [None] * chain.n
    for i in reversed(range(chain.n)):
        if i + 1 < chain.n:
            moment, force = carry(moving[i + 1].rotation, moving[i + 1].translation, moment, force)
        n_body, f_body = body_wrench(chain.bodies[i], moving[i])
        n_body, f_body = named("body_moment", i, n_body), named("body_force", i, f_body)
        moment, force = named("moment", i, moment + n_body), named("force", i, force + f_body)
        out[i] = (moment, force)
    return out


def joint_torques(chain, theta, dtheta, ddtheta, base_accel, named=unnamed):
    """τ_i = a_iᵀ n_i (revolute) or a_iᵀ f_i (prismatic): the wrench's share along the axis."""
    wrenches = joint_wrenches(chain, motions(chain, theta, dtheta, ddtheta, base_accel, named), named)
    return ca.vertcat(*(ca.dot(joint.axis, moment if joint.kind == "revolute" else force)
                        for joint, (moment, force) in zip(chain.joints, wrenches)))


def armature_torque(chain, ddtheta):
    """J_i θ̈_i: the rotors' reflected inertia, on I's diagonal."""
    return ca.vertcat(*(joint.armature * ddtheta[i] for i, joint in enumerate(chain.joints)))


def tau(chain, theta, dtheta, ddtheta, named=unnamed):
    """τ = I θ̈ + h - ½ γ + ∂V/∂θ + friction, in one recursion."""
    rigid = joint_torques(chain, theta, dtheta, ddtheta, -chain.gravity, named)
    return rigid + armature_torque(chain, ddtheta) + friction_torque(chain, dtheta)


def coriolis(chain, theta, dtheta, named=unnamed):
    """h - ½ γ = C θ̇: the torques of motion at θ̈ = 0 without gravity."""
    return joint_torques(chain, theta, dtheta, ca.SX.zeros(chain.n), ca.SX.zeros(3), named)


def coriolis_matrix(chain, theta, dtheta):
    """C = ½ ∂(h - ½ γ)/∂θ̇, the Christoffel C.

    (h - ½ γ)_k = Σ_ij Γ_kij θ̇_i θ̇_j with Γ_kij = ½ (∂I_kj/∂θ_i + ∂I_ki/∂θ_j - ∂I_ij/∂θ_k)
    symmetric in i and j, so ∂(h - ½ γ)_k/∂θ̇_j = 2 Σ_i Γ_kij θ̇_i = 2 C_kj.
    """
    return 0.5 * ca.jacobian(coriolis(chain, theta, dtheta), dtheta)
