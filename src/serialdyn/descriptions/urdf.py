"""URDF serial chains: the path from the root link to a tip link, as a Chain.

URDF's frame convention is the Chain's (see chain.py), so a movable joint on the path
becomes one Joint as it stands, its placement composed with those of the fixed joints
before it. Every other joint is frozen: fixed joints, and joints hanging off the path,
which are locked at zero (a mimic joint at its offset). Each frozen link is lumped into
the body it rides on, mass, mass centre and inertia combined by the parallel-axis theorem:

    m = Σ m_k,   c = Σ m_k c_k / m,   I = Σ [R_k I_k R_kᵀ + m_k (|d_k|² 1 - d_k d_kᵀ)],   d_k = c_k - c

Parsed with the standard library's expat, names taken literally as urdfdom takes them;
meshes, limits, transmissions and every prefixed name (xacro:, drake:, gazebo's) are ignored.
"""

import math
import re
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from ..errors import SerialdynError, describe
from ..geometry.rotations import EXACT, axis_rotation, constant_matrix, rpy_numbers
from .chain import Body, Frame, Joint, make_chain, nonnegative, validated_body
from .symbols import MAGNITUDE, Symbols
from .xmlfile import file_path, read_xml

MOVABLE = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic"}
KINDS = tuple(MOVABLE) + ("fixed",)
MAX_SHOWN = 12
MAX_SNAP = 1e-2
# The default snap: pi/2 as a URDF writes it to eleven or more digits is pi/2 (the Kinova's
# 1.57079632679 is 4.9e-12 off); the model moves by ~1e-11. The UR3 gripper's 1.570796325
# (1.8e-9 off) stays: rounded, it would move that arm's I by 1e-9 relative.
DIGITS = 1e-10
# A number as urdfdom reads one (C's strtod, whole string): no "1_000" or non-ASCII digits,
# which Python's float() would take.
NUMBER = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?")
# Drake's and Gazebo's name for the fixed world: a parent that need not be defined as a link.
WORLD = "world"


@dataclass(frozen=True)
class Inertial:
    """A link's <inertial>, in the link frame: mass, mass centre, inertia about the mass centre."""

    link: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True)
class UrdfJoint:
    """A <joint>: its placement (rotation, translation) in the parent link's frame, then its motion."""

    name: str
    kind: str
    parent: str
    child: str
    rotation: np.ndarray
    translation: np.ndarray
    axis: np.ndarray
    damping: float
    friction: float
    mimic: str = None
    mimic_multiplier: float = 1.0
    mimic_offset: float = 0.0

    @property
    def movable(self):
        return self.kind in MOVABLE


@dataclass(frozen=True)
class Tree:
    """A URDF's links and joints, checked to form one tree below ``root``, indexed by link
    (``below``: the joints a link is the parent of; ``above``: the joint it is the child of)."""

    name: str
    links: dict
    joints: dict
    root: str
    below: dict
    above: dict

    def children(self, link):
        return self.below.get(link, ())

    def parent_joint(self, link):
        return self.above.get(link)


def from_urdf(path, tip=None, snap=None, gravity=(0.0, 0.0, -9.81), friction=True, strict=False):
    """The serial chain from a URDF's root link to ``tip``.

    path: a str or pathlib.Path. tip: a link name; by default the end of the one longest
    chain that loads (no mimic joint on it or copying it), links fixed beyond it included,
    when only one does. snap: a tolerance in radians that rounds <origin rpy> angles near a
    multiple of pi/2 onto it and unit-axis components near 0 onto 0. The default, 1e-10,
    takes pi/2 written to eleven or more digits (1.57079632679) as pi/2; 0 keeps
    the file's digits (only float noise within 1e-12 is made exact); 1e-5 also rounds
    rpy="1.5708 0 0", which changes the model slightly. gravity: in the root link's frame.
    friction: True imports <dynamics damping friction> as viscous and Coulomb joint
    friction, False leaves it out.
    strict: refuse inertias that no rigid body has instead of warning
    (sd.PhysicalConsistencyWarning).
    """
    if not isinstance(friction, bool):
        raise SerialdynError(f"friction: {describe(friction)} is not True or False; expected a bool")
    tree = read_tree(path, _tolerance(snap))
    tip = default_tip(tree) if tip is None else _known_tip(tree, tip)
    on_path = path_to(tree, tip)
    movable = [j for j in on_path if j.movable]
    if not movable:
        raise SerialdynError(
            f"tip: the path from {tree.root!r} to {tip!r} has no movable joint; "
            "expected a tip beyond at least one revolute, continuous or prismatic joint"
        )
    _check_frozen(tree, on_path)
    placements, parts, frames = _frames(tree, movable)
    symbols = Symbols()
    joints, bodies = [], []
    for i, joint in enumerate(movable):
        rotation, translation = placements[joint.name]
        damping, coulomb = (joint.damping, joint.friction) if friction else (0.0, 0.0)
        joints.append(Joint(
            joint.name, MOVABLE[joint.kind], constant_matrix(rotation), constant_matrix(translation[:, None]),
            constant_matrix(joint.axis[:, None]),
            nonnegative(damping, symbols, f"joint {joint.name!r} <dynamics damping>"),
            nonnegative(coulomb, symbols, f"joint {joint.name!r} <dynamics friction>"),
        ))
        bodies.append(_body(joint.child, parts.get(i + 1, []), symbols, strict))
    g = symbols.vector(gravity, 3, "gravity")
    links = [j.child for j in movable]
    if "tool" not in frames:   # the tool is the tip link, unless a link has that name
        frames["tool"] = frames[tip]
    fixed = [Frame(link, body, constant_matrix(R), constant_matrix(p[:, None]))
             for link, (body, R, p) in frames.items() if link not in links and link != tree.root]
    return make_chain(tree.name, joints, bodies, g, symbols, link_names=links, source=str(path),
                      frames=fixed, base=tree.root)


def _tolerance(snap):
    """The rounding tolerance for angles and axes: DIGITS by default, never below EXACT."""
    if snap is None:
        return DIGITS
    if isinstance(snap, bool) or not isinstance(snap, (int, float)) or not 0 <= snap <= MAX_SNAP:
        raise SerialdynError(
            f"snap: {describe(snap)} is not a tolerance; expected a number of radians from 0 to {MAX_SNAP}, e.g. 1e-5"
        )
    return max(float(snap), EXACT)


# Reading the file

def read_tree(path, tol=EXACT):
    """The links and joints of a URDF file, checked to form one tree."""
    path = file_path(path, "a URDF file")
    root, _ = read_xml(path, "a URDF file")
    if root.tag != "robot":
        raise SerialdynError(f"{path.name}: the top element is <{root.tag}>; expected <robot>")
    links = _unique(root, "link", lambda e, name: _inertial(e, name, tol))
    if not links:
        raise SerialdynError(f"{path.name}: <robot> has no <link> elements; expected at least one")
    joints = _unique(root, "joint", lambda e, name: _joint(e, name, tol))
    if WORLD not in links and any(j.parent == WORLD for j in joints.values()):
        links[WORLD] = None
    return _tree(root.get("name") or path.stem, links, joints)


def _unique(root, tag, parse):
    """name -> parsed element, for every <tag> directly under <robot>."""
    out = {}
    for k, element in enumerate(root.findall(tag)):
        name = element.get("name")
        if not name:
            raise SerialdynError(f"<{tag}> number {k + 1}: no name attribute; expected <{tag} name=\"...\">")
        if name in out:
            raise SerialdynError(f"{tag} {name!r}: defined twice; expected unique {tag} names")
        out[name] = parse(element, name)
    return out


def _inertial(link, name, tol):
    """A link's Inertial moved into the link frame (c = p, I = R I_o Rᵀ), or None for none."""
    element = link.find("inertial")
    if element is None:
        return None
    field = f"link {name!r} <inertial>"
    rotation, com = _origin(element, field, tol)
    mass = _number(_child(element, "mass", field), "value", f"{field} <mass>")
    tensor = _child(element, "inertia", field)
    xx, yy, zz, xy, xz, yz = (_number(tensor, k, f"{field} <inertia>") for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"))
    inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    return Inertial(name, mass, com, _rotated(inertia, rotation))


def _joint(element, name, tol):
    field = f"joint {name!r}"
    kind = element.get("type")
    if kind not in KINDS:
        raise SerialdynError(
            f"{field}: type {describe(kind)} is not supported; expected one of {KINDS} "
            "(floating and planar joints do not make a fixed-base serial chain)"
        )
    rotation, translation = _origin(element, field, tol)
    dynamics = element.find("dynamics")
    mimic = element.find("mimic")
    return UrdfJoint(
        name, kind, _link_of(element, "parent", field), _link_of(element, "child", field),
        rotation, translation, _axis(element, field, tol),
        _number(dynamics, "damping", f"{field} <dynamics>", 0.0) if dynamics is not None else 0.0,
        _number(dynamics, "friction", f"{field} <dynamics>", 0.0) if dynamics is not None else 0.0,
        _link_of(element, "mimic", field, attribute="joint") if mimic is not None else None,
        _number(mimic, "multiplier", f"{field} <mimic>", 1.0) if mimic is not None else 1.0,
        _number(mimic, "offset", f"{field} <mimic>", 0.0) if mimic is not None else 0.0,
    )


def _link_of(element, tag, field, attribute="link"):
    value = _child(element, tag, field).get(attribute)
    if not value:
        raise SerialdynError(f"{field} <{tag}>: no {attribute} attribute; expected <{tag} {attribute}=\"...\">")
    return value


def _child(element, tag, field):
    found = element.find(tag)
    if found is None:
        raise SerialdynError(f"{field}: no <{tag}>; expected one")
    return found


def _origin(element, field, tol):
    """An <origin xyz rpy> as (R, p); identity when absent, as URDF specifies."""
    origin = element.find("origin")
    if origin is None:
        return np.eye(3), np.zeros(3)
    xyz = _numbers(origin.get("xyz", "0 0 0"), f"{field} <origin xyz>")
    angles = [_right_angle(a, tol) for a in _numbers(origin.get("rpy", "0 0 0"), f"{field} <origin rpy>")]
    return _exact(rpy_numbers(*angles)), _exact(xyz)


def _right_angle(angle, tol):
    """An angle moved onto the nearest multiple of pi/2 when it lies within ``tol`` of it."""
    nearest = round(angle / (math.pi / 2)) * (math.pi / 2)
    return nearest if abs(angle - nearest) <= tol else angle


def _axis(element, field, tol):
    """The unit joint axis (URDF's default is x), components within ``tol`` of 0 made exact.

    Only its direction counts, so any finite components are taken: divided by the largest
    first, so that neither |v|² of "1e200 1e200 0" overflows nor that of "1e-300 0 0" underflows.
    """
    axis = element.find("axis")
    values = _numbers(axis.get("xyz", "1 0 0") if axis is not None else "1 0 0", f"{field} <axis xyz>", bound=None)
    largest = np.max(np.abs(values))
    if largest == 0:
        if element.get("type") == "fixed":
            return values
        raise SerialdynError(f"{field} <axis xyz>: {axis.get('xyz')!r} is the zero vector; expected a direction")
    unit = values / largest
    unit /= np.linalg.norm(unit)
    unit[np.abs(unit) <= tol] = 0.0
    return _exact(unit / np.linalg.norm(unit))


def _numbers(text, field, count=3, bound=MAGNITUDE):
    """``count`` numbers, each finite and (unless ``bound`` is None) at most ``bound`` in
    magnitude, so that the products the dynamics form of them cannot overflow."""
    parts = text.split()
    if len(parts) != count or not all(NUMBER.fullmatch(p) for p in parts):
        expected = "a finite number" if count == 1 else f"{count} finite numbers separated by spaces"
        raise SerialdynError(f"{field}: {text!r} is not {expected}")
    values = [float(p) for p in parts]
    if bound is not None and not all(abs(v) <= bound for v in values):
        raise SerialdynError(f"{field}: {text!r} is beyond ±{bound:g}; expected numbers of magnitude at most {bound:g}")
    if not all(math.isfinite(v) for v in values):
        raise SerialdynError(f"{field}: {text!r} overflows; expected finite numbers")
    return np.array(values)


def _number(element, attribute, field, default=None):
    text = element.get(attribute)
    if text is None and default is not None:
        return default
    if text is None:
        raise SerialdynError(f"{field}: no {attribute} attribute; expected {attribute}=\"<number>\"")
    return float(_numbers(text, f"{field} {attribute}", count=1)[0])


def _exact(array):
    """Entries within 1e-12 of 0 or ±1 made exact: float noise, whatever the tolerance
    (spatial.snap on every entry at once)."""
    out = np.array(array, dtype=float)
    nearest = np.clip(np.round(out), -1.0, 1.0) + 0.0   # + 0.0: snap's 0 is +0, never -0
    close = np.abs(out - nearest) <= EXACT
    out[close] = nearest[close]
    return out


def _tree(name, links, joints):
    """The Tree, after checking that the joints form one: each link the child of at most one
    joint, one root, every link reached from it."""
    above, below = {}, {}
    for joint in joints.values():
        for end in (joint.parent, joint.child):
            if end not in links:
                raise SerialdynError(f"joint {joint.name!r}: link {end!r} is not defined; expected one of the <link> names")
        if joint.child in above:
            raise SerialdynError(
                f"link {joint.child!r}: child of both joints {above[joint.child].name!r} and {joint.name!r}; "
                "expected a tree (each link the child of at most one joint)"
            )
        above[joint.child] = joint
        below.setdefault(joint.parent, []).append(joint)
    roots = [link for link in links if link not in above]
    if len(roots) != 1:
        found = f"several root links {roots}" if roots else "no root link (the joints form a cycle)"
        raise SerialdynError(f"links: {found}; expected exactly one link that is no joint's child")
    tree = Tree(name, links, joints, roots[0], below, above)
    cycle = sorted(set(links) - {roots[0]} - {j.child for j in _walk(tree)})
    if cycle:
        raise SerialdynError(f"links {cycle}: not reachable from the root link {roots[0]!r}; the joints form a cycle")
    return tree


# The path and the frozen rest

def default_tip(tree):
    """The child of the last movable joint of the one longest chain that loads, when there is one.

    A chain loads when no joint on it is a mimic joint or copied by one. Links fixed beyond
    its last movable joint end the same chain (they lump into its last body), so with several
    chains the message lists them too, and only tips that load.
    """
    if not any(j.movable for j in tree.joints.values()):
        raise SerialdynError(f"{tree.name}: no revolute, continuous or prismatic joint; expected a chain to move")
    ends = _chain_ends(tree)
    if len(ends) == 1:
        return ends[0].child
    if not ends:
        raise SerialdynError(
            f"{tree.name}: every movable joint is a mimic joint, copied by one or beyond one; "
            "expected a chain of independent revolute, continuous or prismatic joints"
        )
    chains = sorted(_chain_end(tree, end.child) for end in ends)
    shown = ", ".join(chains[:MAX_SHOWN]) + (f", ... ({len(chains)} chains)" if len(chains) > MAX_SHOWN else "")
    raise SerialdynError(
        f"tip: not given and the movable joints end at several links: {shown}; "
        "expected tip= naming the link the chain ends at"
    )


def _chain_end(tree, link):
    """A chain's last link, and the outermost links fixed beyond it, which end the same chain."""
    fixed = _fixed_beyond(tree, link)
    if not fixed:
        return repr(link)
    shown = ", ".join(map(repr, fixed[:3])) + (f" and {len(fixed) - 3} more" if len(fixed) > 3 else "")
    return f"{link!r} (or, fixed beyond it, {shown})"


def _chain_ends(tree):
    """The movable joints that end a chain that loads: no joint on their path is, or is
    copied by, a movable mimic joint, and no such joint lies beyond them."""
    copied = {j.mimic for j in tree.joints.values() if j.movable and j.mimic is not None}
    order = _walk(tree)
    loads = {tree.root: True}
    for joint in order:
        independent = not (joint.movable and (joint.mimic is not None or joint.name in copied))
        loads[joint.child] = loads[joint.parent] and independent
    extended = set()
    for joint in reversed(order):
        if joint.child in extended or (joint.movable and loads[joint.child]):
            extended.add(joint.parent)
    return [j for j in order if j.movable and loads[j.child] and j.child not in extended]


def _fixed_beyond(tree, link):
    """The outermost links reached from ``link`` through fixed joints only, sorted."""
    out, frontier = [], [link]
    while frontier:
        current = frontier.pop()
        below = [j.child for j in tree.children(current) if j.kind == "fixed"]
        if not below and current != link:
            out.append(current)
        frontier.extend(below)
    return sorted(out)


def _known_tip(tree, tip):
    if not isinstance(tip, str) or tip not in tree.links:
        names = sorted(tree.links)
        shown = ", ".join(names[:MAX_SHOWN]) + (f", ... ({len(names)} links)" if len(names) > MAX_SHOWN else "")
        raise SerialdynError(f"tip: {describe(tip)} is not a link of {tree.name!r}; expected one of {shown}")
    return tip


def path_to(tree, tip):
    """The joints from the root link to ``tip``, root first."""
    path, link = [], tip
    while link != tree.root:
        joint = tree.parent_joint(link)
        path.append(joint)
        link = joint.parent
    return path[::-1]


def _check_frozen(tree, on_path):
    """Movable mimic joints: refused on the path; off it, frozen unless the joint they copy moves."""
    names = {j.name for j in on_path}
    for joint in tree.joints.values():
        if not joint.movable or joint.mimic is None:
            continue
        if joint.mimic not in tree.joints:
            raise SerialdynError(f"joint {joint.name!r} <mimic>: {joint.mimic!r} is not a joint; expected a joint name")
        if joint.name in names:
            raise SerialdynError(
                f"joint {joint.name!r}: a mimic joint on the path to the tip; expected independent joints "
                "(choose a tip whose path has no mimic joint)"
            )
        if joint.mimic in names and tree.joints[joint.mimic].movable:
            raise SerialdynError(
                f"joint {joint.name!r}: mimics {joint.mimic!r}, which moves on the path to the tip, so it "
                "cannot be locked; expected a tip whose path moves no joint that a mimic joint copies"
            )


def _frames(tree, movable):
    """Each movable path joint's placement in the frame of the body before it, each body's
    parts, and every link's (body, rotation, origin) in its body's frame.

    Walks the tree from the root carrying, for every link, the body it rides on (0 is the
    base) and its frame in that body's frame: a movable joint on the path starts a new body,
    every other joint composes its placement (and a mimic joint's locked offset).
    """
    index = {joint.name: k + 1 for k, joint in enumerate(movable)}
    locked = _locked_positions(tree)
    placements, parts = {}, {}
    frames = {tree.root: (0, np.eye(3), np.zeros(3))}
    for joint in _walk(tree):
        body, R, p = frames[joint.parent]
        rotation, translation = _exact(R @ joint.rotation), _exact(p + R @ joint.translation)
        _composed_within_magnitude(joint, translation)
        if joint.name in index:
            placements[joint.name] = (rotation, translation)
            frames[joint.child] = (index[joint.name], np.eye(3), np.zeros(3))
        else:
            spin, slide = _locked_motion(joint, locked.get(joint.name, 0.0))
            frames[joint.child] = (body, _exact(rotation @ spin), _exact(translation + rotation @ slide))
    for link, (body, R, p) in frames.items():
        inertial = tree.links[link]
        if body and inertial is not None:
            parts.setdefault(body, []).append(Inertial(link, inertial.mass, R @ inertial.com + p, _rotated(inertial.inertia, R)))
    return placements, parts, frames


def _composed_within_magnitude(joint, translation):
    """Placements within MAGNITUDE can add up beyond it along a row of fixed joints."""
    if not np.all(np.abs(translation) <= MAGNITUDE):
        raise SerialdynError(
            f"joint {joint.name!r} <origin xyz>: composed with the fixed joints before it, its position "
            f"{translation.tolist()} is beyond ±{MAGNITUDE:g}; expected positions of magnitude at most {MAGNITUDE:g}"
        )


def _walk(tree):
    """The joints parent before child, from the root."""
    frontier, out = [tree.root], []
    while frontier:
        below = tree.children(frontier.pop())
        out.extend(below)
        frontier.extend(j.child for j in below)
    return out


def _locked_positions(tree):
    """Each movable mimic joint's locked position, q = multiplier q_copied + offset, with every
    independent joint locked at 0 (so a mimic of one sits at its offset).

    A cycle of mimic joints has no such position and is refused.
    """
    positions = {}
    for joint in tree.joints.values():
        copies, current = [], joint
        while current.movable and current.mimic is not None and current.name not in positions:
            names = [copy.name for copy in copies]
            if current.name in names:
                cycle = " -> ".join(map(repr, names[names.index(current.name):] + [current.name]))
                raise SerialdynError(
                    f"joint {current.name!r} <mimic>: the mimic joints {cycle} copy each other in a cycle; "
                    "expected each mimic joint to copy, in the end, an independent joint"
                )
            copies.append(current)
            current = tree.joints[current.mimic]
        q = positions.get(current.name, 0.0)
        for copy in reversed(copies):
            q = copy.mimic_multiplier * q + copy.mimic_offset
            if not abs(q) <= MAGNITUDE:
                raise SerialdynError(
                    f"joint {copy.name!r} <mimic>: its locked position {q!r} is beyond ±{MAGNITUDE:g}; "
                    "expected multipliers and offsets that keep it finite"
                )
            positions[copy.name] = q
    return positions


def _locked_motion(joint, position):
    """A frozen joint's motion: none, or a mimic joint's at its locked ``position``."""
    if not joint.movable or position == 0:
        return np.eye(3), np.zeros(3)
    if joint.kind == "prismatic":
        return np.eye(3), joint.axis * position
    return np.array(ca.DM(axis_rotation(ca.SX(joint.axis), ca.SX(position)))), np.zeros(3)


def _body(link, parts, symbols, strict):
    """Body i: its link and the links frozen onto it, lumped and validated as one rigid body."""
    for part in parts:
        if part.mass < 0:
            raise SerialdynError(f"link {part.link!r} <inertial> <mass>: {part.mass!r} is negative; expected a mass >= 0")
    others = sorted(part.link for part in parts if part.link != link)
    field = f"link {link!r}" + (f" (with {', '.join(others)} lumped into it)" if others else "")
    body = lumped(link, parts)
    if not body.mass <= MAGNITUDE:
        raise SerialdynError(f"{field}: the lumped mass {body.mass!r} is beyond ±{MAGNITUDE:g}; expected a mass of at most {MAGNITUDE:g}")
    return validated_body(Body(body.mass, body.com.tolist(), body.inertia.tolist()), symbols, field, strict)


def lumped(link, parts):
    """One rigid body from several, all in the same frame (the parallel-axis theorem):

        m = Σ m_k,  c = Σ m_k c_k / m,  I = Σ [I_k + m_k (|d_k|² 1 - d_k d_kᵀ)],  d_k = c_k - c
    """
    mass = sum(part.mass for part in parts)
    com = sum((part.mass * part.com for part in parts), np.zeros(3)) / mass if mass else np.zeros(3)
    inertia = np.zeros((3, 3))
    for part in parts:
        d = part.com - com
        inertia += part.inertia + part.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return Inertial(link, mass, com, _symmetric(inertia))


def _rotated(inertia, rotation):
    """R I Rᵀ: an inertia given in a frame rotated by R, expressed in the outer frame."""
    return _symmetric(rotation @ inertia @ rotation.T)


def _symmetric(matrix):
    """Rounding leaves asymmetry of order 1e-20; a Body must be exactly symmetric."""
    return (matrix + matrix.T) / 2
