"""MJCF (MuJoCo) serial chains: the path from the world body to a tip body, as a Chain.

MJCF nests <body> elements in <worldbody>. Each body has a placement (pos and at most one
orientation) in its parent's frame and is moved by the joints it holds, one after the
other in the file's order, as MuJoCo applies them. With q MuJoCo's qpos, a hinge joint of
anchor p (its pos) and reference angle ref moves the body frame F to

    F · T(p) · R(axis, q - ref) · T(-p)

and a slide joint to F · T(axis (q - ref)). So a hinge joint on the path becomes a Joint
placed at its anchor, turned by R(axis, -ref), which is exact because rotations about one
axis commute: its chain frame has the body's axes at the anchor, and what the body carries
sits at -p in that frame. A slide joint is placed at the body's origin shifted by
-ref · axis. Several joints in one body become consecutive joints with massless bodies
between them. Everything off the path is locked at its reference (q = ref, where the file's
placements hold) and lumped into the body it rides on, as from_urdf does.

The chain's frames are MuJoCo's: every body and named site whose pose the chain fixes, at
its xpos and xmat (a hinge's chain frame sits at its anchor, the body's frame at -p in it),
the world body as "world", and "tool" at the tip body.

A body's inertia is its <inertial>, or, by <compiler inertiafromgeom>, the sum of its
geoms' solid inertias (sphere, capsule, cylinder, box, ellipsoid) at their density or mass.
Actuators, tendons, contacts, sensors and visual elements are ignored.
"""

import math
from dataclasses import dataclass
from pathlib import Path, PurePosixPath, PureWindowsPath

import casadi as ca
import numpy as np

from ..errors import SerialdynError, describe
from ..geometry.rotations import axis_rotation, constant_matrix, rot_x, rot_y, rot_z
from .chain import Body, Frame, Joint, make_chain, nonnegative, validated_body
from .symbols import Symbols
from .urdf import Inertial, _exact, _numbers, _rotated, lumped
from . import xmlfile
from .xmlfile import MAX_NESTING, file_path, read_xml

KIND = "an MJCF file"
ANGLE = {"degree": math.pi / 180, "radian": 1.0}
INERTIA_FROM_GEOM = ("false", "true", "auto")
ORIENTATIONS = ("quat", "axisangle", "euler", "xyaxes", "zaxis")
JOINT_TYPES = ("hinge", "slide", "ball", "free")
MOVING = {"hinge": "revolute", "slide": "prismatic"}
# Each solid's size entries: radius; radius, half-length; three half-sizes.
SIZES = {"sphere": 1, "capsule": 2, "cylinder": 2, "box": 3, "ellipsoid": 3}
DENSITY = 1000.0  # MuJoCo's default geom density, kg/m^3
GRAVITY = (0.0, 0.0, -9.81)
# Elements that build bodies or graft models in ways serialdyn does not read.
UNSUPPORTED = ("attach", "replicate", "composite", "flexcomp", "flex", "plugin")
# <compiler> settings that rewrite masses and inertias, with their neutral values.
MASS_SETTINGS = {"boundmass": "0", "boundinertia": "0", "balanceinertia": "false", "settotalmass": "-1"}
MAX_INCLUDE_DEPTH = 8
MAX_FILES = 100


@dataclass(frozen=True)
class Compiler:
    """What <compiler> says about reading the rest: radians per angle unit, Euler sequence,
    when geoms give a body's inertia, and which geom groups count."""

    angle: float
    eulerseq: str
    inertia_from_geom: str
    groups: tuple


@dataclass(frozen=True)
class Physics:
    """What <option> changes in the dynamics: gravity and the passive forces switched on."""

    gravity: np.ndarray
    damping: bool
    frictionloss: bool
    springs: bool
    equality: bool


@dataclass(frozen=True)
class MjcfJoint:
    """A <joint> in its body's frame (frames applied): anchor, unit axis, reference q;
    ``springdamper``: whether a time constant and damping ratio set a spring (and damping)."""

    name: str
    kind: str
    pos: np.ndarray
    axis: np.ndarray
    ref: float
    armature: float
    damping: float
    frictionloss: float
    stiffness: float
    springdamper: bool


@dataclass(frozen=True)
class MjcfBody:
    """A <body>: its placement in its parent's frame, its joints, and ``inertia()``, its
    Inertial in its frame (None: massless), read only for bodies that ride on the chain,
    so that a mesh in a scene's static body is no error."""

    name: str
    parent: int
    rotation: np.ndarray
    translation: np.ndarray
    joints: tuple
    inertia: object


@dataclass(frozen=True)
class MjcfSite:
    """A named <site> (a point a model marks, often its tool): the index of its body and its
    rotation and position in that body's frame."""

    name: str
    body: int
    rotation: np.ndarray
    translation: np.ndarray


@dataclass(frozen=True)
class Model:
    """An MJCF model's bodies in MuJoCo's order (0 is the world, parents before children),
    its named sites by name."""

    name: str
    bodies: tuple
    physics: Physics
    equalities: tuple
    tendons: dict
    sites: dict

    def index(self, name):
        return next(k for k, body in enumerate(self.bodies) if body.name == name)


def from_mjcf(path, tip=None, gravity=None, friction=True, strict=False):
    """The serial chain from an MJCF model's world body to the body ``tip``.

    tip: a body name; by default the end of the chain of hinge and slide joints, when only
    one body ends it. The joint variables are MuJoCo's qpos of the joints on the path.
    gravity: in the world frame; by default the file's <option gravity> (zero when its
    gravity flag is disabled); names or expressions make parameters, as (0, 0, "-g").
    friction: import joint damping and frictionloss as viscous and Coulomb friction.
    strict: refuse inertias that no rigid body has instead of warning
    (sd.PhysicalConsistencyWarning).
    """
    if not isinstance(friction, bool):
        raise SerialdynError(f"friction: {describe(friction)} is not True or False; expected a bool")
    model = read_model(path)
    tip = default_tip(model) if tip is None else _known_tip(model, tip)
    on_path = path_to(model, tip)
    _check_path_joints(model, on_path)
    placements, parts, frames = _frames(model, set(on_path))
    if not placements:
        raise SerialdynError(
            f"tip: the path from the world to {tip!r} has no hinge or slide joint; "
            "expected a tip beyond at least one of them"
        )
    _check_equalities(model, {joint.name for _, joint, _, _ in placements}, [carrier for carrier, _, _ in frames])
    physics, symbols = model.physics, Symbols()
    joints, bodies, names = [], [], []
    for i, (body, joint, rotation, translation) in enumerate(placements):
        field = f"body {body.name!r} joint {joint.name!r}"
        joints.append(Joint(
            joint.name, MOVING[joint.kind], constant_matrix(rotation), constant_matrix(translation[:, None]),
            constant_matrix(joint.axis[:, None]),
            nonnegative(joint.damping if friction and physics.damping else 0.0, symbols, f"{field} damping"),
            nonnegative(joint.frictionloss if friction and physics.frictionloss else 0.0, symbols,
                        f"{field} frictionloss"),
            nonnegative(joint.armature, symbols, f"{field} armature"),
        ))
        last = joint is body.joints[-1]
        names.append(body.name if last else f"{body.name}::{joint.name}")
        bodies.append(_body(names[-1], parts.get(i + 1, []), symbols, strict))
    g = symbols.vector(physics.gravity.tolist(), 3, "<option> gravity") if gravity is None \
        else symbols.vector(gravity, 3, "gravity")
    return make_chain(model.name, joints, bodies, g, symbols, link_names=names, source=str(path),
                      frames=_named_frames(model, frames, tip, names), base="world")


# The path and the frozen rest

def default_tip(model):
    """The body ending the chain of hinge and slide joints, when exactly one does."""
    moving = [k for k, body in enumerate(model.bodies) if any(j.kind in MOVING for j in body.joints)]
    above = set()
    for k in moving:
        parent = model.bodies[k].parent
        while parent > 0 and parent not in above:
            above.add(parent)
            parent = model.bodies[parent].parent
    ends = sorted(model.bodies[k].name for k in moving if k not in above)
    if len(ends) == 1:
        return ends[0]
    if not ends:
        raise SerialdynError(f"{model.name}: no hinge or slide joint; expected a chain to move")
    raise SerialdynError(
        f"tip: not given and the hinge and slide joints end at several bodies {ends}; "
        "expected tip= naming the body the chain ends at"
    )


def _known_tip(model, tip):
    names = [body.name for body in model.bodies[1:]]
    if not isinstance(tip, str) or tip not in names:
        shown = ", ".join(sorted(names)[:12]) + (f", ... ({len(names)} bodies)" if len(names) > 12 else "")
        raise SerialdynError(f"tip: {describe(tip)} is not a body of {model.name!r}; expected one of {shown}")
    return tip


def path_to(model, tip):
    """The indices of the bodies from the world's child to ``tip``, root first."""
    path, k = [], model.index(tip)
    while k > 0:
        path.append(k)
        k = model.bodies[k].parent
    return path[::-1]


def _check_path_joints(model, on_path):
    """Only hinge and slide joints move a serial chain, and no joint spring acts on them."""
    for k in on_path:
        body = model.bodies[k]
        for joint in body.joints:
            field = f"body {body.name!r} joint {joint.name!r}"
            if joint.kind not in MOVING:
                raise SerialdynError(
                    f"{field}: a {joint.kind} joint on the path to the tip; expected hinge or slide joints "
                    "(a ball or free joint is several degrees of freedom at once, not a serial chain's joint; "
                    "choose a tip whose path has none)"
                )
            if joint.springdamper:
                raise SerialdynError(
                    f"{field} springdamper: sets a spring and damping from the joint's inertia, which "
                    "serialdyn does not model; expected damping given as damping, and no spring"
                )
            if joint.stiffness != 0 and model.physics.springs:
                raise SerialdynError(
                    f"{field} stiffness: {joint.stiffness!r} is a joint spring, which serialdyn does not model; "
                    "expected 0 on the path to the tip (or <option><flag spring=\"disable\"/>)"
                )


def _frames(model, on_path):
    """Each path joint's placement in the frame of the chain body before it, each chain
    body's parts, and for every MJCF body the chain body it rides on (0: the base) with the
    body's rotation and origin in that chain body's frame.

    Walks the bodies parents first carrying, for every body, the chain body it rides on
    and its frame in that body's frame: each joint of a path body starts a new chain body
    (at a hinge's anchor), every other joint stays at its reference.
    """
    placements, parts = [], {}
    frames = [(0, np.eye(3), np.zeros(3))]
    for k, body in enumerate(model.bodies[1:], start=1):
        carrier, R, p = frames[body.parent]
        R, p = _exact(R @ body.rotation), _exact(p + R @ body.translation)
        if k in on_path:
            for joint in body.joints:
                placements.append((body, joint, *_placement(joint, R, p)))
                carrier, R, p = len(placements), np.eye(3), (-joint.pos if joint.kind == "hinge" else np.zeros(3))
        frames.append((carrier, R, p))
        inertial = body.inertia() if carrier else None
        if inertial is not None:
            parts.setdefault(carrier, []).append(
                Inertial(body.name, inertial.mass, R @ inertial.com + p, _rotated(inertial.inertia, R)))
    return placements, parts, frames


def _placement(joint, R, p):
    """A joint's placement (rotation, translation) in the chain body's frame, from its body's
    frame (R, p) there: a hinge at its anchor turned by R(axis, -ref), a slide at the body's
    origin moved by -ref · axis, so that the chain's joint variable is MuJoCo's q."""
    if joint.kind == "hinge":
        turn = np.array(ca.DM(axis_rotation(ca.SX(joint.axis[:, None]), ca.SX(-joint.ref))))
        return _exact(R @ turn), _exact(p + R @ joint.pos)
    return R, _exact(p - joint.ref * (R @ joint.axis))


def _named_frames(model, frames, tip, link_names):
    """The chain's frames beyond its links': every MJCF body and site whose pose the chain
    fixes, at MuJoCo's frame of it, and "tool" at the tip body unless a body or site is
    called "tool". A site named like a body or a link is "site:NAME": bodies keep their names."""
    held = _held(model, frames)
    placed = {model.bodies[k].name: frames[k] for k in range(1, len(frames)) if held[k]}
    for site in model.sites.values():
        if held[site.body]:
            carrier, R, p = frames[site.body]
            taken = site.name in placed or site.name in link_names or site.name == "world"
            placed[f"site:{site.name}" if taken else site.name] = (
                carrier, _exact(R @ site.rotation), _exact(p + R @ site.translation))
    placed.setdefault("tool", frames[model.index(tip)])
    return [Frame(name, carrier, constant_matrix(R), constant_matrix(p[:, None]))
            for name, (carrier, R, p) in placed.items()]


def _held(model, frames):
    """Whether the chain fixes each body's pose: it rides on a chain body (locked there), or
    no joint moves it from the world. A joint that does (a free object's, another arm's) is
    not the chain's, so where that body is, the chain does not say."""
    held = [True]
    for k, body in enumerate(model.bodies[1:], start=1):
        held.append(frames[k][0] > 0 or (held[body.parent] and not body.joints))
    return held


def _body(name, parts, symbols, strict):
    """Chain body i: the MJCF bodies riding on it, lumped and validated as one rigid body."""
    others = sorted(part.link for part in parts if part.link != name)
    field = f"body {name!r}" + (f" (with {', '.join(others)} lumped into it)" if others else "")
    body = lumped(name, parts)
    return validated_body(Body(body.mass, body.com.tolist(), body.inertia.tolist()), symbols, field, strict)


def _check_equalities(model, chain_joints, carriers):
    """An active equality constraint may not involve what the chain moves: a joint equality
    naming a chain joint, a connect or weld of a body (or a site on one) riding on the
    chain, a tendon equality over a chain joint or along a spatial tendon. Locking it, or
    dropping it, would change the robot."""
    if not model.physics.equality:
        return
    moved = {model.bodies[k].name for k, carrier in enumerate(carriers) if carrier}
    for tag, attributes in model.equalities:
        if attributes.get("active", "true") == "false":
            continue
        involved = _constrained(model, tag, attributes, chain_joints, moved)
        if involved:
            raise SerialdynError(
                f"<equality><{tag}{_label(attributes)}>: constrains {sorted(involved)}, which the chain moves; "
                "expected no equality constraint on the chain (serialdyn models an open chain; choose another "
                "tip, or set active=\"false\")"
            )


def _constrained(model, tag, attributes, chain_joints, moved):
    """What of the chain an equality constraint names: joints, bodies or spatial tendons."""
    if tag == "joint":
        return {attributes.get("joint1"), attributes.get("joint2")} & chain_joints
    if tag in ("connect", "weld"):
        sites = [model.sites.get(attributes.get(a)) for a in ("site1", "site2")]
        ends = [attributes.get(a) for a in ("body1", "body2")] + [model.bodies[s.body].name for s in sites if s]
        return set(ends) & moved
    if tag != "tendon":
        return set()
    involved = set()
    for name in (attributes.get("tendon1"), attributes.get("tendon2")):
        joints = model.tendons.get(name, ())
        involved |= {f"spatial tendon {name!r}"} if joints is None else set(joints) & chain_joints
    return involved


def _label(attributes):
    return f" name={attributes['name']!r}" if "name" in attributes else ""


# Reading the model

def read_model(path):
    """An MJCF file's bodies, joints and inertias, with its includes, defaults and settings."""
    path = file_path(path, KIND)
    root, size = read_xml(path, KIND)
    if root.tag != "mujoco":
        raise SerialdynError(
            f"{path.name}: the top element is <{root.tag}>; expected <mujoco> (an MJCF file"
            + ("; a URDF is read by sd.from_urdf)" if root.tag == "robot" else ")")
        )
    _expand_includes(root, Inclusion(_resolved(path.parent, "path"), {_resolved(path, "path")},
                                     xmlfile.MAX_FILE_BYTES - size), 1)
    _check_nesting(root, path.name)
    reader = _Reader(_compiler(root.findall("compiler")), _defaults(root.findall("default")))
    for worldbody in root.findall("worldbody"):
        reader.world(worldbody)
    equalities = tuple((e.tag, dict(e.attrib)) for section in root.findall("equality") for e in section)
    return Model(root.get("model") or path.stem, tuple(reader.bodies), _physics(root.findall("option")),
                 equalities, _tendons(root), reader.sites)


@dataclass
class Inclusion:
    """What the includes of one model share: its directory, the files read, the bytes left."""
    directory: Path
    seen: set
    left: int


def _expand_includes(root, inclusion, depth):
    """Every <include file> replaced by the children of the included file's <mujoco>.

    As MuJoCo does, the file is relative to the main model's directory; serialdyn also
    confines it there (no absolute path, no .., no link out of it), includes each file
    once, nests includes at most MAX_INCLUDE_DEPTH deep, and reads at most MAX_FILE_BYTES
    in all.
    """
    stack = [root]
    while stack:
        element = stack.pop()
        children = []
        for child in list(element):
            if child.tag == "include":
                children.extend(_included(child, inclusion, depth))
            else:
                stack.append(child)
                children.append(child)
        element[:] = children


def _check_nesting(root, field):
    """Includes nest files in elements: the whole model, too, nests at most MAX_NESTING deep."""
    stack = [(root, 1)]
    while stack:
        element, depth = stack.pop()
        if depth > MAX_NESTING:
            raise SerialdynError(f"{field}: <{element.tag}> is nested {depth} deep with its includes; "
                                 f"expected at most {MAX_NESTING} levels")
        stack.extend((child, depth + 1) for child in element)


def _included(element, inclusion, depth):
    name = element.get("file")
    field = f"<include file={describe(name)}>"
    if not name:
        raise SerialdynError("<include>: no file attribute; expected <include file=\"part.xml\"/>")
    if depth > MAX_INCLUDE_DEPTH:
        raise SerialdynError(f"{field}: includes nest {depth} deep; expected at most {MAX_INCLUDE_DEPTH}")
    relative = PurePosixPath(name.replace("\\", "/"))
    if relative.is_absolute() or PureWindowsPath(name).drive or ".." in relative.parts:
        raise SerialdynError(f"{field}: not a path inside the model's directory; expected a relative path without ..")
    path = _resolved(inclusion.directory / relative, field)
    if not path.is_relative_to(inclusion.directory):
        raise SerialdynError(f"{field}: leads out of the model's directory {str(inclusion.directory)!r}; expected a "
                             "file inside it")
    if path in inclusion.seen:
        raise SerialdynError(f"{field}: {str(path)!r} is included twice; expected each file once")
    if len(inclusion.seen) >= MAX_FILES:
        raise SerialdynError(f"{field}: more than {MAX_FILES} files; expected at most {MAX_FILES}")
    inclusion.seen.add(path)
    root, size = read_xml(path, "an MJCF file to include", inclusion.left)
    inclusion.left -= size
    if root.tag != "mujoco":
        raise SerialdynError(f"{field}: the top element is <{root.tag}>; expected <mujoco>")
    _expand_includes(root, inclusion, depth + 1)
    return list(root)


def _resolved(path, field):
    """The absolute path, links followed; a loop of links is an error, not a RuntimeError."""
    try:
        return path.resolve()
    except (OSError, RuntimeError) as error:
        raise SerialdynError(f"{field}: {str(path)!r} cannot be resolved ({error}); expected a file") from None


def _compiler(elements):
    """The <compiler> settings serialdyn needs (later elements override earlier ones)."""
    settings = {}
    for element in elements:
        settings.update(element.attrib)
    field = "<compiler"
    if settings.get("coordinate", "local") != "local":
        raise SerialdynError(f"{field} coordinate>: {settings['coordinate']!r}; expected 'local' (MuJoCo's only one)")
    for name, neutral in MASS_SETTINGS.items():
        if settings.get(name, neutral) not in (neutral, neutral + ".0"):
            raise SerialdynError(
                f"{field} {name}>: {settings[name]!r} rewrites masses or inertias, which serialdyn does not do; "
                f"expected it absent (or {neutral})"
            )
    angle = _choice(settings.get("angle", "degree"), tuple(ANGLE), f"{field} angle>")
    eulerseq = settings.get("eulerseq", "xyz")
    if len(eulerseq) != 3 or any(c not in "xyzXYZ" for c in eulerseq):
        raise SerialdynError(
            f"{field} eulerseq>: {eulerseq!r}; expected three of x, y, z (moving axes) or X, Y, Z (fixed axes)"
        )
    groups = _numbers(settings.get("inertiagrouprange", "0 5"), f"{field} inertiagrouprange>", count=2)
    return Compiler(ANGLE[angle], eulerseq,
                    _choice(settings.get("inertiafromgeom", "auto"), INERTIA_FROM_GEOM, f"{field} inertiafromgeom>"),
                    tuple(groups))


def _physics(elements):
    """Gravity and the flags that switch passive forces and constraints off, from <option>."""
    settings, flags = {}, {}
    for element in elements:
        settings.update(element.attrib)
        for flag in element.findall("flag"):
            flags.update(flag.attrib)
    for medium in ("density", "viscosity"):
        value = _scalar(settings, medium, "<option>", 0.0)
        if value != 0:
            raise SerialdynError(
                f"<option {medium}>: {value!r} adds fluid forces, which serialdyn does not model; expected 0"
            )

    def on(name):
        return _choice(flags.get(name, "enable"), ("enable", "disable"), f"<option><flag {name}>") == "enable"

    constraints = on("constraint")
    gravity = _vector(settings, "gravity", "<option>", default=GRAVITY) if on("gravity") else np.zeros(3)
    return Physics(gravity, on("damper"), constraints and on("frictionloss"), on("spring"),
                   constraints and on("equality"))


def _tendons(root):
    """Tendon name -> the joints a fixed tendon couples, or None for a spatial tendon."""
    tendons = {}
    for section in root.findall("tendon"):
        for tendon in section:
            joints = [j.get("joint") for j in tendon.findall("joint")] if tendon.tag == "fixed" else None
            tendons[tendon.get("name")] = joints
    return tendons


def _defaults(elements):
    """Default class name -> element tag -> attributes, each class over the class it is in."""
    classes = {"main": {}}
    for element in elements:
        name = element.get("class", "main")
        if name != "main":
            raise SerialdynError(f"<default class={name!r}>: at the top level; expected the class 'main' (or no class)")
        _default_class(element, classes, "main", {})
    return classes


def _default_class(element, classes, name, inherited):
    own = {tag: dict(attributes) for tag, attributes in inherited.items()}
    for child in element:
        if child.tag != "default":
            own.setdefault(child.tag, {}).update(child.attrib)
    classes[name] = own
    for child in element.findall("default"):
        inner = child.get("class")
        if not inner:
            raise SerialdynError(f"<default class={name!r}>: a nested <default> without a class; expected class=\"...\"")
        if inner in classes:
            raise SerialdynError(f"<default class={inner!r}>: defined twice; expected unique class names")
        _default_class(child, classes, inner, own)


class _Reader:
    """Reads <worldbody> into MjcfBody records in MuJoCo's order, defaults and frames applied."""

    def __init__(self, compiler, classes):
        self.compiler, self.classes = compiler, classes
        self.bodies = [MjcfBody("world", -1, np.eye(3), np.zeros(3), (), lambda: None)]
        self.sites = {}
        self.body_names, self.joint_names, self.joint_count = {"world"}, set(), 0

    def world(self, element):
        for child, frame, cls in self._contents(element, _IDENTITY, "main", "<worldbody>"):
            if child.tag == "body":
                self._body(child, 0, frame, cls)
            elif child.tag in ("joint", "freejoint"):
                raise SerialdynError("<worldbody> <joint>: the world cannot move; expected joints inside a <body>")
            elif child.tag == "site" and child.get("name"):
                self._site(child, frame, cls, 0, "<worldbody>")

    def _body(self, element, parent, frame, cls):
        index = len(self.bodies)
        name = element.get("name") or f"body{index}"
        field = f"body {name!r}"
        if name in self.body_names:
            raise SerialdynError(f"{field}: defined twice; expected unique body names")
        self.body_names.add(name)
        rotation, translation = _composed(frame, self._pose(element.attrib, field))
        cls = self._class(element.get("childclass"), cls, f"{field} childclass")
        joints, inertials, geoms, children = [], [], [], []
        for child, inner, inner_cls in self._contents(element, _IDENTITY, cls, field):
            tag = child.tag
            if tag in ("joint", "freejoint"):
                joints.append(self._joint(child, inner, inner_cls, field))
            elif tag == "inertial":
                inertials.append((child, inner))
            elif tag == "geom":
                geoms.append((child, inner, inner_cls))
            elif tag == "body":
                children.append((child, inner, inner_cls))
            elif tag == "site" and child.get("name"):
                self._site(child, inner, inner_cls, index, field)
        if len(inertials) > 1:
            raise SerialdynError(f"{field}: {len(inertials)} <inertial> elements; expected at most one")
        self.bodies.append(MjcfBody(name, parent, rotation, translation, tuple(joints),
                                    lambda: self._inertia(name, inertials, geoms, field)))
        for child, inner, inner_cls in children:
            self._body(child, index, inner, inner_cls)

    def _site(self, element, frame, cls, body, body_field):
        """A named site's pose in its body's frame, placed as a geom of its type is."""
        name = element.get("name")
        field = f"{body_field} site {name!r}"
        if name in self.sites:
            raise SerialdynError(f"{field}: defined twice; expected unique site names")
        attributes = self._attributes(element, cls, field)
        kind = _choice(attributes.get("type", "sphere"), tuple(SIZES), f"{field} type")
        pose = self._placed(attributes, kind, _size(attributes, field), field)
        self.sites[name] = MjcfSite(name, body, *_composed(frame, pose))

    def _contents(self, element, frame, cls, field):
        """(child, frame, class) for each child, through <frame> elements: ``frame`` maps the
        child's coordinates into the body's, ``class`` is the default class it falls back on."""
        for child in element:
            if child.tag in UNSUPPORTED:
                raise SerialdynError(f"{field} <{child.tag}>: not supported; expected bodies, joints, geoms, frames")
            if child.tag == "frame":
                inner = f"{field} <frame>"
                yield from self._contents(child, _composed(frame, self._pose(child.attrib, inner)),
                                          self._class(child.get("childclass"), cls, f"{inner} childclass"), inner)
            else:
                yield child, frame, cls

    def _class(self, name, inherited, field):
        if name is None:
            return inherited
        if name not in self.classes:
            shown = ", ".join(sorted(self.classes))
            raise SerialdynError(f"{field}: {name!r} is not a <default> class; expected one of {shown}")
        return name

    def _attributes(self, element, cls, field):
        """The element's attributes over those of its default class."""
        cls = self._class(element.get("class"), cls, f"{field} class")
        return {**self.classes[cls].get(element.tag, {}), **element.attrib}

    def _joint(self, element, frame, cls, body_field):
        name = element.get("name") or f"joint{self.joint_count}"
        self.joint_count += 1
        field = f"{body_field} joint {name!r}"
        if name in self.joint_names:
            raise SerialdynError(f"{field}: defined twice; expected unique joint names")
        self.joint_names.add(name)
        attributes = self._attributes(element, cls, field)
        kind = "free" if element.tag == "freejoint" else _choice(attributes.get("type", "hinge"), JOINT_TYPES, f"{field} type")
        R, p = frame
        axis = _unit(_vector(attributes, "axis", field, default=(0.0, 0.0, 1.0)), f"{field} axis")
        scale = self.compiler.angle if kind == "hinge" else 1.0
        return MjcfJoint(
            name, kind, _exact(p + R @ _vector(attributes, "pos", field, default=(0.0, 0.0, 0.0))), _exact(R @ axis),
            _scalar(attributes, "ref", field, 0.0) * scale,
            *(_scalar(attributes, key, field, 0.0) for key in ("armature", "damping", "frictionloss", "stiffness")),
            bool(np.all(_numbers(attributes.get("springdamper", "0 0"), f"{field} springdamper", count=2) > 0)),
        )

    def _pose(self, attributes, field):
        """(R, p) of a pos and at most one orientation, as MuJoCo reads them."""
        return self._orientation(attributes, field), _vector(attributes, "pos", field, default=(0.0, 0.0, 0.0))

    def _orientation(self, attributes, field):
        given = [key for key in ORIENTATIONS if key in attributes]
        if len(given) > 1:
            raise SerialdynError(f"{field}: orientations {given} given together; expected at most one of {ORIENTATIONS}")
        if not given:
            return np.eye(3)
        key = given[0]
        field = f"{field} {key}"
        count = {"quat": 4, "axisangle": 4, "euler": 3, "xyaxes": 6, "zaxis": 3}[key]
        values = _numbers(attributes[key], field, count=count)
        if key == "quat":
            return quaternion_matrix(values, field)
        if key == "axisangle":
            return _rotation(_unit(values[:3], field), values[3] * self.compiler.angle)
        if key == "euler":
            return euler_matrix(values * self.compiler.angle, self.compiler.eulerseq)
        if key == "xyaxes":
            return xyaxes_matrix(values, field)
        return z_to(_unit(values, field))

    def _inertia(self, name, inertials, geoms, field):
        """The body's Inertial in its frame: its <inertial>, or its geoms' by inertiafromgeom."""
        rule = self.compiler.inertia_from_geom
        if inertials and rule != "true":
            return self._inertial(name, *inertials[0], field)
        if rule == "false":
            return None
        low, high = self.compiler.groups
        parts = []
        for k, (element, frame, cls) in enumerate(geoms):
            geom_field = f"{field} <geom {element.get('name') or k + 1}>"
            attributes = self._attributes(element, cls, geom_field)
            if low <= _scalar(attributes, "group", geom_field, 0.0) <= high:
                parts.append(self._geom(name, attributes, frame, geom_field))
        return lumped(name, parts) if parts else None

    def _placed(self, attributes, kind, size, field):
        """A geom's or site's (rotation, position) in its frame: between the points of fromto
        (not for a sphere), else its pos and orientation."""
        if "fromto" in attributes and kind != "sphere":
            return self._fromto(attributes, kind, size, field)
        return self._pose(attributes, field)

    @staticmethod
    def _fromto(attributes, kind, size, field):
        """A geom between two points, as MuJoCo places it: centred between them, its z axis
        along from - to, its half-length the last size (a box's or ellipsoid's first two
        half-sizes both the given one)."""
        if "pos" in attributes:
            raise SerialdynError(f"{field}: both pos and fromto given; expected one of them")
        ends = _numbers(attributes["fromto"], f"{field} fromto", count=6)
        axis = ends[:3] - ends[3:]
        if kind in ("box", "ellipsoid"):
            size[1] = size[0]
        size[SIZES[kind] - 1] = np.linalg.norm(axis) / 2
        return z_to(_unit(axis, f"{field} fromto")), (ends[:3] + ends[3:]) / 2

    def _inertial(self, name, element, frame, field):
        field = f"{field} <inertial>"
        attributes = element.attrib
        mass = _scalar(attributes, "mass", field)
        if mass < 0:
            raise SerialdynError(f"{field} mass: {mass!r} is negative; expected a mass >= 0")
        com = _vector(attributes, "pos", field)
        given = [key for key in ("diaginertia", "fullinertia") if key in attributes]
        if len(given) != 1:
            raise SerialdynError(f"{field}: {given or 'neither'} given; expected exactly one of diaginertia, fullinertia")
        if given[0] == "diaginertia":
            rotation = self._orientation(attributes, field)
            inertia = _rotated(np.diag(_vector(attributes, "diaginertia", field)), rotation)
        else:
            if any(key in attributes for key in ORIENTATIONS):
                raise SerialdynError(f"{field}: fullinertia with an orientation; expected the tensor in the body's axes alone")
            xx, yy, zz, xy, xz, yz = _numbers(attributes["fullinertia"], f"{field} fullinertia", count=6)
            inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        R, p = frame
        return Inertial(name, mass, R @ com + p, _rotated(inertia, R))

    def _geom(self, name, attributes, frame, field):
        """A geom's solid inertia in the body's frame, at its mass or its density."""
        kind = attributes.get("type", "sphere")
        if kind not in SIZES:
            raise SerialdynError(
                f"{field} type: {kind!r} gives no inertia serialdyn can compute (it computes sphere, capsule, "
                f"cylinder, box and ellipsoid; a {kind}'s needs its volume); expected an <inertial> in the body, "
                "or <compiler inertiafromgeom=\"false\"> with every moving body's <inertial>"
            )
        if attributes.get("shellinertia", "false") == "true":
            raise SerialdynError(f"{field} shellinertia: 'true'; expected a solid geom (shell inertias are not computed)")
        size = _size(attributes, field)
        rotation, translation = self._placed(attributes, kind, size, field)
        if not np.all(size[:SIZES[kind]] > 0):
            raise SerialdynError(
                f"{field} size: {size[:SIZES[kind]].tolist()}; expected {SIZES[kind]} positive sizes for a {kind}"
            )
        volume, moments = solid(kind, size)
        mass = _scalar(attributes, "mass", field) if "mass" in attributes else _scalar(attributes, "density", field, DENSITY) * volume
        if mass < 0:
            raise SerialdynError(f"{field} mass: {mass!r} is negative; expected a mass >= 0")
        R, p = _composed(frame, (rotation, translation))
        return Inertial(name, mass, p, _rotated(np.diag(mass * moments), R))


_IDENTITY = (np.eye(3), np.zeros(3))


def solid(kind, size):
    """Volume and principal moments per unit mass of a solid about its centre, along its
    axes (z the axis of a capsule or cylinder, of radius r and half-length h):

        sphere     2/5 r²
        cylinder   (3r² + 4h²)/12, (3r² + 4h²)/12, r²/2
        capsule    the cylinder (mass share m_c) and two hemispheres (m_s = 1 - m_c, a sphere
                   split at the cylinder's ends): m_c (3r² + 4h²)/12 + m_s (2/5 r² + h² + 3/4 h r),
                   twice, and m_c r²/2 + m_s 2/5 r²;  m_s = 4r / (4r + 6h)
        box        (b² + c²)/3, (a² + c²)/3, (a² + b²)/3 of half-sizes a, b, c
        ellipsoid  (b² + c²)/5, (a² + c²)/5, (a² + b²)/5 of semi-axes a, b, c
    """
    if kind == "sphere":
        r = size[0]
        return 4 / 3 * math.pi * r**3, np.full(3, 2 / 5 * r**2)
    if kind in ("cylinder", "capsule"):
        r, h = size[0], size[1]
        across, along = (3 * r**2 + 4 * h**2) / 12, r**2 / 2
        if kind == "cylinder":
            return math.pi * r**2 * 2 * h, np.array([across, across, along])
        sphere = 4 * r / (4 * r + 6 * h)
        across = (1 - sphere) * across + sphere * (2 / 5 * r**2 + h**2 + 3 / 4 * h * r)
        along = (1 - sphere) * along + sphere * 2 / 5 * r**2
        return math.pi * r**2 * (2 * h + 4 / 3 * r), np.array([across, across, along])
    a, b, c = size
    if kind == "box":
        return 8 * a * b * c, np.array([b * b + c * c, a * a + c * c, a * a + b * b]) / 3
    return 4 / 3 * math.pi * a * b * c, np.array([b * b + c * c, a * a + c * c, a * a + b * b]) / 5


# Orientations, as MuJoCo composes them

def quaternion_matrix(q, field):
    """The rotation of the quaternion (w, x, y, z), normalised as MuJoCo does."""
    norm = np.linalg.norm(q)
    if norm == 0:
        raise SerialdynError(f"{field}: the zero quaternion; expected a nonzero (w, x, y, z)")
    w, x, y, z = q / norm
    return _exact(np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]))


def euler_matrix(angles, sequence):
    """Euler angles in radians about the axes of ``sequence``: a lowercase axis is a moving
    (intrinsic) axis, R ← R · R_axis; an uppercase one a fixed (extrinsic) axis, R ← R_axis · R."""
    R = ca.SX.eye(3)
    for axis, angle in zip(sequence, angles):
        turn = {"x": rot_x, "y": rot_y, "z": rot_z}[axis.lower()](ca.SX(angle))
        R = R @ turn if axis.islower() else turn @ R
    return _exact(np.array(ca.DM(R)))


def xyaxes_matrix(values, field):
    """The frame whose x axis is the first vector and whose y axis is the second made
    orthogonal to it (Gram–Schmidt); z = x × y."""
    x = _unit(values[:3], field)
    y = _unit(values[3:] - (x @ values[3:]) * x, f"{field} (y made orthogonal to x)")
    return _exact(np.column_stack([x, y, np.cross(x, y)]))


def z_to(direction):
    """The shortest rotation taking z onto the unit ``direction`` (MuJoCo's zaxis and fromto):
    about z × direction by the angle between them; about x when they are parallel."""
    axis = np.cross([0.0, 0.0, 1.0], direction)
    sine = np.linalg.norm(axis)
    axis = axis / sine if sine >= 1e-10 else np.array([1.0, 0.0, 0.0])
    return _rotation(axis, math.atan2(sine, direction[2]))


def _rotation(axis, angle):
    return _exact(np.array(ca.DM(axis_rotation(ca.SX(axis[:, None]), ca.SX(angle)))))


def _composed(outer, inner):
    """The pose ``inner`` given in the frame ``outer``, in outer's parent frame."""
    (R1, p1), (R2, p2) = outer, inner
    return _exact(R1 @ R2), _exact(p1 + R1 @ p2)


def _unit(vector, field):
    norm = np.linalg.norm(vector)
    if not norm > 0:
        raise SerialdynError(f"{field}: {vector.tolist()} is the zero vector; expected a direction")
    return vector / norm


# Attributes

def _vector(attributes, key, field, default=None):
    text = attributes.get(key)
    if text is None:
        if default is None:
            raise SerialdynError(f"{field}: no {key} attribute; expected {key}=\"x y z\"")
        return np.array(default, dtype=float)
    return _numbers(text, f"{field} {key}", count=3)


def _scalar(attributes, key, field, default=None):
    text = attributes.get(key)
    if text is None:
        if default is None:
            raise SerialdynError(f"{field}: no {key} attribute; expected {key}=\"<number>\"")
        return default
    return float(_numbers(text, f"{field} {key}", count=1)[0])


def _size(attributes, field):
    """A geom's size: one to three numbers, the rest 0 as MuJoCo pads them."""
    text = attributes.get("size", "0")
    count = len(text.split())
    if not 1 <= count <= 3:
        raise SerialdynError(f"{field} size: {text!r} has {count} numbers; expected one to three")
    return np.concatenate([_numbers(text, f"{field} size", count=count), np.zeros(3 - count)])


def _choice(value, allowed, field):
    if value not in allowed:
        raise SerialdynError(f"{field}: {describe(value)}; expected one of {allowed}")
    return value
