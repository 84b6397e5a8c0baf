"""Frames and task space: where a frame is, its twist, and the Jacobian the twists give.

Body i's twist in frame i comes from the kinematic recursion (kinematics.links); a frame
fixed to body i at (R_f, p_f) in frame i moves with it, and since every twist is linear in
θ̇, its Jacobian is a derivative:

    t_f = [ω_f; v_f] = [R_fᵀ ω_i; R_fᵀ (v_i + ω_i × p_f)] = J(θ) θ̇,   J = ∂t_f/∂θ̇

Rows follow the seed's twists, angular part first ([ω; v]); a linear-first convention is
the same rows swapped, J[[3, 4, 5, 0, 1, 2]]. "world" gives ω and the velocity of the
frame's origin on the world's axes, "local" on the frame's own axes.
"""

import casadi as ca

from ..errors import SerialdynError, describe
from ..geometry.rotations import transform

REFERENCES = ("world", "local")


def body_placements(links):
    """(R_0i, p_0i) of every body frame in the world, base (i = 0) first:

        R_0i = R_0,i-1 R_i,   p_0i = p_0,i-1 + R_0,i-1 p_i
    """
    rotation, origin = ca.SX.eye(3), ca.SX.zeros(3)
    out = [(rotation, origin)]
    for link in links:
        rotation, origin = rotation @ link.rotation, origin + rotation @ link.translation
        out.append((rotation, origin))
    return out


def frame_placement(links, frame):
    """(R_0f, p_0f): the frame's rotation and origin in the world."""
    rotation, origin = body_placements(links)[frame.body]
    return rotation @ frame.rotation, origin + rotation @ frame.translation


def pose(links, frame):
    """T_0f = [R_0f p_0f; 0 1], the frame in the base (world) frame."""
    return transform(*frame_placement(links, frame))


def local_twist(links, frame):
    """t_f = [R_fᵀ ω_i; R_fᵀ (v_i + ω_i × p_f)] on the frame's axes (zero on the base)."""
    if frame.body == 0:
        return ca.SX.zeros(6)
    link = links[frame.body - 1]
    velocity = link.velocity + ca.cross(link.omega, frame.translation)
    return ca.vertcat(frame.rotation.T @ link.omega, frame.rotation.T @ velocity)


def world_twist(links, frame):
    """[ω; v] of the frame on the world's axes: blockdiag(R_0f, R_0f) t_f."""
    rotation, _ = frame_placement(links, frame)
    twist = local_twist(links, frame)
    return ca.vertcat(rotation @ twist[:3], rotation @ twist[3:])


def twist(links, frame, reference):
    """The frame's twist with rows on the axes ``reference`` names."""
    return {"world": world_twist, "local": local_twist}[checked_reference(reference)](links, frame)


def jacobian(links, frame, reference, dtheta):
    """J = ∂t_f/∂θ̇ (6 × n): t_f = J θ̇ is linear in θ̇."""
    return ca.jacobian(twist(links, frame, reference), dtheta)


def jacobian_dot_dtheta(links, frame, reference, theta, dtheta):
    """J̇ θ̇, the acceleration of the frame at θ̈ = 0 (the classical acceleration bias):

        [ω̇; a] = J θ̈ + J̇ θ̇,   J̇ θ̇ = ∂(J_world θ̇)/∂θ · θ̇

    with a = d/dt of the world velocity of the frame's origin. "local" gives the same
    accelerations on the frame's axes, R_0fᵀ (J̇ θ̇), so that R_0fᵀ [ω̇; a] = J_local θ̈ + it.
    """
    bias = ca.jtimes(world_twist(links, frame), theta, dtheta)
    if checked_reference(reference) == "world":
        return bias
    rotation, _ = frame_placement(links, frame)
    return ca.vertcat(rotation.T @ bias[:3], rotation.T @ bias[3:])


def checked_reference(reference):
    if not isinstance(reference, str) or reference not in REFERENCES:
        raise SerialdynError(f"reference: {describe(reference)} is unknown; expected one of {REFERENCES}")
    return reference
