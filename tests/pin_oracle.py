"""Pinocchio as an independent oracle, at states given in serialdyn's joint variables.

Built from a URDF by Pinocchio's own parser (every joint off the root–tip path locked at
zero with buildReducedModel), or joint by joint from a numeric sd.Chain. Each method has
the meaning of the serialdyn term of the same name:

    mass_matrix  I          crba                 gravity   ∂V/∂θ    computeGeneralizedGravity
    coriolis     h - ½γ     nonLinearEffects - g C         Coriolis computeCoriolisMatrix
    inverse_dynamics  τ     rnea + friction      forward_dynamics   aba(τ - friction)
    kinetic_energy T        computeKineticEnergy + ½ Σ J_i θ̇_i²   potential_energy V

Pinocchio's rnea, crba and aba include the armature J_i, its kinetic energy does not, and
none includes joint friction: ``friction`` is b_i θ̇_i + f_i sign θ̇_i from the model's
damping and friction (which Pinocchio reads from a URDF's <dynamics>). A continuous joint
takes (cos θ, sin θ) in Pinocchio's configuration q; ``q`` converts.
"""

import importlib.metadata
from collections import Counter

import casadi as ca
import numpy as np
import pinocchio as pin

# The URDFs of the PyPI package example-robot-data.
EXAMPLE_ROBOTS = importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots")


class Oracle:
    """Pinocchio's dynamics of one model, with serialdyn's joint variables θ, θ̇, θ̈."""

    def __init__(self, model, friction=True):
        if not friction:
            model.damping[:] = 0.0
            model.friction[:] = 0.0
        self.model = model
        self.data = model.createData()

    @classmethod
    def from_urdf(cls, path, tip, friction=True):
        """The chain from the URDF's root to link ``tip``, parsed and reduced by Pinocchio."""
        full = _unique_frame_names(pin.buildModelFromUrdf(str(path)))
        last = full.frames[full.getFrameId(tip)].parentJoint
        path_joints = set(full.supports[last])
        locked = [j for j in range(1, full.njoints) if j not in path_joints]
        model = pin.buildReducedModel(full, locked, pin.neutral(full)) if locked else full
        return cls(model, friction)

    @classmethod
    def from_chain(cls, chain, params=None):
        """The same chain built with addJoint from a Chain's numbers (params: name -> value)."""
        value = _evaluator(chain, params)
        model = pin.Model()
        model.gravity.linear = value(chain.gravity).reshape(3)
        parent = 0
        for joint, body in zip(chain.joints, chain.bodies):
            axis = value(joint.axis).reshape(3)
            motion = (pin.JointModelRevoluteUnaligned(axis) if joint.kind == "revolute"
                      else pin.JointModelPrismaticUnaligned(axis))
            placement = pin.SE3(value(joint.rotation), value(joint.translation).reshape(3))
            parent = model.addJoint(parent, motion, placement, joint.name)
            inertia = pin.Inertia(value(body.mass).item(), value(body.com).reshape(3), value(body.inertia))
            model.appendBodyToJoint(parent, inertia, pin.SE3.Identity())
        for attribute, key in (("armature", "armature"), ("damping", "viscous"), ("friction", "coulomb")):
            setattr(model, attribute, np.array([value(getattr(j, key)).item() for j in chain.joints]))
        return cls(model)

    @property
    def joint_names(self):
        return list(self.model.names)[1:]

    def q(self, theta):
        """Pinocchio's configuration: θ_i, or (cos θ_i, sin θ_i) for a continuous joint."""
        theta = np.asarray(theta, dtype=float)
        q = np.zeros(self.model.nq)
        for joint in self.model.joints[1:]:
            angle = theta[joint.idx_v]
            if joint.nq == 2 and joint.nv == 1:
                q[joint.idx_q:joint.idx_q + 2] = np.cos(angle), np.sin(angle)
            elif joint.nq == 1 and joint.nv == 1:
                q[joint.idx_q] = angle
            else:
                raise ValueError(f"{joint.shortname()}: nq {joint.nq}, nv {joint.nv}; expected a one-degree-of-freedom joint")
        return q

    def friction(self, dtheta):
        return self.model.damping * dtheta + self.model.friction * np.sign(dtheta)

    def mass_matrix(self, theta):
        return pin.crba(self.model, self.data, self.q(theta)).copy()

    def gravity(self, theta):
        return pin.computeGeneralizedGravity(self.model, self.data, self.q(theta)).copy()

    def coriolis(self, theta, dtheta):
        q = self.q(theta)
        return pin.nonLinearEffects(self.model, self.data, q, dtheta) - self.gravity(theta)

    def C(self, theta, dtheta):
        return pin.computeCoriolisMatrix(self.model, self.data, self.q(theta), dtheta).copy()

    def inverse_dynamics(self, theta, dtheta, ddtheta):
        tau = pin.rnea(self.model, self.data, self.q(theta), dtheta, ddtheta)
        return tau + self.friction(dtheta)

    def forward_dynamics(self, theta, dtheta, tau):
        return pin.aba(self.model, self.data, self.q(theta), dtheta, tau - self.friction(dtheta)).copy()

    def kinetic_energy(self, theta, dtheta):
        """½ θ̇ᵀ I θ̇ with crba's I: computeKineticEnergy counts the armature of some joint
        types and not of others (Pinocchio 4.1), crba of all."""
        return 0.5 * dtheta @ self.mass_matrix(theta) @ dtheta

    def potential_energy(self, theta):
        return pin.computePotentialEnergy(self.model, self.data, self.q(theta))


def _unique_frame_names(model):
    """The model with duplicate frame names qualified by type, except the links' own frames.

    buildReducedModel looks frames up by name alone, and fails when a fixed joint and a
    link share a name (b1-z1's gripperStator).
    """
    counts = Counter(frame.name for frame in model.frames)
    for k, frame in enumerate(model.frames):
        if counts[frame.name] > 1 and frame.type != pin.FrameType.BODY:
            frame.name = f"{frame.name} ({frame.type})"
            model.frames[k] = frame
    return model


def _evaluator(chain, params):
    """SX -> numpy for a chain's numbers, substituting ``params`` for its symbols."""
    if not chain.params:
        return lambda sx: np.array(ca.DM(sx))
    values = [params[name] for name in chain.param_names]
    symbols = ca.vertcat(*chain.params)
    return lambda sx: np.array(ca.Function("value", [symbols], [sx])(values))


def random_states(rng, n, count=3):
    """(θ, θ̇, θ̈, τ) at random, ``count`` times."""
    return [tuple(rng.uniform(-s, s, n) for s in (np.pi, 2.0, 3.0, 5.0)) for _ in range(count)]


def relative_error(ours, theirs, floor=0.0):
    """max |ours - theirs| / max(max |theirs|, floor): ``floor`` is the scale of a term that may vanish."""
    ours, theirs = np.asarray(ours, dtype=float), np.asarray(theirs, dtype=float)
    assert ours.shape == theirs.shape, (ours.shape, theirs.shape)
    scale = max(np.max(np.abs(theirs)), floor)
    return np.max(np.abs(ours - theirs)) / scale if scale else float(np.max(np.abs(ours)))


def assert_agrees(eom, oracle, states, rtol=1e-10):
    """serialdyn's terms equal Pinocchio's at every (θ, θ̇, θ̈, τ) of ``states``; V up to a constant.

    Each error is relative to the term's largest entry, or, for terms that may vanish (a
    single joint has no Coriolis terms), to the scale of the equation they are part of:
    max |τ| for torques, max |I| max |θ̇| for C.
    """
    assert [j.name for j in eom.chain.joints] == oracle.joint_names
    offsets, scale = [], 0.0
    for theta, dtheta, ddtheta, tau in states:
        I = oracle.mass_matrix(theta)
        torque = np.max(np.abs(oracle.inverse_dynamics(theta, dtheta, ddtheta)))
        pairs = {
            "I": (eom.mass_matrix(theta), I, 0.0),
            "tau": (eom.inverse_dynamics(theta, dtheta, ddtheta), oracle.inverse_dynamics(theta, dtheta, ddtheta), 0.0),
            "friction": (eom.evaluate("friction", dtheta=dtheta), oracle.friction(dtheta), torque),
            "gravity": (eom.evaluate("gravity", theta=theta), oracle.gravity(theta), torque),
            "coriolis": (eom.evaluate("coriolis", theta=theta, dtheta=dtheta), oracle.coriolis(theta, dtheta), torque),
            "C": (eom.evaluate("C", theta=theta, dtheta=dtheta), oracle.C(theta, dtheta),
                  np.max(np.abs(I)) * np.max(np.abs(dtheta))),
            "T": (eom.evaluate("T", theta=theta, dtheta=dtheta), oracle.kinetic_energy(theta, dtheta), 0.0),
            "forward_dynamics": (eom.forward_dynamics(theta, dtheta, tau), oracle.forward_dynamics(theta, dtheta, tau), 0.0),
        }
        for name, (ours, theirs, floor) in pairs.items():
            error = relative_error(ours, theirs, floor)
            assert error <= rtol, f"{name} at theta={theta.tolist()}: relative error {error:.2e} > {rtol:.0e}"
        V = oracle.potential_energy(theta)
        offsets.append(eom.evaluate("V", theta=theta) - V)
        scale = max(scale, abs(V))
    assert np.ptp(offsets) <= rtol * scale, f"V - V_pinocchio varies by {np.ptp(offsets):.2e}"
