"""Planar nR arms, the seed's worked example: revolute joints about z, links along x."""

import numbers

import casadi as ca
import numpy as np

from ..errors import SerialdynError, describe
from .chain import Body, Frame, Joint, make_chain, nonnegative, validated_body
from .symbols import Symbols

_Z = ca.SX([0, 0, 1])
# Far beyond any real arm; a larger n is a typo that would take hours to derive.
MAX_LINKS = 1000


def planar(n=None, *, lengths=None, masses=None, inertias=None, com=0.5, gravity=None,
           viscous=None, coulomb=None, armature=None, name=None, strict=False):
    """A planar arm of n revolute joints moving in the X–Y plane.

    ``sd.planar(3)`` is the seed's example: symbols a1..an (link lengths), m1..mn (masses),
    I1..In (centroidal moments normal to the plane) and g; mass centre i at ``com`` · a_i
    along link i (the midpoint by default); gravity g along -Y; theta_i the angle of link i
    relative to link i-1. Any list may give numbers, names or SX instead of the default
    symbols; ``com`` is one fraction or one per link. ``gravity`` defaults to the symbol
    ``g`` when nothing numeric is given, otherwise to 9.81.

    Each link is modelled as a slender rod along its x axis: inertia diag(0, I_i, I_i).
    ``strict`` is accepted for symmetry with the other descriptions (a rod always obeys the
    triangle inequality).
    """
    given = {k: v for k, v in (("lengths", lengths), ("masses", masses), ("inertias", inertias))
             if v is not None}
    n = _count(n, given)
    symbols = Symbols()
    # Lengths, masses and moments are >= 0 (unlike DH a and d, which are signed offsets).
    lengths = _column(lengths, "a", n, "lengths", _nonnegative(symbols))
    masses = _column(masses, "m", n, "masses", _nonnegative(symbols))
    inertias = _column(inertias, "I", n, "inertias", _nonnegative(symbols))
    if gravity is None:
        gravity = "g" if not given else 9.81
    g = symbols.scalar(gravity, "gravity")
    fractions = _column(com if isinstance(com, (list, tuple)) else [com] * n, None, n, "com", symbols.scalar)
    extras = [_extra(values, key, n, symbols) for key, values in
              (("viscous", viscous), ("coulomb", coulomb), ("armature", armature))]

    joints, bodies = [], []
    for i in range(n):
        placement = ca.vertcat(lengths[i - 1], 0, 0) if i else ca.SX.zeros(3)
        joints.append(Joint(f"joint{i + 1}", "revolute", ca.SX.eye(3), placement, _Z,
                            *(e[i] for e in extras)))
        body = Body(masses[i], ca.vertcat(fractions[i] * lengths[i], 0, 0),
                    [[0, 0, 0], [0, inertias[i], 0], [0, 0, inertias[i]]])
        bodies.append(validated_body(body, symbols, f"bodies[{i}]", strict))
    tool = Frame("tool", n, ca.SX.eye(3), ca.vertcat(lengths[-1], 0, 0))   # the end of link n
    return make_chain(name or f"planar{n}r", joints, bodies, ca.vertcat(0, -g, 0), symbols,
                      source=f"serialdyn.planar({n})", frames=[tool])


def _count(n, given):
    sizes = {k: len(v) for k, v in given.items() if hasattr(v, "__len__")}
    if n is None:
        if not sizes:
            raise SerialdynError("n: None was given and no lists; expected the number of links or lengths=[...]")
        n = next(iter(sizes.values()))
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or not 1 <= n <= MAX_LINKS:
        raise SerialdynError(f"n: {describe(n)} is not a number of links; expected an integer from 1 to {MAX_LINKS}")
    for key, size in sizes.items():
        if size != n:
            raise SerialdynError(f"{key}: {size} entries for {n} links; expected {n}")
    return int(n)


def _column(values, prefix, n, field, read):
    """n values read one by one; the symbols prefix1..prefixn when none are given."""
    if values is None:
        values = [f"{prefix}{i + 1}" for i in range(n)]
    return [read(v, f"{field}[{i}]") for i, v in enumerate(_listed(values, n, field))]


def _extra(values, field, n, symbols):
    if values is None:
        return [ca.SX(0)] * n
    return _column(values, None, n, field, _nonnegative(symbols))


def _nonnegative(symbols):
    return lambda value, field: nonnegative(value, symbols, field)


def _listed(values, n, field):
    if isinstance(values, np.ndarray) and values.ndim == 1:    # as sd.dh takes its columns
        values = values.tolist()
    if not isinstance(values, (list, tuple)):
        raise SerialdynError(f"{field}: {describe(values)} is not a list; expected {n} values")
    if len(values) != n:
        raise SerialdynError(f"{field}: {len(values)} entries for {n} links; expected {n}")
    return values
