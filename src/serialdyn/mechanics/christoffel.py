"""The Coriolis matrix C(θ, θ̇) by composite bodies, in O(n²): Echeandia & Wensing,
"Numerical Methods to Compute the Coriolis Matrix and Christoffel Symbols for Rigid-Body
Systems", J. Comput. Nonlinear Dynam. 16 (2021), arXiv:2010.01033.

C is the Christoffel matrix: C θ̇ = h - ½γ, and İ - 2C is skew-symmetric. Body k moves with
the spatial twist V_k = [ω_k; v_k] of its frame's origin, V_k = Σ_{j ≤ k} S_j θ̇_j with S_j
carried into frame k; with its inertia M_k^o at that origin (see crba), T = ½ Σ V_kᵀ M_k^o V_k
and

    C = Σ_k J_kᵀ (M_k^o J̇_k + B_k J_k),   B_k = ½ [(V_k ×*) M_k^o - M_k^o (V_k ×) + (M_k^o V_k) ×̄*]

where J_k's columns are the S_j, J̇_k's the Ṡ_j = V_j × S_j (the joint's axis turning with
body j), and (f ×̄*) V = V ×* f. B_k + B_kᵀ is the rate of M_k^o seen from the ground, which
makes C the Christoffel one. Summed over the bodies beyond the deeper of two joints i ≤ j,

    C_ij = S_iᵀ (M_j^C Ṡ_j + B_j^C S_j),   C_ji = Ṡ_iᵀ M_j^C S_j + S_iᵀ B_j^Cᵀ S_j

with M_j^C and B_j^C the composites of the bodies j…n in frame j, and the three wrenches
carried from frame j to frame i as a joint's wrench is. B_k never acts on a pure translation,
so of its 6x6 only three 3-vectors and a symmetric 3x3 are kept (``Coriolis``).
"""

from dataclasses import dataclass

import casadi as ca

from ..geometry.rotations import skew
from .crba import Additive, body_composite, carry, composites, motion_subspace, pairing, rotated, summed_beyond
from .kinematics import links
from .spatial import symmetric


@dataclass(frozen=True)
class Coriolis(Additive):
    """B = [[G + [ν]x, 0], [[q]x, 0]] in one frame: G symmetric, ν and q vectors."""

    symmetric: ca.SX
    nu: ca.SX
    q: ca.SX

    def times(self, spin, slide):
        """B [spin; slide] = (G spin + ν × spin, q × spin): a wrench (moment, force)."""
        del slide   # B has no columns for translation
        return self.symmetric @ spin + ca.cross(self.nu, spin), ca.cross(self.q, spin)

    def transpose_times(self, spin, slide):
        """Bᵀ [spin; slide] = (G spin - ν × spin - q × slide, 0): the moment alone."""
        return self.symmetric @ spin - ca.cross(self.nu, spin) - ca.cross(self.q, slide)


def body_coriolis(body, omega, velocity):
    """B_k of one body, from its twist V_k = [ω; v] and M_k^o = [[J, [h]x], [[h]xᵀ, m 1]]:

        G = sym([ω]x J - [v]x [h]x),   ν = -½ n,   q = -f,   (n, f) = M_k^o V_k
    """
    composite = body_composite(body)
    moment, force = composite.wrench(omega, velocity)
    product = skew(omega) @ composite.inertia - skew(velocity) @ skew(composite.moment)
    return Coriolis(symmetric(0.5 * (product + product.T)), -0.5 * moment, -force)


def to_parent(coriolis, rotation, translation, factors):
    """B seen from the parent's frame (X* B X⁻¹), p the child's origin in the parent's frame:

        q' = R q,   ν' = R ν + ½ p × q',   G' = R G Rᵀ + ½ (q' pᵀ + p q'ᵀ) - (p · q') 1

    R G Rᵀ one factor of R at a time, as for the composite inertia.
    """
    q = rotation @ coriolis.q
    shift = 0.5 * (q @ translation.T + translation @ q.T) - ca.dot(translation, q) * ca.SX.eye(3)
    return Coriolis(rotated(factors, coriolis.symmetric) + symmetric(shift),
                    rotation @ coriolis.nu + 0.5 * ca.cross(translation, q), q)


def coriolis_composites(chain, theta, moving):
    """B_j^C = B_j + Σ of the composites beyond, each moved into frame j."""
    return summed_beyond(chain, theta, placements(moving),
                         lambda j: body_coriolis(chain.bodies[j], moving[j].omega, moving[j].velocity), to_parent)


def placements(moving):
    """(R_i, p_i) of each link."""
    return [(link.rotation, link.translation) for link in moving]


def axis_rate(joint, link):
    """Ṡ_j = V_j × S_j = (ω × a, v × a) for a revolute joint, (0, ω × a) for a prismatic one."""
    spin, slide = motion_subspace(joint)
    return ca.cross(link.omega, spin), ca.cross(link.omega, slide) + ca.cross(link.velocity, spin)


def coriolis_matrix(chain, theta, dtheta):
    """C, column j's upper part and row j's left part from composite j:

        C_jj = S_jᵀ (M_j^C Ṡ_j + B_j^C S_j), then towards the base, for i < j,
        C_ij = S_iᵀ X*(M_j^C Ṡ_j + B_j^C S_j),   C_ji = Ṡ_iᵀ X*(M_j^C S_j) + S_iᵀ X*(B_j^Cᵀ S_j)
    """
    moving, axes, rates, wrenches = composite_wrenches(chain, theta, dtheta)
    C = ca.SX.zeros(chain.n, chain.n)
    for j, (moment, force, inertia_moment, inertia_force, transposed) in enumerate(wrenches):
        C[j, j] = pairing(axes[j], moment, force)
        for i in reversed(range(j)):
            rotation, translation = moving[i + 1].rotation, moving[i + 1].translation
            moment, force = carry(rotation, translation, moment, force)
            inertia_moment, inertia_force = carry(rotation, translation, inertia_moment, inertia_force)
            transposed = rotation @ transposed
            C[i, j] = pairing(axes[i], moment, force)
            C[j, i] = pairing(rates[i], inertia_moment, inertia_force) + ca.dot(axes[i][0], transposed)
    return C


def composite_wrenches(chain, theta, dtheta):
    """(links, S_j, Ṡ_j, and per joint j the three wrenches C needs in frame j):

        M_j^C Ṡ_j + B_j^C S_j (moment, force),  M_j^C S_j (moment, force),  B_j^Cᵀ S_j (moment)
    """
    moving = links(chain, theta, dtheta)
    inertias = composites(chain, theta, placements(moving))
    biases = coriolis_composites(chain, theta, moving)
    axes = [motion_subspace(joint) for joint in chain.joints]
    rates = [axis_rate(joint, link) for joint, link in zip(chain.joints, moving)]
    wrenches = []
    for inertia, bias, axis, rate in zip(inertias, biases, axes, rates):
        moment, force = inertia.wrench(*rate)
        extra_moment, extra_force = bias.times(*axis)
        wrenches.append((moment + extra_moment, force + extra_force, *inertia.wrench(*axis),
                         bias.transpose_times(*axis)))
    return moving, axes, rates, wrenches


LINK_TABLE = 39   # numbers per link in link_table


def link_table(chain, theta, dtheta):
    """Per link j the 39 numbers a loop needs to form C, O(n) in all:

        R_j (9, column-major) and p_j (3): frame j in frame j-1;  S_j and Ṡ_j (6 each);
        M_j^C Ṡ_j + B_j^C S_j and M_j^C S_j (6 each);  B_j^Cᵀ S_j (its moment, 3).

    Then C as in ``coriolis_matrix``, the wrenches carried joint by joint.
    """
    moving, axes, rates, wrenches = composite_wrenches(chain, theta, dtheta)
    table = []
    for link, axis, rate, wrench in zip(moving, axes, rates, wrenches):
        table += [ca.vec(link.rotation), link.translation, *axis, *rate, *wrench]
    return ca.vertcat(*table)
