"""Composite-rigid-body recursion for the generalized inertia I(θ).

I_jk is the power joint j feels per unit θ̈_k: with only joint k accelerating and the chain
at rest, everything outboard of joint k moves as one rigid body, the composite k, and joint
j ≤ k carries that composite's wrench. Per composite we keep its mass m, first moment
h = m c and rotational inertia J about the frame origin, which is the seed's dyad M_i moved
from the mass centre to the origin of frame i:

    M_i^o = Sᵀ M_i S = [[J, [h]x], [[h]xᵀ, m 1]],   S = [[1, 0], [-[c]x, 1]],   J = I_i + m [c]x [c]xᵀ

(ċ_i = v_i + ω_i × c_i, i.e. t_i = S [ω_i; v_i]). Tip to base the composites add up
after moving to the parent's frame; then the wrench of composite k's unit motion, carried
joint by joint towards the base, gives column k of I.
"""

from dataclasses import dataclass, fields

import casadi as ca

from ..geometry.rotations import skew
from .kinematics import joint_placement, joint_rotations
from .spatial import congruence, symmetric


class Additive:
    """A dataclass of SX whose sum is the sum field by field: what composites are made of."""

    def __add__(self, other):
        return type(self)(*(getattr(self, f.name) + getattr(other, f.name) for f in fields(self)))


@dataclass(frozen=True)
class Composite(Additive):
    """Mass m, first moment h = m c and inertia J about the frame origin, in one frame."""

    mass: ca.SX
    moment: ca.SX
    inertia: ca.SX

    def wrench(self, spin, slide):
        """M^o [spin; slide] = (J spin + h × slide, spin × h + m slide): (moment, force)."""
        return (self.inertia @ spin + ca.cross(self.moment, slide),
                ca.cross(spin, self.moment) + self.mass * slide)


def body_composite(body):
    """A body alone: m, h = m c, J = I + m [c]x [c]xᵀ."""
    c = skew(body.com)
    return Composite(body.mass, body.mass * body.com, body.inertia + body.mass * (c @ c.T))


def to_parent(composite, rotation, translation, factors):
    """The composite seen from the parent's frame, whose origin is at -p from this one's:

        h' = R h + m p,   J' = R J Rᵀ + [p]x [R h]xᵀ + [R h]x [p]xᵀ + m [p]x [p]xᵀ

    R J Rᵀ one factor of R at a time (``factors``, see ``spatial.congruence``).
    """
    moment = rotation @ composite.moment
    p, h = skew(translation), skew(moment)
    return Composite(composite.mass, moment + composite.mass * translation,
                     rotated(factors, composite.inertia) + symmetric(p @ h.T + h @ p.T + composite.mass * (p @ p.T)))


def rotated(factors, matrix):
    """R S Rᵀ for R = factors[0] @ factors[1] @ ..., innermost factor first."""
    for factor in reversed(factors):
        matrix = congruence(factor, matrix)
    return matrix


def motion_subspace(joint):
    """S_i: the unit twist [spin; slide] of joint i, in frame i."""
    zero = ca.SX.zeros(3)
    return (joint.axis, zero) if joint.kind == "revolute" else (zero, joint.axis)


def composites(chain, theta, placements):
    """C_i = M_i^o + Σ of the composites beyond, each moved into frame i."""
    return summed_beyond(chain, theta, placements, lambda i: body_composite(chain.bodies[i]), to_parent)


def summed_beyond(chain, theta, placements, own, move):
    """Tip to base, X_i = own(i) + move(X_{i+1}, R_{i+1}, p_{i+1}, R_{i+1}'s factors): what
    bodies i…n make together, in frame i."""
    out = [None] * chain.n
    beyond = None
    for i in reversed(range(chain.n)):
        here = own(i)
        if beyond is not None:
            here = here + move(beyond, *placements[i + 1], joint_rotations(chain.joints[i + 1], theta[i + 1]))
        out[i] = beyond = here
    return out


def mass_matrix(chain, theta):
    """I_kk = S_kᵀ C_k S_k + J_k (armature), I_jk = I_kj = S_jᵀ X_{j→k}ᵀ (C_k S_k) for j < k.

    X_{j→k}ᵀ carries a wrench from frame k to frame j, one joint at a time (``carry``).
    """
    placements = [joint_placement(joint, theta[i]) for i, joint in enumerate(chain.joints)]
    inertia = ca.SX.zeros(chain.n, chain.n)
    for k, composite in enumerate(composites(chain, theta, placements)):
        moment, force = composite.wrench(*motion_subspace(chain.joints[k]))
        for j in reversed(range(k + 1)):
            if j < k:
                moment, force = carry(*placements[j + 1], moment, force)
            inertia[j, k] = pairing(motion_subspace(chain.joints[j]), moment, force)
            inertia[k, j] = inertia[j, k]
        inertia[k, k] += chain.joints[k].armature
    return inertia


def carry(rotation, translation, moment, force):
    """A wrench from frame i+1 to frame i: n' = R n + p × R f, f' = R f."""
    force = rotation @ force
    return rotation @ moment + ca.cross(translation, force), force


def pairing(motion, moment, force):
    """The power of a wrench (n, f) on a twist (spin, slide): spin · n + slide · f."""
    spin, slide = motion
    return ca.dot(spin, moment) + ca.dot(slide, force)


def gravity(chain, theta):
    """∂V/∂θ_k = -S_kᵀ [h_k × g_k; m_k g_k]: joint k holds composite k's weight.

    V = -Σ m_i gᵀ c_i, and θ_k moves every mass centre beyond joint k, so ∂V/∂θ_k is minus
    the work rate of composite k's weight (moment h_k × g_k about origin k, force m_k g_k)
    under joint k's unit twist; g_k = R_kᵀ g_{k-1} is gravity in frame k.
    """
    placements = [joint_placement(joint, theta[i]) for i, joint in enumerate(chain.joints)]
    g, torques = chain.gravity, []
    for joint, (rotation, _), composite in zip(chain.joints, placements, composites(chain, theta, placements)):
        g = rotation.T @ g
        torques.append(-pairing(motion_subspace(joint), ca.cross(composite.moment, g), composite.mass * g))
    return ca.vertcat(*torques)


LINK_TABLE = 25   # numbers per link in link_table


def link_table(chain, theta):
    """Per link k, the 25 numbers a loop needs to form I column by column, O(n) in all:

        R_k (9, column-major) and p_k (3): frame k in frame k-1;  S_k (spin 3, slide 3);
        C_k S_k (moment 3, force 3), the wrench of composite k's unit motion;  J_k (armature).

    Then I_kk = S_kᵀ C_k S_k + J_k and I_jk = S_jᵀ X_{j→k}ᵀ C_k S_k, as in ``mass_matrix``.
    """
    placements = [joint_placement(joint, theta[i]) for i, joint in enumerate(chain.joints)]
    table = []
    for joint, (rotation, translation), composite in zip(chain.joints, placements, composites(chain, theta, placements)):
        spin, slide = motion_subspace(joint)
        table += [ca.vec(rotation), translation, spin, slide, *composite.wrench(spin, slide), joint.armature]
    return ca.vertcat(*table)
