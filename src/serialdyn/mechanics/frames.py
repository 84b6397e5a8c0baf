"""Frames and task space: where a frame is, its twist, and the Jacobian the twists give.

Body i's twist in frame i comes from the kinematic recursion (kinematics.links); a frame
fixed to body i at (R_f, p_f) in frame i moves with it, and since every twist is linear in
θ̇, its Jacobian is a derivative:

    t_f = [ω_f; v_f] = [R_fᵀ ω_i; R_fᵀ (v_i + ω_i × p_f)] = J(θ) θ̇,   J = ∂t_f/∂θ̇

whose columns are the joints' axes and the frame's origin in the world (world_jacobian).

Rows follow the seed's twists, angular part first ([ω; v]); a linear-first convention is
the same rows swapped, J[[3, 4, 5, 0, 1, 2]]. "world" gives ω and the velocity of the
frame's origin on the world's axes, "local" on the frame's own axes.
"""

import casadi as ca

from ..errors import SerialdynError, describe
from ..geometry.rotations import transform
from .crba import motion_subspace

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


def frame_placement(links, frame, placements=None):
    """(R_0f, p_0f): the frame's rotation and origin in the world (from the body placements
    given, or computed)."""
    rotation, origin = (placements or body_placements(links))[frame.body]
    return rotation @ frame.rotation, origin + rotation @ frame.translation


def pose(links, frame):
    """T_0f = [R_0f p_0f; 0 1], the frame in the base (world) frame."""
    return transform(*frame_placement(links, frame))


def jacobian(joints, links, frame, reference):
    """J = ∂t_f/∂θ̇ (6 × n), t_f = J θ̇: ``world_jacobian`` on the axes ``reference`` names."""
    return on_axes(links, frame, reference, world_jacobian(joints, links, frame))


def on_axes(links, frame, reference, world):
    """Rows [ω; v] given on the world's axes, on those ``reference`` names: as they are for
    "world", blockdiag(R_0fᵀ, R_0fᵀ) times them for "local"."""
    if checked_reference(reference) == "world":
        return world
    rotation, _ = frame_placement(links, frame)
    return ca.vertcat(rotation.T @ world[:3, :], rotation.T @ world[3:, :])


def world_jacobian(joints, links, frame):
    """J on the world's axes at the frame's origin, a column per joint from its unit twist
    S_i = [s_ω; s_v] in frame i (crba.motion_subspace: [a_i; 0] revolute, [0; a_i] prismatic):

        J_i = [z_i; R_0i s_v + z_i × (p_0f - p_0i)],   z_i = R_0i s_ω

    for the joints up to the frame's body, 0 beyond: the columns of ∂t_f/∂θ̇ from the
    placements the pose computes (∂t_f/∂θ̇ of the body-frame twist took 578 operations for
    the Panda's hand against 196).
    """
    placements = body_placements(links)
    _, origin = frame_placement(links, frame, placements)
    columns = [jacobian_column(joint, *placements[i + 1], origin) for i, joint in enumerate(joints[:frame.body])]
    return ca.horzcat(*columns, ca.SX.zeros(6, len(joints) - frame.body))


def jacobian_column(joint, rotation, position, origin):
    """J_i = [z_i; R_0i s_v + z_i × (p_0f - p_0i)] of joint i at (R_0i, p_0i), for the point p_0f."""
    spin, slide = motion_subspace(joint)
    axis = rotation @ spin
    return ca.vertcat(axis, rotation @ slide + ca.cross(axis, origin - position))


def jacobian_dot_dtheta(joints, links, frame, reference, dtheta):
    """J̇ θ̇, the acceleration of the frame at θ̈ = 0 (the classical acceleration bias):

        [ω̇; a] = J θ̈ + J̇ θ̇,   J̇ θ̇ = Σ_k [ω_{k-1} × u_k; (ω_{k-1} + ω_k) × w_k]

    with a = d/dt of the world velocity of the frame's origin, [u_k; w_k] = J_k θ̇_k the
    columns of ``world_jacobian`` times the rates and ω_k = u_1 + ... + u_k: each axis turns
    with the body before its joint (ż_k = ω_{k-1} × z_k), each lever arm p_0f - p_0k
    changes by the velocities beyond it, and the Jacobi identity gathers the two into
    (ω_{k-1} + ω_k) × w_k (for a prismatic joint 2 ω_k × w_k, the Coriolis term). 386
    operations for the Panda's hand, against 552 for ∂(J θ̇)/∂θ θ̇ by CasADi. "local" gives
    the same accelerations on the frame's axes, R_0fᵀ (J̇ θ̇), so that R_0fᵀ [ω̇; a] =
    J_local θ̈ + it.
    """
    columns = world_jacobian(joints, links, frame)
    omega, spin, slide = ca.SX.zeros(3), ca.SX.zeros(3), ca.SX.zeros(3)
    for k in range(columns.size2()):
        rates = columns[:, k] * dtheta[k]
        before, omega = omega, omega + rates[:3]
        spin, slide = spin + ca.cross(before, rates[:3]), slide + ca.cross(before + omega, rates[3:])
    return on_axes(links, frame, reference, ca.vertcat(spin, slide))


def checked_reference(reference):
    if not isinstance(reference, str) or reference not in REFERENCES:
        # the numeric methods take (frame, theta, reference, params): params given second often land here
        raise SerialdynError(f"reference: {describe(reference)} is unknown; expected one of {REFERENCES} "
                             "(params come after it, or as params=)")
    return reference
