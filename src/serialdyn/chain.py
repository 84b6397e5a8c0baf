"""The immutable, validated model of a serial chain: what every description builds.

A chain is n joints, each moving one body. Joint i sits in the frame of body i-1 (body 0
is the fixed base, whose frame is the world frame):

    frame i = frame i-1 · (rotation_i, translation_i) · motion_i(theta_i)

where motion_i rotates about ``axis_i`` (revolute) or slides along it (prismatic), the axis
given in joint i's own frame. Body i is rigidly attached to frame i: its mass centre and
its inertia about the mass centre are given in frame i. This is URDF's convention; the
Denavit–Hartenberg and planar descriptions are converted into it.
"""

from dataclasses import dataclass, field
import io
import pickle
import warnings

import casadi as ca
import numpy as np

from .errors import PhysicalConsistencyWarning, SerialdynError, describe

JOINT_KINDS = ("revolute", "prismatic")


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

    @property
    def n(self):
        return len(self.joints)

    @property
    def kinds(self):
        return tuple(j.kind for j in self.joints)

    @property
    def has_friction(self):
        return any(not (j.viscous.is_zero() and j.coulomb.is_zero()) for j in self.joints)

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


def make_chain(name, joints, bodies, gravity, symbols, link_names=None, source=""):
    """Check a description's pieces against each other and freeze them into a Chain."""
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
    return Chain(
        name=name,
        joints=tuple(joints),
        bodies=tuple(bodies),
        gravity=gravity,
        params=symbols.symbols,
        param_names=symbols.names,
        link_names=link_names,
        source=source,
    )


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
    a, b, c = moments
    if c <= a + b + 1e-9 * scale:
        return
    message = (
        f"{field}: principal moments {moments.tolist()} violate the triangle inequality "
        "(the largest exceeds the sum of the other two)"
    )
    if strict:
        raise SerialdynError(f"{message}; expected a physical rigid body (strict=True)")
    warnings.warn(
        f"{message}: no rigid body has this inertia, loaded as given (strict=True refuses it)",
        PhysicalConsistencyWarning,
        stacklevel=2,
    )


def nonnegative(value, symbols, field):
    """A friction or armature coefficient: >= 0 when it is a number."""
    value = symbols.scalar(value, field)
    if value.is_constant() and float(value) < 0:
        raise SerialdynError(f"{field}: {float(value)!r} is negative; expected a number >= 0")
    return value
