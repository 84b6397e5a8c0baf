"""The immutable, validated model of a serial chain: what every description builds.

A chain is n joints, each moving one body. Joint i sits in the frame of body i-1 (body 0
is the fixed base, whose frame is the world frame):

    frame i = frame i-1 · (rotation_i, translation_i) · motion_i(theta_i)

where motion_i rotates about ``axis_i`` (revolute) or slides along it (prismatic), the axis
given in joint i's own frame. Body i is rigidly attached to frame i: its mass centre and
its inertia about the mass centre are given in frame i. This is URDF's convention; the
Denavit–Hartenberg and planar descriptions are converted into it.
"""

from dataclasses import dataclass, field, replace
import io
import pickle
import sys
import warnings

import casadi as ca
import numpy as np

from ..errors import PhysicalConsistencyWarning, SerialdynError, checked_flag, describe
from .symbols import Symbols

JOINT_KINDS = ("revolute", "prismatic")
# A rigid transform's rotation R must satisfy max |RᵀR - 1| <= RIGID_TOLERANCE: met by any
# rotation computed in double precision or typed with 10 significant digits, not by a scaling.
RIGID_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Body:
    """A rigid body: mass m_i, mass centre c_i, inertia I_i about the mass centre.

    As a user gives it (numbers, names or SX); a description validates it into a chain.
    ``inertia`` is 3x3 or the six entries [Ixx, Iyy, Izz, Ixy, Ixz, Iyz].
    """

    mass: object
    com: object = (0.0, 0.0, 0.0)
    inertia: object = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


@dataclass(frozen=True)
class Joint:
    """Joint i: fixed placement in frame i-1, then a motion about or along ``axis``."""

    name: str
    kind: str
    rotation: ca.SX
    translation: ca.SX
    axis: ca.SX
    viscous: ca.SX = field(default_factory=lambda: ca.SX(0))
    coulomb: ca.SX = field(default_factory=lambda: ca.SX(0))
    armature: ca.SX = field(default_factory=lambda: ca.SX(0))


@dataclass(frozen=True)
class Frame:
    """A named frame fixed to body ``body`` (0: the base): its rotation and origin in that
    body's frame. Links, links lumped into a body, and tool points are frames."""

    name: str
    body: int
    rotation: ca.SX
    translation: ca.SX


@dataclass(frozen=True)
class Chain:
    """A validated serial chain: joints, the bodies they move, gravity in the world frame."""

    name: str
    joints: tuple
    bodies: tuple
    gravity: ca.SX
    params: tuple
    param_names: tuple
    link_names: tuple
    source: str = ""
    frames: tuple = ()

    @property
    def n(self):
        return len(self.joints)

    @property
    def kinds(self):
        return tuple(j.kind for j in self.joints)

    @property
    def has_friction(self):
        return any(not (j.viscous.is_zero() and j.coulomb.is_zero()) for j in self.joints)

    @property
    def frame_names(self):
        return tuple(f.name for f in self.frames)

    def frame(self, name):
        """The Frame called ``name``, or an error listing the frames there are."""
        for frame in self.frames:
            if isinstance(name, str) and frame.name == name:
                return frame
        raise SerialdynError(f"frame: {describe(name)} is not a frame of {self.name!r}; expected one of {list(self.frame_names)}")

    def with_frame(self, name, on, transform=None):
        """This chain with a new frame ``name`` (a tool centre point, a sensor) fixed to frame
        ``on`` by the 4x4 ``transform`` (identity by default); of the frames there are, only
        "tool" may be replaced (a link's frame, the base and the description's frames stay)."""
        if not isinstance(name, str) or not name:
            raise SerialdynError(f"name: {describe(name)} is not a frame name; expected a non-empty string")
        if name in self.frame_names and name != "tool":
            raise SerialdynError(f"name: {name!r} is a frame of {self.name!r} already; expected a new name "
                                 "(only 'tool' may be replaced)")
        parent = self.frame(on)
        symbols = Symbols(self.param_names, self.params)
        rotation, translation = rigid_transform(transform, symbols, "transform")
        frame = Frame(name, parent.body, parent.rotation @ rotation, parent.translation + parent.rotation @ translation)
        return replace(self, frames=tuple(f for f in self.frames if f.name != name) + (frame,),
                       params=symbols.symbols, param_names=symbols.names)

    def with_payload(self, frame, payload, strict=False):
        """This chain carrying ``payload`` (an sd.Body: mass, mass centre and inertia about
        it, on ``frame``'s axes; numbers, names or SX) rigidly at ``frame``: lumped into the
        body that frame is fixed to. New names become parameters."""
        fixed = self.frame(frame)
        if fixed.body == 0:
            raise SerialdynError(f"frame: {frame!r} is fixed to the base; expected a frame on a moving body")
        symbols = Symbols(self.param_names, self.params)
        load = validated_body(payload, symbols, "payload", strict)
        moved = Body(load.mass, fixed.rotation @ load.com + fixed.translation,
                     fixed.rotation @ load.inertia @ fixed.rotation.T)
        bodies = list(self.bodies)
        bodies[fixed.body - 1] = combined(bodies[fixed.body - 1], moved)
        return replace(self, bodies=tuple(bodies), params=symbols.symbols, param_names=symbols.names)

    def __repr__(self):
        kinds = "".join("R" if k == "revolute" else "P" for k in self.kinds)
        params = ", ".join(self.param_names) or "none"
        return f"<serialdyn.Chain {self.name!r}: {self.n} joints ({kinds}), parameters: {params}>"


    def __reduce__(self):
        """Pickled with all its SX in one ``SX.serialize()``, so that a symbol stays one symbol
        wherever it appears (CasADi pickles an SX only inside its pickle context; one
        serialisation is also smaller and faster, see docs/compiled.md)."""
        leaves = []
        buffer = io.BytesIO()
        pickler = pickle.Pickler(buffer, pickle.HIGHEST_PROTOCOL)

        def leaf(value):
            if not isinstance(value, ca.SX):
                return None
            leaves.append(value)
            return len(leaves) - 1

        pickler.persistent_id = leaf
        pickler.dump(vars(self))
        joined = ca.vertcat(*(ca.vec(x) for x in leaves))
        return Chain._unpickled, (buffer.getvalue(), joined.serialize(), [x.shape for x in leaves])

    @classmethod
    def _unpickled(cls, state, serialized, shapes):
        """The chain ``__reduce__`` took apart: its SX split off the one deserialised SX."""
        joined = ca.SX.deserialize(serialized)
        ends = np.cumsum([rows * cols for rows, cols in shapes])
        leaves = [ca.reshape(joined[int(end - rows * cols):int(end)], rows, cols)
                  for end, (rows, cols) in zip(ends, shapes)]
        unpickler = pickle.Unpickler(io.BytesIO(state))
        unpickler.persistent_load = leaves.__getitem__
        chain = object.__new__(cls)
        chain.__dict__.update(unpickler.load())
        return chain


def combined(first, second):
    """Two bodies in one frame as one (the parallel-axis theorem), symbols allowed:

        m = m_1 + m_2,  c = (m_1 c_1 + m_2 c_2) / m,  I = Σ [I_k + m_k (|d_k|² 1 - d_k d_kᵀ)],  d_k = c_k - c
    """
    mass = first.mass + second.mass
    if mass.is_constant() and float(mass) == 0:
        return first
    com = (first.mass * first.com + second.mass * second.com) / mass
    inertia = ca.SX.zeros(3, 3)
    for body in (first, second):
        d = body.com - com
        inertia += body.inertia + body.mass * (ca.dot(d, d) * ca.SX.eye(3) - d @ d.T)
    return Body(mass, com, inertia)


def make_chain(name, joints, bodies, gravity, symbols, link_names=None, source="", frames=(), base="base"):
    """Check a description's pieces against each other and freeze them into a Chain.

    Its frames: ``base`` (the world frame; "world" when a link or frame has that name), each
    link's frame, then ``frames`` (lumped links, tool points), and "tool" at the last link's
    frame unless a link or one of ``frames`` has that name.
    """
    if not isinstance(name, str):
        raise SerialdynError(f"name: {describe(name)} is not a name; expected a string")
    if len(joints) == 0:
        raise SerialdynError(f"{name}: the chain has no joints; expected at least one movable joint")
    if len(bodies) != len(joints):
        raise SerialdynError(
            f"bodies: {len(bodies)} bodies for {len(joints)} joints; expected one body per joint"
        )
    names = [j.name for j in joints]
    for k, joint in enumerate(joints):
        if names.index(joint.name) != k:
            raise SerialdynError(f"joints[{k}].name: {joint.name!r} is used twice; expected unique joint names")
    link_names = tuple(link_names or (f"link{k + 1}" for k in range(len(joints))))
    eye, zero = ca.SX.eye(3), ca.SX.zeros(3)
    given = {f.name for f in frames}
    described = given | set(link_names)
    world = Frame(base if base not in described else "world", 0, eye, zero)
    links = [Frame(link, k + 1, eye, zero) for k, link in enumerate(link_names) if link not in given]
    everything = [world] + links + list(frames)
    if "tool" not in described:
        everything.append(Frame("tool", len(joints), eye, zero))
    return Chain(
        name=name,
        joints=tuple(joints),
        bodies=tuple(bodies),
        gravity=gravity,
        params=symbols.symbols,
        param_names=symbols.names,
        link_names=link_names,
        source=source,
        frames=tuple(everything),
    )


def rigid_transform(transform, symbols, field):
    """(R, p) of a 4x4 rigid transform given as 4 rows of 4 (None: the identity), p possibly
    symbolic: bottom row 0 0 0 1, R numbers with RᵀR = 1 and det R = +1 to RIGID_TOLERANCE.
    A scaling would scale every torque, a reflection mirror the arm."""
    if transform is None:
        return ca.SX.eye(3), ca.SX.zeros(3)
    rows = transform.tolist() if hasattr(transform, "tolist") else transform
    if not isinstance(rows, (list, tuple)) or len(rows) != 4:
        raise SerialdynError(f"{field}: {describe(transform)} is not a 4x4 transform; expected 4 rows of 4")
    matrix = ca.vertcat(*(symbols.vector(r, 4, f"{field}[{i}]").T for i, r in enumerate(rows)))
    bottom = matrix[3, :]
    if not bottom.is_constant() or np.array(ca.DM(bottom)).tolist() != [[0.0, 0.0, 0.0, 1.0]]:
        raise SerialdynError(
            f"{field}[3]: {_entries(bottom)[0]} is not the bottom row of a rigid transform; expected [0, 0, 0, 1]"
        )
    rotation = matrix[:3, :3]
    if not rotation.is_constant():
        raise SerialdynError(
            f"{field}: rotation {_entries(rotation)} holds symbols; expected numbers, which can be checked to be a rotation"
        )
    R = np.array(ca.DM(rotation))
    error = np.abs(R.T @ R - np.eye(3)).max()
    if not error <= RIGID_TOLERANCE:
        raise SerialdynError(
            f"{field}: rotation {R.tolist()} is not orthonormal (max |RᵀR - 1| = {error:.2g}); "
            f"expected a rotation, orthonormal to {RIGID_TOLERANCE:g}"
        )
    if np.linalg.det(R) < 0:
        raise SerialdynError(f"{field}: rotation {R.tolist()} has determinant -1, a reflection; expected a rotation (det +1)")
    return rotation, matrix[:3, 3]


def _entries(matrix):
    """An SX matrix as rows of numbers and names, for a message."""
    return [[float(e) if e.is_constant() else str(e) for e in (matrix[r, c] for c in range(matrix.shape[1]))]
            for r in range(matrix.shape[0])]


def joint_name(value, field):
    if not isinstance(value, str) or not value:
        raise SerialdynError(f"{field}: {describe(value)} is not a joint name; expected a non-empty string")
    return value


def joint_kind(value, field):
    if value not in JOINT_KINDS:
        raise SerialdynError(f"{field}: {describe(value)} is not a joint type; expected one of {JOINT_KINDS}")
    return value


def validated_body(body, symbols, field, strict=False):
    """A user's Body as SX, with every numeric property a rigid body must have.

    Mass >= 0 (a massless body, with or without rotational inertia, as a motor rotor is);
    inertia symmetric and positive semidefinite. Principal moments that break the triangle
    inequality warn (``PhysicalConsistencyWarning``), or raise when ``strict``.
    """
    strict = checked_flag(strict, "strict")
    if not isinstance(body, Body):
        if isinstance(body, dict):
            unknown = set(body) - {"mass", "com", "inertia"}
            if unknown or "mass" not in body:
                raise SerialdynError(
                    f"{field}: {describe(body)} has keys {sorted(body)}; expected mass, com, inertia"
                )
            body = Body(**body)
        else:
            raise SerialdynError(f"{field}: {describe(body)} is not a Body; expected sd.Body(mass, com, inertia)")
    mass = symbols.scalar(body.mass, f"{field}.mass")
    com = symbols.vector(body.com, 3, f"{field}.com")
    inertia = symbols.matrix(body.inertia, f"{field}.inertia")
    if mass.is_constant() and not float(mass) >= 0:
        raise SerialdynError(f"{field}.mass: {float(mass)!r} is not a mass; expected a number >= 0")
    return Body(mass, com, _checked_inertia(inertia, f"{field}.inertia", strict))


def _checked_inertia(inertia, field, strict):
    """The inertia, if symmetric (exactly for symbols, to round-off for numbers, then made
    exactly symmetric) and positive semidefinite; the triangle inequality is checked by
    ``_triangle_inequality``."""
    values = np.array(ca.DM(inertia)) if inertia.is_constant() else None
    scale = float(np.abs(values).max()) or 1.0 if values is not None else 1.0
    for r, c in ((0, 1), (0, 2), (1, 2)):
        gap = inertia[r, c] - inertia[c, r]
        if not (abs(float(gap)) <= 1e-12 * scale if gap.is_constant() else ca.is_equal(ca.simplify(gap), ca.SX(0))):
            raise SerialdynError(
                f"{field}: entries [{r}][{c}] = {inertia[r, c]} and [{c}][{r}] = {inertia[c, r]} differ; "
                "expected a symmetric matrix"
            )
    if values is None:
        return inertia
    moments = np.linalg.eigvalsh(values)
    if moments.min() < -1e-12 * scale:
        raise SerialdynError(
            f"{field}: principal moments {moments.tolist()} include a negative one; "
            "expected a positive semidefinite inertia"
        )
    _triangle_inequality(moments, field, scale, strict)
    return ca.SX(ca.DM((values + values.T) / 2))


def _triangle_inequality(moments, field, scale, strict):
    """Principal moments of a rigid body satisfy I_c <= I_a + I_b, since
    I_a + I_b - I_c = 2 ∫ z^2 dm >= 0 about the principal axes."""
    a, b, c = moments.tolist()
    if c <= a + b + 1e-9 * scale:
        return
    message = (
        f"{field}: principal moments {moments.tolist()} violate the triangle inequality of a "
        f"rigid body: the largest, {c!r}, exceeds the sum of the other two, {a + b!r}"
    )
    if strict:
        raise SerialdynError(f"{message}; expected a physical rigid body (strict=True)")
    warnings.warn(
        f"{message}: no distribution of mass has this inertia (a lumped motor rotor, moments "
        "that do not enter the dynamics, or rounding); loaded as given, strict=True refuses it",
        PhysicalConsistencyWarning,
        stacklevel=_caller_outside_serialdyn(),
    )


def _caller_outside_serialdyn():
    """The ``stacklevel`` that makes a warning name the user's call, not serialdyn's code."""
    frame, level = sys._getframe(1), 1
    while frame is not None and frame.f_globals.get("__name__", "").partition(".")[0] == "serialdyn":
        frame, level = frame.f_back, level + 1
    return level


def nonnegative(value, symbols, field):
    """A friction or armature coefficient, a planar length, mass or moment: >= 0 when it is a number."""
    value = symbols.scalar(value, field)
    if value.is_constant() and float(value) < 0:
        raise SerialdynError(f"{field}: {float(value)!r} is negative; expected a number >= 0")
    return value
