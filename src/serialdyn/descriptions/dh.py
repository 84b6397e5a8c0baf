"""Denavit–Hartenberg tables, standard and modified (Craig), as chains.

Standard (Denavit–Hartenberg, Spong): row i gives the transform from frame i-1 to frame i,

    A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i),

joint i moving about (or along) z_{i-1}; frame i sits at the far end of link i with z_i on
joint i+1's axis, and body i's mass centre and inertia are given in that frame i.

Modified (Craig): row i holds a_{i-1}, alpha_{i-1}, d_i, theta_i and

    A_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i),

joint i moving about (or along) z_i; frame i sits on joint i's axis, and body i is given in
that frame i.

In both, the joint variable adds to theta_i (revolute) or to d_i (prismatic).
"""

from collections.abc import Mapping

import casadi as ca

from ..errors import SerialdynError, describe
from ..geometry.rotations import rot_x, rot_z
from .chain import Body, Frame, Joint, joint_kind, joint_name, make_chain, nonnegative, rigid_transform, validated_body
from .symbols import Symbols

CONVENTIONS = ("standard", "modified")
_REQUIRED = ("a", "alpha", "d", "theta")
_OPTIONAL = ("joint", "name", "viscous", "coulomb", "armature")
_Z = ca.SX([0, 0, 1])


def dh(rows, convention="standard", bodies=None, gravity=(0, 0, -9.81), base=None, name="dh", strict=False):
    """A chain from a DH table.

    rows: one mapping per joint with keys a, alpha, d, theta and optionally joint
    ("revolute", the default, or "prismatic"), name, viscous, coulomb, armature.
    bodies: one sd.Body per joint (mass, mass centre and 3x3 centroidal inertia, in link frame
    i of the chosen convention; see the module docstring). gravity: in the world frame.
    base: optional 4x4 rigid transform of the frame 0 in the world frame (its rotation in
    numbers, orthonormal with det +1 to chain.RIGID_TOLERANCE; bottom row 0 0 0 1). strict: refuse
    inertias that no rigid body has instead of warning (sd.PhysicalConsistencyWarning).
    """
    return dh_chain(rows, convention, bodies, gravity, base, name, strict)


def dh_chain(rows, convention, bodies, gravity, base, name, strict, rows_field="rows", bodies_field="bodies"):
    """sd.dh, its errors naming the rows and bodies ``rows_field[k]`` and ``bodies_field[k]``
    (a chain file's are both ``links[k]``)."""
    if convention not in CONVENTIONS:
        raise SerialdynError(f"convention: {describe(convention)} is unknown; expected one of {CONVENTIONS}")
    if not isinstance(rows, (list, tuple)) or not rows:
        raise SerialdynError(f"{rows_field}: {describe(rows)} is not a DH table; expected a non-empty list of rows")
    if not isinstance(bodies, (list, tuple)) or len(bodies) != len(rows):
        raise SerialdynError(
            f"{bodies_field}: {describe(bodies)} does not match the {len(rows)} rows; expected one sd.Body per row"
        )
    symbols = Symbols()
    table = [_row(row, f"{rows_field}[{k}]", k, symbols) for k, row in enumerate(rows)]
    base_rotation, base_translation = rigid_transform(base, symbols, "base")
    g = symbols.vector(gravity, 3, "gravity")

    joints, links, frames = [], [], []
    placement = (base_rotation, base_translation)
    for k, row in enumerate(table):
        kind, a, alpha, d, theta = row["joint"], row["a"], row["alpha"], row["d"], row["theta"]
        if convention == "modified":
            rotation = placement[0] @ rot_x(alpha) @ rot_z(theta)
            translation = placement[0] @ ca.vertcat(a, 0, 0) + placement[1] + placement[0] @ rot_x(alpha) @ ca.vertcat(0, 0, d)
            body_frame = (ca.SX.eye(3), ca.SX.zeros(3))
            after = (ca.SX.eye(3), ca.SX.zeros(3))
        else:
            rotation, translation = placement
            after = (rot_z(theta) @ rot_x(alpha), rot_z(theta) @ ca.vertcat(a, 0, d))
            body_frame = after
        joints.append(Joint(row["name"], kind, rotation, translation, _Z,
                            row["viscous"], row["coulomb"], row["armature"]))
        body = validated_body(bodies[k], symbols, f"{bodies_field}[{k}]", strict)
        links.append(_in_joint_frame(body, *body_frame))
        frames.append(Frame(f"link{k + 1}", k + 1, *body_frame))
        placement = after
    # Link i is DH frame i, the last one the tool; in the standard convention not the joint's frame.
    frames.append(Frame("tool", len(table), *body_frame))
    return make_chain(name, joints, links, g, symbols, source=f"serialdyn.dh({convention})", frames=frames)


def _row(row, field, k, symbols):
    if not isinstance(row, Mapping):
        raise SerialdynError(f"{field}: {describe(row)} is not a mapping; expected keys {_REQUIRED}")
    missing = [key for key in _REQUIRED if key not in row]
    unknown = [key for key in row if key not in _REQUIRED + _OPTIONAL]
    if missing or unknown:
        raise SerialdynError(
            f"{field}: keys {sorted(row)} lack {missing} or have unknown {unknown}; "
            f"expected {_REQUIRED} and optionally {_OPTIONAL}"
        )
    out = {key: symbols.scalar(row[key], f"{field}.{key}") for key in _REQUIRED}
    out["joint"] = joint_kind(row.get("joint", "revolute"), f"{field}.joint")
    out["name"] = joint_name(row.get("name", f"joint{k + 1}"), f"{field}.name")
    for key in ("viscous", "coulomb", "armature"):
        out[key] = nonnegative(row.get(key, 0), symbols, f"{field}.{key}")
    return out


def _in_joint_frame(body, rotation, translation):
    """Body data moved from DH frame i into joint i's frame: c' = R c + p, I' = R I R^T."""
    return Body(body.mass, rotation @ body.com + translation, rotation @ body.inertia @ rotation.T)
