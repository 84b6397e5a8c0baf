"""Rotations and vectors in CasADi SX, with exact 0 and ±1 where the numbers allow: the
geometry that descriptions (DH, URDF) and mechanics share.

Exact constants matter: CasADi drops products with an exact 0 and multiplications by an
exact 1, so a right angle kept as cos(pi/2) = 6e-17 costs operations at every step.
"""

import casadi as ca
import numpy as np

EXACT = 1e-12


def snap(value, tol=EXACT):
    """A number moved onto 0, +1 or -1 when it lies within ``tol`` of one of them."""
    for exact in (0.0, 1.0, -1.0):
        if abs(value - exact) <= tol:
            return exact
    return value


def constant_matrix(array, tol=EXACT):
    """A numeric matrix as SX, each entry snapped onto 0 or ±1 within ``tol``."""
    array = np.atleast_2d(np.asarray(array, dtype=float))
    return ca.SX(ca.DM([[snap(float(x), tol) for x in row] for row in array]))


def cos_sin(angle, tol=EXACT):
    """cos and sin of an SX angle: exact numbers for a constant angle, symbolic otherwise."""
    if angle.is_constant():
        value = float(angle)
        return ca.SX(snap(np.cos(value), tol)), ca.SX(snap(np.sin(value), tol))
    return ca.cos(angle), ca.sin(angle)


def rot_x(angle):
    """Rotation by ``angle`` about x."""
    c, s = cos_sin(angle)
    return ca.blockcat([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(angle):
    """Rotation by ``angle`` about y."""
    c, s = cos_sin(angle)
    return ca.blockcat([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(angle):
    """Rotation by ``angle`` about z."""
    c, s = cos_sin(angle)
    return ca.blockcat([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def rpy(roll, pitch, yaw):
    """URDF's fixed-axis roll–pitch–yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def rpy_numbers(roll, pitch, yaw, tol=EXACT):
    """``rpy`` of three numbers as a numpy array, bit for bit: the same snapped cosines and
    sines, the same products (Rz Ry first), the same sums. A URDF has one per <origin>, and
    building it in SX costs a hundred times more, which a file of 20,000 links feels."""
    (cr, sr), (cp, sp), (cy, sy) = ((snap(np.cos(a), tol), snap(np.sin(a), tol)) for a in (roll, pitch, yaw))
    zy = ((cy * cp, -sy, cy * sp), (sy * cp, cy, sy * sp), (-sp, 0.0, cp))
    x = ((1.0, 0.0, 0.0), (0.0, cr, -sr), (0.0, sr, cr))
    return np.array([[_dot(row, [x[k][j] for k in range(3)]) for j in range(3)] for row in zy])


def _dot(a, b):
    """Σ a_k b_k, leaving out the products with an exact 0 as CasADi does."""
    terms = [u * v for u, v in zip(a, b) if u != 0 and v != 0]
    return sum(terms[1:], terms[0]) if terms else 0.0


def skew(v):
    """The cross-product matrix [v]x, so that [v]x u = v x u."""
    return ca.blockcat([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


_AXES = {(1, 0, 0): rot_x, (0, 1, 0): rot_y, (0, 0, 1): rot_z}


def axis_rotation(axis, angle):
    """Rotation by ``angle`` about the unit vector ``axis`` (Rodrigues' formula).

    Coordinate axes get their sparse closed form, so that Rz(q) carries no (1 - cos q) terms.
    """
    if axis.is_constant():
        # compared as floats, never rounded to ints: a NaN or huge entry is just no match
        key = tuple(float(axis[k]) for k in range(3))
        for unit, rot in _AXES.items():
            if key == unit:
                return rot(angle)
            if key == tuple(-u for u in unit):
                return rot(-angle)
    c, s = ca.cos(angle), ca.sin(angle)
    return c * ca.SX.eye(3) + s * skew(axis) + (1 - c) * (axis @ axis.T)


def transform(rotation, translation):
    """The 4x4 homogeneous transform [R p; 0 1]."""
    return ca.vertcat(ca.horzcat(rotation, translation), ca.SX([[0, 0, 0, 1]]))
