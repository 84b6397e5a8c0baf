"""The regressor: τ = Y(θ, θ̇, θ̈) π, with π the standard inertial parameters.

Why τ is linear in π. The seed's kinetic energy T = ½ Σ t_iᵀ M_i t_i is linear in each
body's inertia dyad M_i; moved from the mass centre to the origin of frame i (see crba),

    M_i^o = [[J_i, [h_i]x], [[h_i]xᵀ, m_i 1]],   h_i = m_i c_i,   J_i = I_i + m_i [c_i]x [c_i]xᵀ,

it is linear in the ten numbers (m_i, h_i, J_i) while the twists [ω_i; v_i] of the frame
origins depend on θ, θ̇ only. V = -Σ m_i gᵀ c_i = -Σ (m_i gᵀ o_i + g_iᵀ h_i) is linear in
(m_i, h_i) likewise (o_i the origin of frame i). So L = T - V, and every term the
Euler–Lagrange equations take from it, is linear in

    π_i = (m, m c_x, m c_y, m c_z, J_xx, J_xy, J_yy, J_xz, J_yz, J_zz)_i

(Pinocchio's order, J about the origin of body frame i, in frame i), and τ = Y π.

Y is built by a recursion, not by differentiating τ: the Newton–Euler wrench of body i is
w_i = A_i π_i (``inertial_regressor``), and joint j carries the wrenches of the bodies
beyond it, so τ_j = Σ_{i ≥ j} s_{j,i}ᵀ A_i π_i with s_{j,i} joint j's unit twist seen in
frame i (``carried_twist``). Each entry of Y is one such pairing: n(n+1)/2 blocks of ten.
"""

import casadi as ca

from ..geometry.rotations import skew
from .crba import body_composite, motion_subspace
from .kinematics import joint_rotations
from .newton_euler import motions

# Numbers per link in regressor_table.
REGRESSOR_TABLE = 57
# The ten standard parameters of a body, in Pinocchio's order, in textbook (Khalil's) names.
BODY_NAMES = ("M", "MX", "MY", "MZ", "XX", "XY", "YY", "XZ", "YZ", "ZZ")
# The per-joint parameters: viscous and Coulomb friction, and the rotor's armature.
FRICTION_NAMES = ("FV", "FC")
ARMATURE_NAMES = ("IA",)
# (row, column) of J for J_xx, J_xy, J_yy, J_xz, J_yz, J_zz.
_INERTIA_ENTRIES = ((0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2))


def parameter_names(n, friction=False, armature=False):
    """M1, MX1, ..., ZZ1, ..., ZZn, then per joint FVj, FCj (friction) and IAj (armature)."""
    joint = (FRICTION_NAMES if friction else ()) + (ARMATURE_NAMES if armature else ())
    return (tuple(f"{name}{i + 1}" for i in range(n) for name in BODY_NAMES)
            + tuple(f"{name}{j + 1}" for j in range(n) for name in joint))


def body_parameters(body):
    """π_i = (m, h, J_xx, J_xy, J_yy, J_xz, J_yz, J_zz), J = I + m [c]x [c]xᵀ about the origin."""
    composite = body_composite(body)
    return ca.vertcat(composite.mass, composite.moment, *(composite.inertia[r, c] for r, c in _INERTIA_ENTRIES))


def standard_parameters(chain, friction=False, armature=False):
    """π: the bodies' ten each, then each joint's viscous, Coulomb and armature where asked."""
    joint = lambda j: ((j.viscous, j.coulomb) if friction else ()) + ((j.armature,) if armature else ())
    return ca.vertcat(*(body_parameters(b) for b in chain.bodies), *(x for j in chain.joints for x in joint(j)))


def inertia_columns(a):
    """L(a), 3 x 6, with J a = L(a) (J_xx, J_xy, J_yy, J_xz, J_yz, J_zz) for symmetric J."""
    zero = ca.SX(0)
    return ca.blockcat([[a[0], a[1], zero, a[2], zero, zero],
                        [zero, a[0], a[1], zero, a[2], zero],
                        [zero, zero, zero, a[0], a[1], a[2]]])


def inertial_regressor(motion):
    """A_i, 6 x 10, with body i's Newton–Euler wrench about the origin of frame i w_i = A_i π_i.

    From newton_euler.body_wrench,

        n_i = J ω̇ + ω × J ω + h × v̇,   f_i = m v̇ + ω̇ × h + ω × (ω × h),

    so the column of m is [0; v̇], those of h are [-[v̇]x; [ω̇]x + [ω]x²], those of J are
    [L(ω̇) + [ω]x L(ω); 0] (v̇ includes gravity's -g).
    """
    omega, domega, accel = motion.omega, motion.domega, motion.accel
    spin = skew(omega)
    moment = ca.horzcat(ca.SX.zeros(3), -skew(accel), inertia_columns(domega) + spin @ inertia_columns(omega))
    force = ca.horzcat(accel, skew(domega) + spin @ spin, ca.SX.zeros(3, 6))
    return ca.vertcat(moment, force)


def carried_twist(joint_next, q_next, translation, twist):
    """A twist (spin σ, velocity u of the origin) of frame i-1 seen in frame i:

        σ' = R_iᵀ σ,   u' = R_iᵀ (u + σ × p_i)

    R_iᵀ one factor at a time (a fixed placement is often a signed permutation: free).
    """
    spin, slide = twist
    slide = slide + ca.cross(spin, translation)
    for factor in joint_rotations(joint_next, q_next):
        spin, slide = factor.T @ spin, factor.T @ slide
    return spin, slide


def power(twist, block):
    """sᵀ A = σᵀ A_moment + uᵀ A_force: the power on the twist s = (σ, u) per parameter."""
    spin, slide = twist
    return spin.T @ block[:3, :] + slide.T @ block[3:, :]


def body_regressor(chain, theta, dtheta, ddtheta):
    """The 10 n columns of the bodies: Y[j, block i] = s_{j,i}ᵀ A_i for i ≥ j, else 0.

    s_{j,j} is joint j's motion subspace and s_{j,i+1} is s_{j,i} carried into frame i+1;
    by duality, s_{j,i}ᵀ w_i is the power of body i's wrench on joint j's unit motion, the
    share of w_i that joint j's torque carries.
    """
    moving = motions(chain, theta, dtheta, ddtheta, -chain.gravity)
    blocks = [inertial_regressor(m) for m in moving]
    rows = []
    for j, joint in enumerate(chain.joints):
        twist, row = motion_subspace(joint), [ca.SX(1, 10 * j)]
        for i in range(j, chain.n):
            if i > j:
                twist = carried_twist(chain.joints[i], theta[i], moving[i].translation, twist)
            row.append(power(twist, blocks[i]))
        rows.append(ca.horzcat(*row))
    return ca.vertcat(*rows)


def regressor_table(chain, theta, dtheta, ddtheta):
    """Per link i, the 57 numbers a loop needs to form Y's body columns, O(n) in all:

        R_i (9, column-major) and p_i (3): frame i in frame i-1;  S_i (spin 3, slide 3);
        A_i's entries that are not structurally zero (``inertial_regressor``), column by
        column: M's force rows (3), MX, MY, MZ's six rows each (18), XX ... ZZ's moment rows (18).

    Then, as in ``body_regressor``, s = S_j, Y[j, block j] = sᵀ A_j and for i > j, s carried
    into frame i (``carried_twist``), Y[j, block i] = sᵀ A_i.
    """
    table = []
    for joint, motion in zip(chain.joints, motions(chain, theta, dtheta, ddtheta, -chain.gravity)):
        A = inertial_regressor(motion)
        table += [ca.vec(motion.rotation), motion.translation, *motion_subspace(joint), A[3:, 0],
                  *(A[:, c] for c in (1, 2, 3)), *(A[:3, c] for c in range(4, 10))]
    return ca.vertcat(*table)


def joint_regressor(chain, dtheta, ddtheta, friction=False, armature=False):
    """The per-joint columns: θ̇_j (viscous), sign θ̇_j (Coulomb), θ̈_j (armature) in row j."""
    columns = []
    for j in range(chain.n):
        for present, value in ((friction, dtheta[j]), (friction, ca.sign(dtheta[j])), (armature, ddtheta[j])):
            if present:
                column = ca.SX(chain.n, 1)
                column[j] = value
                columns.append(column)
    return ca.horzcat(*columns) if columns else ca.SX(chain.n, 0)


def regressor_matrix(chain, theta, dtheta, ddtheta, friction=False, armature=False):
    """Y with τ = Y π: the bodies' columns, then the joints'; entries that are exactly zero
    are left out of Y's sparsity (fewer instructions, and the C writes them once)."""
    return ca.sparsify(ca.horzcat(body_regressor(chain, theta, dtheta, ddtheta),
                      joint_regressor(chain, dtheta, ddtheta, friction, armature)))


def kinetic_regressor(chain, links, dtheta, friction=False, armature=False):
    """y_T, 1 x p, with T = y_T π: per body, with v_i the velocity of frame i's origin,

        T_i = ½ m |v|² + hᵀ (v × ω) + ½ ωᵀ J ω,

    so m takes ½ |v|², h takes v × ω and J takes ½ ωᵀ L(ω); the rotor ½ θ̇_j² goes to IA_j,
    and friction stores no energy.
    """
    bodies = [ca.horzcat(0.5 * ca.sumsqr(link.velocity), ca.cross(link.velocity, link.omega).T,
                         0.5 * link.omega.T @ inertia_columns(link.omega)) for link in links]
    return ca.horzcat(*bodies, *_joint_entries(chain, no_friction, 0.5 * dtheta ** 2, friction, armature))


def potential_regressor(chain, links, friction=False, armature=False):
    """y_V, 1 x p, with V = y_V π: V_i = -m g·o_i - g_iᵀ h (``Link.height`` = g·o_i, g_i in frame i)."""
    bodies = [ca.horzcat(-link.height, -link.gravity.T, ca.SX(1, 6)) for link in links]
    return ca.horzcat(*bodies, *_joint_entries(chain, no_friction, ca.SX.zeros(chain.n), friction, armature))


def dissipation_regressor(chain, dtheta, friction=False, armature=False):
    """y_D, 1 x p, with the power friction dissipates Π^D = θ̇ᵀ τ_friction = y_D π: θ̇_j² for
    FV_j and |θ̇_j| for FC_j (θ̇_j sign θ̇_j), zero elsewhere (the armature stores energy in T)."""
    return ca.horzcat(ca.SX(1, 10 * chain.n),
                      *_joint_entries(chain, lambda j: (dtheta[j] ** 2, ca.fabs(dtheta[j])), ca.SX.zeros(chain.n),
                                      friction, armature))


def no_friction(j):
    """The friction parameters' entries of T and V: friction stores no energy."""
    return 0, 0


def _joint_entries(chain, friction_entries, armature_entries, friction, armature):
    """The joints' entries of an energy regressor, in π's order (FV_j, FC_j, IA_j);
    friction_entries: a function of j giving (FV_j's, FC_j's)."""
    out = []
    for j in range(chain.n):
        out += [ca.SX(x) for x in friction_entries(j)] if friction else []
        out += [armature_entries[j]] if armature else []
    return out
