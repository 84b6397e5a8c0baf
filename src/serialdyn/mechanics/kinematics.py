"""Body-frame kinematics: each body's twist from its parent's, one joint at a time.

All vectors of body i are in frame i, so every step multiplies by one joint's rotation
only, and the cost of all twists grows as O(n) (world-frame rotations multiplied out from
the base cost about twice as much).
"""

from dataclasses import dataclass

import casadi as ca

from ..geometry.rotations import axis_rotation


@dataclass(frozen=True)
class Link:
    """What the recursion knows of body i, in frame i.

    rotation, translation: frame i relative to frame i-1 (R_i, p_i).
    omega: angular velocity ω_i; velocity: velocity of frame i's origin; cdot: velocity ċ_i
    of the mass centre; gravity: the gravity vector g in frame i; height: g · (origin of
    frame i in the world), so that the potential of body i is -m_i (height_i + g_i · c_i).
    """

    rotation: ca.SX
    translation: ca.SX
    omega: ca.SX
    velocity: ca.SX
    cdot: ca.SX
    gravity: ca.SX
    height: ca.SX

    @property
    def twist(self):
        """t_i = [ω_i; ċ_i]."""
        return ca.vertcat(self.omega, self.cdot)


def joint_placement(joint, q):
    """Frame i relative to frame i-1: (R_i, p_i) = placement · motion(q_i)."""
    if joint.kind == "revolute":
        fixed, motion = joint_rotations(joint, q)
        return fixed @ motion, joint.translation
    return joint.rotation, joint.translation + joint.rotation @ (joint.axis * q)


def joint_rotations(joint, q):
    """R_i as its factors, the fixed placement and then the motion (a revolute joint's only)."""
    if joint.kind == "revolute":
        return joint.rotation, axis_rotation(joint.axis, q)
    return (joint.rotation,)


def joint_rate(joint, dq):
    """The joint's contribution to body i's (angular velocity, origin velocity), in frame i."""
    zero = ca.SX.zeros(3)
    if joint.kind == "revolute":
        return joint.axis * dq, zero
    return zero, joint.axis * dq


def links(chain, theta, dtheta):
    """The recursion over the chain, base to tip:

        ω_i = R_iᵀ ω_{i-1} + a_i θ̇_i                     (revolute)
        v_i = R_iᵀ (v_{i-1} + ω_{i-1} × p_i) + a_i θ̇_i   (prismatic)
        ċ_i = v_i + ω_i × c_i
    """
    omega, velocity = ca.SX.zeros(3), ca.SX.zeros(3)
    gravity, height = chain.gravity, ca.SX(0)
    out = []
    for i, (joint, body) in enumerate(zip(chain.joints, chain.bodies)):
        rotation, translation = joint_placement(joint, theta[i])
        spin, slide = joint_rate(joint, dtheta[i])
        height = height + ca.dot(gravity, translation)
        velocity = rotation.T @ (velocity + ca.cross(omega, translation)) + slide
        omega = rotation.T @ omega + spin
        gravity = rotation.T @ gravity
        cdot = velocity + ca.cross(omega, body.com)
        out.append(Link(rotation, translation, omega, velocity, cdot, gravity, height))
    return tuple(out)
