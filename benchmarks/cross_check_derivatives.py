"""serialdyn's derivatives of the dynamics against other engines, on robots not from example-robot-data.

    python benchmarks/cross_check_derivatives.py [--states K] [--compiled some|all|none]

Engines: Drake (pydrake: MultibodyPlant on AutoDiffXd, CalcInverseDynamics and the time
derivatives of the continuous plant, i.e. its articulated-body forward dynamics: exact
derivatives) and MuJoCo (mjd_inverseFD, one-sided differences, and mjd_transitionFD of one
explicit Euler step, central ones: agreement to a few 1e-6 is all one can ask). An engine that
is not installed is skipped.

Each engine reads the same description as serialdyn, with what serialdyn locks made rigid:
URDF joints off the base-to-tip path become fixed joints (a revolute or prismatic joint locked
at zero is its origin), MJCF joints off the path are deleted (a body without its joint sits at
its reference), and geometry, actuators, tendons and equality constraints are dropped; MuJoCo
drives the chain through plain motors of its own. Friction: the engines' joint damping is the
viscous b; the Coulomb f sign(v) (URDF friction, MJCF frictionloss, which MuJoCo would make a
constraint) is added as a known generalized force, whose derivative is 0 away from v = 0, as in
serialdyn. Armature: MuJoCo's from MJCF, Drake's rotor inertia (gear ratio 1) from the DH files.

Robots: the URDF copies in tests/urdf (pybullet_data, airo-models, Hello Robot's Stretch with its
prismatic lift and arm), tests/urdf/odd_arm.urdf, Drake's own acrobot and pendulum, the MJCF
files in tests/mjcf, the DH chain files of examples/ (PUMA 560 in both conventions, Stanford
arm, also with its masses and mass centres as parameters), random URDF chains (1 to 20 joints:
prismatic joints, fixed joints in the middle, axes off z and not of unit length, rpy offsets,
links without inertia, damping and Coulomb friction) and two of them as MuJoCo writes MJCF,
with armature and frictionloss, gravity given by names and params=, and the seed's symbolic
planar 3R with params= (an array and a dict). Where an engine cannot hold a published model (an
inertia that no rigid body has, a massless body with moments: Drake substitutes another,
MuJoCo refuses it), the rows show the models differing; a variant labelled "physical" or
"mass-0" gives both sides one corrected copy.

Printed: per robot, engine and serialdyn path (eom: CasADi; C: eom.compile()'s batch calls), the
largest relative difference over K random states, max|ours - theirs| / max|theirs| per matrix,
of tau and I (do the models agree?) and of the five derivatives.
"""

import argparse
import json
import logging
import os
import re
import tempfile
import time
import tomllib
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import casadi as ca
import numpy as np

import serialdyn as sd

ROOT = Path(__file__).resolve().parents[1]
URDFS = ROOT / "tests" / "urdf"
MJCFS = ROOT / "tests" / "mjcf"
# Drake reads its tags by their written prefix: ElementTree must write drake: back as drake:
NAMESPACES = {"drake": "http://drake.mit.edu"}
ET.register_namespace("drake", NAMESPACES["drake"])
QUANTITIES = ("tau", "I", "dtau/dq", "dtau/dv", "dfd/dq", "dfd/dv", "dfd/dtau")

try:
    import pydrake.all as drake
except ImportError:
    drake = None
try:
    import mujoco
except ImportError:
    mujoco = None


# Descriptions

class Robot:
    """A description both serialdyn and the engines read: URDF or MJCF text, and a tip."""

    def __init__(self, label, kind, text, tip=None, friction=False, params=None, directory=None, gravity=None,
                 symbolic_gravity=None, compiled=False, armature=False):
        self.label, self.kind, self.text, self.tip = label, kind, text, tip
        self.friction, self.params, self.directory, self.gravity = friction, params, directory, gravity
        self.symbolic_gravity = symbolic_gravity     # serialdyn's gravity= with names, given by params
        self.compiled = compiled                     # compared through eom.compile() too by default
        self.armature = armature                     # as Drake's rotor inertia, which MuJoCo's URDF lacks

    def chain(self, workdir):
        directory = Path(self.directory or workdir)
        path = directory / f"_cross_check_{os.getpid()}.{'urdf' if self.kind == 'urdf' else 'xml'}"
        path.write_text(self.text)
        try:
            gravity = {} if self.symbolic_gravity is None else {"gravity": self.symbolic_gravity}
            if self.kind == "urdf":
                return sd.from_urdf(path, tip=self.tip, snap=0.0, friction=self.friction, **gravity)
            return sd.from_mjcf(path, tip=self.tip, friction=self.friction, **gravity)
        finally:
            path.unlink()


def urdf_robot(label, path, tip=None, friction=False):
    return Robot(label, "urdf", Path(path).read_text(), tip, friction)


def mjcf_robot(label, path, tip=None, friction=False, compiled=False):
    return Robot(label, "mjcf", Path(path).read_text(), tip, friction, directory=Path(path).parent, compiled=compiled)


def declared(text):
    """The URDF text with its undeclared namespace prefixes (drake:, xacro: ...) declared, so
    that an XML parser reads it (serialdyn and Drake ignore or read them as they do the file)."""
    used = set(re.findall(r"</?([A-Za-z_][\w.-]*):", text)) | set(re.findall(r"\s([A-Za-z_][\w.-]*):[\w.-]+=", text))
    missing = sorted(used - set(re.findall(r"xmlns:([\w.-]+)=", text)) - {"xmlns"})
    for prefix in missing:
        ET.register_namespace(prefix, NAMESPACES.get(prefix, f"urn:{prefix}"))
    names = "".join(f' xmlns:{prefix}="{NAMESPACES.get(prefix, f"urn:{prefix}")}"' for prefix in missing)
    return re.sub(r"<robot\b", "<robot" + names, text, count=1) if names else text


def locked_urdf(text, path_joints, friction, transmissions=False):
    """The URDF with every movable joint off the chain fixed, geometry (and transmissions,
    unless they carry the armature) dropped, and the chain's <dynamics> kept only when friction
    is compared; and its root link."""
    root = ET.fromstring(declared(text))
    for link in root.iter("link"):
        for element in link.findall("visual") + link.findall("collision"):
            link.remove(element)
    for element in [] if transmissions else root.findall("transmission"):
        root.remove(element)
    for joint in root.findall("joint"):
        if joint.get("name") not in path_joints:
            joint.set("type", "fixed")
            for element in [e for e in joint if e.tag not in ("parent", "child", "origin")]:
                joint.remove(element)
        elif not friction:
            for element in joint.findall("dynamics"):
                joint.remove(element)
    links = {link.get("name") for link in root.findall("link")}
    parents = {joint.find("parent").get("link") for joint in root.findall("joint")}
    children = {joint.find("child").get("link") for joint in root.findall("joint")}
    (base,) = (links | parents) - children
    return ET.tostring(root, encoding="unicode"), base


def with_physical_inertias(text):
    """The URDF with each inertia that no rigid body has (a principal moment <= 0, or the
    triangle inequality broken) replaced by a sphere's of its largest moment: Drake and MuJoCo
    substitute or refuse such inertias, serialdyn and Pinocchio keep them."""
    root = ET.fromstring(declared(text))
    for inertial in root.iter("inertial"):
        inertia = inertial.find("inertia")
        value = {key: float(inertia.get(key, 0.0)) for key in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
        tensor = np.array([[value["ixx"], value["ixy"], value["ixz"]], [value["ixy"], value["iyy"], value["iyz"]],
                           [value["ixz"], value["iyz"], value["izz"]]])
        moments = np.linalg.eigvalsh(tensor)
        if moments[0] <= 0 or moments[0] + moments[1] < moments[2]:
            for key in value:
                inertia.set(key, f"{max(moments[2], 1e-6):.17g}" if key in ("ixx", "iyy", "izz") else "0")
    return ET.tostring(root, encoding="unicode")


def without_massless_inertia(text):
    """The URDF with the rotational inertia of its mass-0 links set to 0: Drake cannot hold a
    body with inertia but no mass (it substitutes another), serialdyn and Pinocchio keep it."""
    root = ET.fromstring(declared(text))
    for inertial in root.iter("inertial"):
        if float(inertial.find("mass").get("value")) == 0.0:
            for key in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"):
                inertial.find("inertia").set(key, "0")
    return ET.tostring(root, encoding="unicode")


def coulomb(text, names):
    """The Coulomb friction f_i of each chain joint, read from the URDF's <dynamics friction>."""
    joints = {joint.get("name"): joint for joint in ET.fromstring(declared(text)).findall("joint")}
    values = []
    for name in names:
        dynamics = joints[name].find("dynamics")
        values.append(float(dynamics.get("friction", 0.0)) if dynamics is not None else 0.0)
    return np.array(values)


# Random chains

def rotation_rpy(r, p, y):
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def principal_moments(rng, mass):
    """Principal moments of random point masses about their centre: a physical inertia."""
    points = rng.normal(scale=0.15, size=(4, 3))
    weights = rng.uniform(0.1, 1.0, size=4)
    weights *= mass / weights.sum()
    points -= weights @ points / mass
    inertia = sum(w * (p @ p * np.eye(3) - np.outer(p, p)) for w, p in zip(weights, points))
    return np.linalg.eigvalsh(inertia)


def vector(values):
    return " ".join(f"{v:.17g}" for v in values)


def random_urdf(label, n, seed, prismatic=0.25, fixed=0.3, massless=0.1, friction=False, compiled=False):
    """A random serial URDF of n movable joints: random origins and rpy, unit and non-unit axes
    off z, fixed joints between, some links without <inertial>, full inertia tensors."""
    rng = np.random.default_rng(seed)
    parts = [f'<robot name="{label}">', '<link name="base"/>']
    parent, k = "base", 0

    def link(name, inertial):
        if not inertial:
            return f'<link name="{name}"/>'
        mass = rng.uniform(0.3, 4.0)
        rpy = rng.uniform(-np.pi, np.pi, 3)
        rotation = rotation_rpy(*rpy)
        inertia = rotation @ np.diag(principal_moments(rng, mass)) @ rotation.T
        # URDF's tensor is in the <inertial> frame; give it there (not principal) with its own rpy
        tilt = rng.uniform(-1, 1, 3)
        local = rotation_rpy(*tilt).T @ inertia @ rotation_rpy(*tilt)
        return (f'<link name="{name}"><inertial><origin xyz="{vector(rng.normal(scale=0.1, size=3))}" '
                f'rpy="{vector(tilt)}"/><mass value="{mass:.17g}"/><inertia ixx="{local[0, 0]:.17g}" '
                f'iyy="{local[1, 1]:.17g}" izz="{local[2, 2]:.17g}" ixy="{local[0, 1]:.17g}" '
                f'ixz="{local[0, 2]:.17g}" iyz="{local[1, 2]:.17g}"/></inertial></link>')

    def joint(name, kind, child, axis=None, dynamics=""):
        origin = (f'<origin xyz="{vector(rng.normal(scale=0.25, size=3))}" '
                  f'rpy="{vector(rng.uniform(-np.pi, np.pi, 3))}"/>')
        axis = "" if axis is None else f'<axis xyz="{vector(axis)}"/>'
        limit = '<limit lower="-3" upper="3" effort="100" velocity="10"/>' if kind in ("revolute", "prismatic") else ""
        return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
                f'{origin}{axis}{limit}{dynamics}</joint>')

    while k < n:
        if rng.random() < fixed:
            child = f"f{k}_{len(parts)}"
            parts += [link(child, rng.random() > 0.5), joint(f"fixed_{len(parts)}", "fixed", child)]
            parent = child
            continue
        k += 1
        kind = "prismatic" if rng.random() < prismatic else rng.choice(["revolute", "continuous"])
        axis = rng.normal(size=3) * rng.choice([1.0, 2.5])          # not unit length sometimes
        dynamics = ""
        if friction:
            dynamics = f'<dynamics damping="{rng.uniform(0, 1):.17g}" friction="{rng.uniform(0, 0.5):.17g}"/>'
        child = f"l{k}"
        parts += [link(child, k == n or rng.random() > massless), joint(f"j{k}", kind, child, axis, dynamics)]
        parent = child
    parts.append("</robot>")
    return Robot(label, "urdf", "\n".join(parts), tip=f"l{n}", friction=friction, compiled=compiled)


def random_mjcf(label, n, seed, prismatic=0.25):
    """A random chain as MuJoCo writes it: random_urdf's (every link with a mass) through
    MuJoCo's URDF import and MjSpec.to_xml (nested <frame>s, quaternions, diaginertia), with a
    random armature and frictionloss on each joint."""
    spec = mujoco.MjSpec.from_string(random_urdf(label, n, seed, prismatic=prismatic, massless=0.0).text)
    rng = np.random.default_rng(seed)
    for joint in spec.joints:
        joint.armature, joint.frictionloss = rng.uniform(0.01, 0.5), rng.uniform(0.0, 0.3)
    return Robot(label, "mjcf", spec.to_xml(), tip=f"l{n}", friction=True)


def planar_urdf(lengths, masses, inertias):
    """The seed's planar nR arm as a URDF: joints about z, mass centres at link midpoints
    (the moments about x and y, which planar motion never meets, make a rigid body's)."""
    parts, parent, x = ['<robot name="planar">', '<link name="base"/>'], "base", 0.0
    for i, (a, m, inertia) in enumerate(zip(lengths, masses, inertias), start=1):
        parts += [f'<link name="l{i}"><inertial><origin xyz="{a / 2:.17g} 0 0"/><mass value="{m:.17g}"/>'
                  f'<inertia ixx="{inertia / 2:.17g}" iyy="{inertia / 2:.17g}" izz="{inertia:.17g}" ixy="0" ixz="0" '
                  f'iyz="0"/></inertial></link>',
                  f'<joint name="joint{i}" type="continuous"><parent link="{parent}"/><child link="l{i}"/>'
                  f'<origin xyz="{x:.17g} 0 0"/><axis xyz="0 0 1"/></joint>']
        parent, x = f"l{i}", a
    return "\n".join(parts + ["</robot>"])


# Engines: each returns, per state, a dict of QUANTITIES (in serialdyn's joint order)

def permutation(indices):
    """P with ours = P @ theirs: their vector's entries of our joints, in our order."""
    n = len(indices)
    matrix = np.zeros((n, n))
    matrix[np.arange(n), indices] = 1.0
    return matrix


class Warnings(logging.Handler):
    """Collects what a logger (Drake's) says while it parses, instead of printing it."""

    def __init__(self, name):
        super().__init__()
        self.logger, self.messages = logging.getLogger(name), []

    def emit(self, record):
        self.messages.append(record.getMessage())

    def __enter__(self):
        self.logger.addHandler(self)
        self.propagate, self.logger.propagate = self.logger.propagate, False
        return self

    def __exit__(self, *exc):
        self.logger.removeHandler(self)
        self.logger.propagate = self.propagate


class Drake:
    name = "drake"
    floor = 1e-6         # a matrix that is 0 (a 1-joint arm's 2C) holds rounding of 1e-17: compared absolutely

    def __init__(self, robot, names):
        if robot.kind != "urdf":
            raise RuntimeError("not a URDF (the MJCF is compared with MuJoCo)")
        text, base = locked_urdf(robot.text, set(names), robot.friction, transmissions=robot.armature)
        plant = drake.MultibodyPlant(0.0)
        with Warnings("drake") as parsing:
            drake.Parser(plant).AddModelsFromString(text, "urdf")
        self.warnings = parsing.messages
        if base != "world":        # Drake's world body; a URDF may name it itself
            plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(base))
        if robot.gravity is not None:
            plant.mutable_gravity_field().set_gravity_vector(robot.gravity)
        plant.Finalize()
        if plant.num_velocities() != len(names):
            raise RuntimeError(f"Drake has {plant.num_velocities()} velocities, serialdyn {len(names)} joints")
        self.P = permutation([plant.GetJointByName(name).velocity_start() for name in names])
        self.plant = plant.ToAutoDiffXd()
        self.context = self.plant.CreateDefaultContext()
        self.coulomb = coulomb(robot.text, names) if robot.friction else np.zeros(len(names))

    def _set(self, theta, dtheta, extra):
        P, n = self.P, len(theta)
        x = drake.InitializeAutoDiff(np.concatenate([P.T @ theta, P.T @ dtheta, P.T @ extra]))[:, 0]
        self.plant.SetPositions(self.context, x[:n])
        self.plant.SetVelocities(self.context, x[n:2 * n])
        return x[2 * n:]

    def _split(self, y, n, k):
        value = self.P @ drake.ExtractValue(y).ravel()
        gradient = self.P @ drake.ExtractGradient(y)
        return value, [gradient[:, j * n:(j + 1) * n] @ self.P.T for j in range(k)]

    def quantities(self, theta, dtheta, ddtheta, tau):
        n, P = len(theta), self.P
        ddtheta_ad = self._set(theta, dtheta, ddtheta)
        forces = drake.MultibodyForces_[drake.AutoDiffXd](self.plant)
        self.plant.CalcForceElementsContribution(self.context, forces)
        inverse = self.plant.CalcInverseDynamics(self.context, ddtheta_ad, forces)
        value, (dq, dv, da) = self._split(inverse, n, 3)
        out = {"tau": value + self.coulomb * np.sign(dtheta), "I": da, "dtau/dq": dq, "dtau/dv": dv}
        applied = self._set(theta, dtheta, tau - self.coulomb * np.sign(dtheta))
        self.plant.get_applied_generalized_force_input_port().FixValue(self.context, applied)
        try:
            acceleration = self.plant.EvalTimeDerivatives(self.context).CopyToVector()[n:]
        except RuntimeError as error:   # its articulated-body algorithm refuses massless wrist links
            self.warnings.append(str(error))
            return out
        _, (dq, dv, du) = self._split(acceleration, n, 3)
        out.update({"dfd/dq": dq, "dfd/dv": dv, "dfd/dtau": du})
        return out


def plain_motors(model):
    """The motors added for the chain's joints as plain torques: they take the file's default
    <general> (a ctrlrange, a servo's gain and bias), and URDF's <limit effort> clamps them."""
    model.jnt_actfrclimited[:] = 0
    model.actuator_ctrllimited[:] = model.actuator_forcelimited[:] = 0
    model.actuator_gaintype[:] = mujoco.mjtGain.mjGAIN_FIXED
    model.actuator_biastype[:] = mujoco.mjtBias.mjBIAS_NONE
    model.actuator_dyntype[:] = mujoco.mjtDyn.mjDYN_NONE
    model.actuator_gainprm[:] = model.actuator_biasprm[:] = 0.0
    model.actuator_gainprm[:, 0] = 1.0


def explicit_dynamics(model, friction):
    """No constraints, springs or frictionloss, damping only when friction is compared, and
    an explicit Euler step (its implicit damping off), so that v' = v + h qacc(q, v, u)."""
    if not friction:
        model.dof_damping[:] = 0.0
    model.opt.timestep = MuJoCo.STEP
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    off = mujoco.mjtDisableBit
    model.opt.disableflags |= (off.mjDSBL_CONSTRAINT | off.mjDSBL_FRICTIONLOSS | off.mjDSBL_SPRING
                               | getattr(off, "mjDSBL_EULERDAMP", 0))


class MuJoCo:
    name = "mujoco"
    floor = 1e-3         # differences of step 1e-6 leave noise of 1e-9 in a matrix that is 0
    STEP = 1e-2

    def __init__(self, robot, names):
        if robot.armature:
            raise RuntimeError("armature as Drake's rotor inertia, which MuJoCo's URDF does not read")
        if robot.kind == "urdf":
            text, base = locked_urdf(robot.text, set(names), robot.friction)
            if base == "world":      # Drake's fixed world, which MuJoCo wants declared (and names its own)
                text = re.sub(r'link="world"', 'link="urdf_world"', text).replace(">", '><link name="urdf_world"/>', 1)
            spec = mujoco.MjSpec.from_string(text)
        else:
            spec = self._mjcf_spec(robot, names)
        for name in names:
            actuator = spec.add_actuator()
            actuator.target, actuator.trntype = name, mujoco.mjtTrn.mjTRN_JOINT
        self.model = spec.compile()
        plain_motors(self.model)
        explicit_dynamics(self.model, robot.friction)
        if robot.gravity is not None:
            self.model.opt.gravity = robot.gravity
        if self.model.nv != len(names):
            raise RuntimeError(f"MuJoCo has {self.model.nv} velocities, serialdyn {len(names)} joints")
        self.data = mujoco.MjData(self.model)
        self.warnings = []
        joints = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, name) for name in names]
        self.P = permutation([self.model.jnt_dofadr[j] for j in joints])
        self.qpos = [self.model.jnt_qposadr[j] for j in joints]
        # frictionloss is a constraint in MuJoCo: its f is taken as a known force f sign(v), as on Drake
        self.coulomb = self.P @ self.model.dof_frictionloss if robot.friction else np.zeros(len(names))

    @staticmethod
    def _mjcf_spec(robot, names):
        """The MJCF with its joints off the chain deleted (so their bodies sit at the reference,
        as serialdyn locks them) and what couples or drives joints removed."""
        with tempfile.NamedTemporaryFile("w", suffix=".xml", dir=robot.directory, delete=False) as file:
            file.write(robot.text)
        try:
            spec = mujoco.MjSpec.from_file(file.name)
        finally:
            os.unlink(file.name)
        for group in (spec.actuators, spec.equalities, spec.tendons, spec.keys, spec.sensors):
            for element in list(group):
                spec.delete(element)
        for joint in list(spec.joints):
            if joint.name not in names:
                spec.delete(joint)
        for body in spec.bodies:
            body.gravcomp = 0.0
        return spec

    def _state(self, theta, dtheta):
        self.data.qpos[:] = self.model.qpos0
        self.data.qpos[self.qpos] = theta
        self.data.qvel[:] = self.P.T @ dtheta

    def quantities(self, theta, dtheta, ddtheta, tau):
        m, d, P, n = self.model, self.data, self.P, len(theta)
        self._state(theta, dtheta)
        d.qacc[:] = P.T @ ddtheta
        mujoco.mj_inverse(m, d)
        value = P @ d.qfrc_inverse + self.coulomb * np.sign(dtheta)
        inertia = np.zeros((n, n))
        mujoco.mj_fullM(m, d, inertia)
        dq, dv, da = (np.zeros((n, n)) for _ in range(3))
        mujoco.mjd_inverseFD(m, d, 1e-6, 0, dq, dv, da, None, None, None, None)
        # mjd_inverseFD stores d(output)/d(input) transposed: row j holds d tau / d x_j
        out = {"tau": value, "I": P @ inertia @ P.T, "dtau/dq": P @ dq.T @ P.T, "dtau/dv": P @ dv.T @ P.T}
        self._state(theta, dtheta)
        d.ctrl[:] = tau - self.coulomb * np.sign(dtheta)
        mujoco.mj_forward(m, d)
        A = np.zeros((2 * n, 2 * n))
        B = np.zeros((2 * n, n))
        mujoco.mjd_transitionFD(m, d, 1e-6, 1, A, B, None, None)
        # one Euler step: v' = v + h qacc(q, v, u), so dqacc/dx = (dv'/dx - [x is v]) / h
        h = m.opt.timestep
        out.update({"dfd/dq": P @ A[n:, :n] @ P.T / h, "dfd/dv": P @ (A[n:, n:] - np.eye(n)) @ P.T / h,
                    "dfd/dtau": P @ B[n:] / h})
        return out


# serialdyn

def serialdyn_paths(eom, compiled, params):
    """(name, evaluate): evaluate(theta, dtheta, ddtheta, tau) of N states -> dict of QUANTITIES (N, ...)."""
    def evaluate(source):
        def run(theta, dtheta, ddtheta, tau):
            inverse = source.inverse_dynamics_derivatives(theta, dtheta, ddtheta, params=params)
            forward = source.forward_dynamics_derivatives(theta, dtheta, tau, params=params)
            masses = source.mass_matrix(theta, params=params)
            return dict(zip(QUANTITIES, (source.inverse_dynamics(theta, dtheta, ddtheta, params=params), masses,
                                         *inverse, *forward)))
        return run
    paths = [("eom", evaluate(eom))]
    if compiled is not None:
        paths.append(("C", evaluate(compiled)))
    return paths


def relative(ours, theirs, floor=1e-9):
    """max|ours - theirs| / max|theirs|; matrices whose entries are all below floor (a
    1-joint arm's 2C, structurally 0) are compared absolutely, as their rounding is."""
    return np.max(np.abs(ours - theirs)) / max(np.max(np.abs(theirs)), floor)


def states(eom, count, rng, params):
    n = eom.n
    theta = rng.uniform(-np.pi, np.pi, (count, n))
    dtheta = rng.uniform(-2, 2, (count, n))
    dtheta[0, ::2] = 0.0     # joints at rest: Coulomb friction's sign(0) = 0 and no derivative, both sides
    ddtheta = rng.uniform(-3, 3, (count, n))
    tau = eom.inverse_dynamics(theta, dtheta, rng.uniform(-3, 3, (count, n)), params=params)
    return theta, dtheta, ddtheta, tau


def check(robot, engines, count, compiled, workdir):
    """Rows of the table for one robot; ``compiled``: whether to call eom.compile()'s C as well."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sd.PhysicalConsistencyWarning)
        chain = robot.chain(workdir)
    eom = sd.derive(chain)
    names = [joint.name for joint in chain.joints]
    fast = eom.compile() if compiled else None
    params = robot.params
    values = states(eom, count, np.random.default_rng(len(robot.label)), params)
    rows = []
    for engine in engines:
        try:
            oracle = engine(robot, names)
        except Exception as error:      # an engine that cannot read the file is reported, not fatal
            rows.append((robot.label, eom.n, engine.name, "-", f"skipped: {str(error).splitlines()[0][:90]}"))
            continue
        theirs = [oracle.quantities(*(x[k] for x in values)) for k in range(count)]
        for path, evaluate in serialdyn_paths(eom, fast, params):
            ours = evaluate(*values)
            worst = [max(relative(ours[q][k], theirs[k][q], oracle.floor) for k in range(count))
                     if q in theirs[0] else np.nan for q in QUANTITIES]
            said = "; the engine said: " + oracle.warnings[0].splitlines()[0][-70:] if oracle.warnings else ""
            changed = f"  (models differ{said})" if max(worst[:2]) > 1e-9 else ""
            if len(theirs[0]) < len(QUANTITIES):
                changed += f"  (no forward dynamics: {oracle.warnings[-1].splitlines()[0][:70]})"
            rows.append((robot.label, eom.n, engine.name, path, "  ".join(f"{w:9.1e}" for w in worst) + changed))
    return rows


def robots():
    drake_share = Path(drake.__file__).parent / "share" / "drake" / "examples" if drake else None
    found = [
        urdf_robot("iiwa (pybullet)", URDFS / "pybullet_data/kuka_iiwa/model.urdf"),
        Robot("iiwa, gravity params", "urdf", (URDFS / "pybullet_data/kuka_iiwa/model.urdf").read_text(),
              symbolic_gravity=("gx", 0, "-g"), params={"gx": 1.5, "g": 9.5}, gravity=[1.5, 0.0, -9.5],
              compiled=True),
        Robot("arm.xml, gravity params", "mjcf", (MJCFS / "arm.xml").read_text(), tip="hand", directory=MJCFS,
              symbolic_gravity=(0, "gy", "-g"), params={"gy": -2.0, "g": 9.0}, gravity=[0.0, -2.0, -9.0]),
        urdf_robot("panda (pybullet)", URDFS / "pybullet_data/franka_panda/panda.urdf"),
        Robot("panda (pybullet) mass-0", "urdf",
              without_massless_inertia((URDFS / "pybullet_data/franka_panda/panda.urdf").read_text())),
        urdf_robot("xarm6 (pybullet)", URDFS / "pybullet_data/xarm/xarm6_robot.urdf"),
        urdf_robot("xarm6 friction", URDFS / "pybullet_data/xarm/xarm6_robot.urdf", friction=True),
        urdf_robot("two joints, fixed", URDFS / "pybullet_data/TwoJointRobot_w_fixedJoints.urdf"),
        urdf_robot("ur3e (airo)", URDFS / "airo_models/arms/ur3e/ur3e.urdf"),
        urdf_robot("ur5e (airo)", URDFS / "airo_models/arms/ur5e/ur5e.urdf"),
        Robot("xarm6 physical friction", "urdf", with_physical_inertias(
            (URDFS / "pybullet_data/xarm/xarm6_robot.urdf").read_text()), friction=True, compiled=True),
        Robot("two joints physical", "urdf", with_physical_inertias(
            (URDFS / "pybullet_data/TwoJointRobot_w_fixedJoints.urdf").read_text())),
        Robot("stretch RE2 physical", "urdf", without_massless_inertia(with_physical_inertias(
            (URDFS / "stretch_urdf/RE2V0/stretch_description_RE2V0_tool_stretch_dex_wrist.urdf").read_text())),
            tip="link_gripper_finger_left"),
        Robot("stretch RE1 physical", "urdf", without_massless_inertia(with_physical_inertias(
            (URDFS / "stretch_urdf/RE1V0/stretch_description_RE1V0_tool_stretch_gripper.urdf").read_text())),
            tip="link_gripper_finger_left", compiled=True),
        urdf_robot("stretch RE1 gripper", URDFS / "stretch_urdf/RE1V0/stretch_description_RE1V0_tool_stretch_gripper.urdf",
                   tip="link_gripper_finger_left"),
        urdf_robot("stretch RE2 wrist", URDFS / "stretch_urdf/RE2V0/stretch_description_RE2V0_tool_stretch_dex_wrist.urdf",
                   tip="link_gripper_finger_left"),
        urdf_robot("odd_arm", URDFS / "odd_arm.urdf", tip="l4"),
        urdf_robot("odd_arm friction", URDFS / "odd_arm.urdf", tip="l4", friction=True),
        mjcf_robot("arm.xml (mjcf)", MJCFS / "arm.xml", tip="hand"),
        mjcf_robot("arm.xml friction", MJCFS / "arm.xml", tip="hand", friction=True, compiled=True),
        mjcf_robot("panda (menagerie)", MJCFS / "menagerie/panda.xml", tip="hand"),
        mjcf_robot("ur5e (menagerie)", MJCFS / "menagerie/ur5e.xml"),
        mjcf_robot("ur5e (menagerie) friction", MJCFS / "menagerie/ur5e.xml", friction=True),
        random_urdf("random 1", 1, 1),
        random_urdf("random 3, prismatic", 3, 2, prismatic=0.7, compiled=True),
        random_urdf("random 7", 7, 3),
        random_urdf("random 7 friction", 7, 4, friction=True),
        random_urdf("random 13", 13, 5),
        random_urdf("random 18", 18, 6, prismatic=0.2, massless=0.0, compiled=True),
        random_urdf("random 20 massless", 20, 7),
    ]
    if mujoco is not None:
        found += [random_mjcf("random 7 mjcf armature", 7, 8), random_mjcf("random 12 mjcf armature", 12, 9, 0.4)]
    if drake_share is not None:
        found += [urdf_robot("acrobot (drake)", drake_share / "acrobot/Acrobot.urdf"),
                  urdf_robot("pendulum (drake)", drake_share / "pendulum/Pendulum.urdf")]
    return found


def numbers(expression):
    """A numeric SX as a numpy array."""
    return np.array(ca.DM(ca.evalf(expression)))


def rpy_of(R):
    """URDF's roll, pitch, yaw of a rotation matrix (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    pitch = np.arctan2(-R[2, 0], np.hypot(R[2, 1], R[2, 2]))
    if np.hypot(R[2, 1], R[2, 2]) < 1e-12:              # pitch = ±pi/2: put it all in yaw
        return 0.0, pitch, np.arctan2(-R[0, 1], R[1, 1])
    return np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])


def chain_urdf(chain):
    """A numeric sd.Chain (a DH table, say) written as a URDF for the engines: each joint's
    placement as an <origin>, its friction as <dynamics>, its armature as Drake's rotor inertia
    (gear ratio 1), each body's mass centre and inertia about it in its link frame."""
    parts, parent = [f'<robot name="{chain.name}" xmlns:drake="{NAMESPACES["drake"]}">', '<link name="base"/>'], "base"
    for i, (joint, body) in enumerate(zip(chain.joints, chain.bodies), start=1):
        R, p, axis = numbers(joint.rotation), numbers(joint.translation).ravel(), numbers(joint.axis).ravel()
        rpy = rpy_of(R)
        assert np.abs(rotation_rpy(*rpy) - R).max() < 1e-14, (chain.name, i)
        mass, com, inertia = numbers(body.mass).item(), numbers(body.com).ravel(), numbers(body.inertia)
        inertial = "" if mass == 0 and not inertia.any() else (
            f'<inertial><origin xyz="{vector(com)}"/><mass value="{mass:.17g}"/><inertia ixx="{inertia[0, 0]:.17g}" '
            f'iyy="{inertia[1, 1]:.17g}" izz="{inertia[2, 2]:.17g}" ixy="{inertia[0, 1]:.17g}" ixz="{inertia[0, 2]:.17g}" '
            f'iyz="{inertia[1, 2]:.17g}"/></inertial>')
        parts.append(f'<link name="l{i}">{inertial}</link>')
        parts.append(f'<joint name="{joint.name}" type="{joint.kind}"><parent link="{parent}"/><child link="l{i}"/>'
                     f'<origin xyz="{vector(p)}" rpy="{vector(rpy)}"/><axis xyz="{vector(axis)}"/>'
                     '<limit lower="-3" upper="3" effort="100" velocity="10"/>'
                     f'<dynamics damping="{numbers(joint.viscous).item():.17g}" friction="{numbers(joint.coulomb).item():.17g}"/>'
                     '</joint>')
        armature = numbers(joint.armature).item()
        if armature:
            parts.append(f'<transmission name="t{i}"><type>transmission_interface/SimpleTransmission</type>'
                         f'<joint name="{joint.name}"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>'
                         f'<actuator name="a{i}"><drake:rotor_inertia value="{armature:.17g}"/>'
                         '<drake:gear_ratio value="1"/></actuator></transmission>')
        parent = f"l{i}"
    return "\n".join(parts + ["</robot>"])


def toml_value(value):
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return json.dumps(value)


def physical_toml(path, symbolic=False):
    """A chain file with the inertias Drake would replace made a rigid body's (massless
    bodies' moments dropped, the others a sphere's of their largest moment, the same in every
    frame), so that both sides hold one model; every other number as published. symbolic:
    each link's mass and mass centre as parameters instead (m1, c1x, ...); with their values."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sd.PhysicalConsistencyWarning)
        chain = sd.load(path)
    data = tomllib.loads(Path(path).read_text())
    values = {}
    for i, (link, body) in enumerate(zip(data["links"], chain.bodies), start=1):
        moments = np.linalg.eigvalsh(numbers(body.inertia))
        if numbers(body.mass).item() == 0.0:
            link["inertia"] = [0.0] * 6
        elif moments[0] <= 0 or moments[0] + moments[1] < moments[2]:
            link["inertia"] = [max(moments[2], 1e-6)] * 3 + [0.0] * 3
        if symbolic and "mass" in link:
            names = [f"m{i}"] + [f"c{i}{axis}" for axis in "xyz"]
            values.update(zip(names, [float(link["mass"])] + [float(c) for c in link["com"]]))
            link["mass"], link["com"] = names[0], names[1:]
    lines = [f"{key} = {toml_value(value)}" for key, value in data.items() if key != "links"]
    for link in data["links"]:
        lines += ["", "[[links]]"] + [f"{key} = {toml_value(value)}" for key, value in link.items()]
    return "\n".join(lines) + "\n", values


def description_robots():
    """The DH chain files of examples/ (rotor inertia as armature, friction), read by
    serialdyn's DH description, against their URDF on Drake's side; the Stanford arm also
    with its masses and mass centres as parameters, given by params=."""
    made = []
    # not irb140.toml: its wrist links are massless with moments, which Drake cannot hold, and
    # without their moments its I is singular
    for stem, symbolic in (("puma560_standard", False), ("puma560_modified", False), ("stanford", False),
                           ("stanford", True)):
        robot = Robot(f"{stem} (DH)" + (", params" if symbolic else ""), "urdf", "", friction=True, armature=True,
                      compiled=symbolic)
        robot.chain = lambda workdir, robot=robot, stem=stem, symbolic=symbolic: dh_chain(robot, stem, symbolic,
                                                                                           workdir)
        made.append(robot)
    return made


def dh_chain(robot, stem, symbolic, workdir):
    """The chain of examples/STEM.toml made physical (symbolic: with parameters, whose values
    become robot.params), and its URDF and gravity for the engines, from the numbers."""
    path = Path(workdir) / f"{stem}.toml"
    numeric = physical_toml(ROOT / "examples" / f"{stem}.toml")[0]
    path.write_text(numeric)
    chain = sd.load(path)
    robot.text, robot.gravity = chain_urdf(chain), numbers(chain.gravity).ravel()
    if not symbolic:
        return chain
    text, robot.params = physical_toml(ROOT / "examples" / f"{stem}.toml", symbolic=True)
    path.write_text(text)
    return sd.load(path)


def planar_robots():
    """sd.planar(3)'s symbols given by params=, an array and a dict, against the same numbers in a URDF."""
    eom = sd.derive(sd.planar(3))
    lengths, masses, inertias, g = [1.0, 0.8, 0.5], [3.0, 2.0, 1.0], [0.3, 0.2, 0.1], 9.81
    values = dict(zip(["a1", "a2", "a3", "m1", "m2", "m3", "I1", "I2", "I3", "g"], lengths + masses + inertias + [g]))
    array = np.array([values[name] for name in eom.param_names])
    text = planar_urdf(lengths, masses, inertias)
    made = []
    for label, params in (("planar3 params array", array), ("planar3 params dict", values)):
        robot = Robot(label, "urdf", text, params=params, gravity=[0.0, -g, 0.0], compiled=True)
        robot.chain = lambda workdir: sd.planar(3)
        made.append(robot)
    return made


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, default=4)
    parser.add_argument("--compiled", choices=("some", "all", "none"), default="some",
                        help="which robots go through eom.compile() (the C) as well: the eight marked so "
                             "(about a minute of compiling on a cold cache), all (about 7 minutes), none")
    args = parser.parse_args()
    engines = [e for e, module in ((Drake, drake), (MuJoCo, mujoco)) if module is not None]
    print("engines:", ", ".join(e.name for e in engines) or "none installed",
          "| skipped:", ", ".join(n for n, m in (("drake", drake), ("mujoco", mujoco)) if m is None) or "none")
    print(f"{'robot':24s} {'n':>2s} {'engine':7s} {'path':4s} " + "  ".join(f"{q:>9s}" for q in QUANTITIES))
    start = time.time()
    with tempfile.TemporaryDirectory() as workdir:
        for robot in robots() + description_robots() + planar_robots():
            compiled = args.compiled == "all" or (args.compiled == "some" and robot.compiled)
            for row in check(robot, engines, args.states, compiled, workdir):
                print(f"{row[0]:24s} {row[1]:2d} {row[2]:7s} {row[3]:4s} {row[4]}", flush=True)
    print(f"{time.time() - start:.0f} s")


if __name__ == "__main__":
    main()
