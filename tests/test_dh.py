"""Denavit–Hartenberg chains: both conventions agree, and both agree with Pinocchio.

The Pinocchio models are built here from the DH rows with numpy, independently of
serialdyn's conversion of the rows into joint placements.
"""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import serialdyn as sd
from serialdyn.descriptions.files import tomllib

EXAMPLES = Path(__file__).parent.parent / "examples"
# The published inertias that break the triangle inequality are tested in test_published.py.
pytestmark = pytest.mark.filterwarnings("ignore::serialdyn.PhysicalConsistencyWarning")


def Rz(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def Rx(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def number(text):
    return float(eval(str(text), {"pi": np.pi}))


def numbers(entries):
    """A file's list (or list of lists) of numbers and expressions, as a float array."""
    return np.frompyfunc(number, 1, 1)(np.array(entries, dtype=object)).astype(float)


def inertia_matrix(entries):
    """3 rows of 3, or the six [xx, yy, zz, xy, xz, yz]."""
    values = numbers(entries)
    if values.shape == (3, 3):
        return values
    xx, yy, zz, xy, xz, yz = values
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def pinocchio_from_dh(path):
    """A pin.Model of a DH file: joint i moves about z of frame i-1 (standard) or of frame i (modified)."""
    return pinocchio_from_table(tomllib.loads(Path(path).read_text()))


def pinocchio_from_table(data):
    """A pin.Model of a DH chain given as the chain-file schema's dict."""
    model = pin.Model()
    model.gravity.linear = np.array(data["gravity"], dtype=float)
    parent, placement = 0, pin.SE3.Identity()
    armature = []
    for k, link in enumerate(data["links"]):
        a, alpha, d, theta = (number(link[key]) for key in ("a", "alpha", "d", "theta"))
        prismatic = link.get("joint", "revolute") == "prismatic"
        joint = pin.JointModelPZ() if prismatic else pin.JointModelRZ()
        if data["convention"] == "standard":
            joint_placement = placement
            body_placement = pin.SE3(Rz(theta) @ Rx(alpha), Rz(theta) @ np.array([a, 0, d]))
            placement = body_placement
        else:
            joint_placement = pin.SE3(Rx(alpha) @ Rz(theta), np.array([a, 0, 0]) + Rx(alpha) @ np.array([0, 0, d]))
            body_placement = pin.SE3.Identity()
        parent = model.addJoint(parent, joint, joint_placement, f"joint{k + 1}")
        inertia = pin.Inertia(number(link["mass"]), numbers(link.get("com", [0, 0, 0])),
                              inertia_matrix(link.get("inertia", [0] * 6)))
        model.appendBodyToJoint(parent, inertia, body_placement)
        armature.append(number(link.get("armature", 0.0)))
    model.armature = np.array(armature)
    return model


ROBOTS = ["puma560_standard.toml", "puma560_modified.toml", "stanford.toml", "irb140.toml"]


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request):
    path = EXAMPLES / request.param
    return sd.derive(sd.load(path)), pinocchio_from_dh(path)


def relative(a, b):
    return np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b)))


def test_dh_chains_against_pinocchio(robot):
    eom, model = robot
    data = model.createData()
    rng = np.random.default_rng(11)
    for _ in range(5):
        q, v, a = (rng.uniform(-1.5, 1.5, eom.n) for _ in range(3))
        friction = eom.evaluate("friction", dtheta=v)
        assert relative(eom.mass_matrix(q), pin.crba(model, data, q)) < 1e-10
        assert relative(eom.inverse_dynamics(q, v, a) - friction, pin.rnea(model, data, q, v, a)) < 1e-10
        gravity = pin.computeGeneralizedGravity(model, data, q)
        assert relative(eom.evaluate("gravity", theta=q), gravity) < 1e-10
        assert relative(eom.evaluate("coriolis", theta=q, dtheta=v),
                        pin.nonLinearEffects(model, data, q, v) - gravity) < 1e-10
        assert relative(eom.evaluate("C", theta=q, dtheta=v), pin.computeCoriolisMatrix(model, data, q, v)) < 1e-10
        assert eom.evaluate("T", theta=q, dtheta=v) == pytest.approx(
            pin.computeKineticEnergy(model, data, q, v), rel=1e-10)
        if np.linalg.matrix_rank(eom.mass_matrix(q)) == eom.n:  # not the IRB 140, massless at the tip
            tau = rng.uniform(-5, 5, eom.n)
            assert relative(eom.forward_dynamics(q, v, tau + friction), pin.aba(model, data, q, v, tau)) < 1e-10


def test_potential_energy_against_pinocchio_up_to_a_constant(robot):
    eom, model = robot
    data = model.createData()
    rng = np.random.default_rng(12)
    offsets, scale = [], 1.0
    for _ in range(4):
        q = rng.uniform(-1.5, 1.5, eom.n)
        V = pin.computePotentialEnergy(model, data, q)
        offsets.append(eom.evaluate("V", theta=q) - V)
        scale = max(scale, abs(V))
    np.testing.assert_allclose(offsets, offsets[0], atol=1e-10 * scale)


def dh_frames(data, q):
    """Frames 1..n of a DH file's table at q: the products of the rows' 4x4 transforms."""
    frames, T = [], np.eye(4)
    for k, link in enumerate(data["links"]):
        a, alpha, d, theta = (number(link[key]) for key in ("a", "alpha", "d", "theta"))
        d, theta = (d + q[k], theta) if link.get("joint", "revolute") == "prismatic" else (d, theta + q[k])
        A = np.eye(4)
        if data["convention"] == "standard":    # Rz(theta) Tz(d) Tx(a) Rx(alpha)
            A[:3, :3], A[:3, 3] = Rz(theta) @ Rx(alpha), Rz(theta) @ np.array([a, 0, d])
        else:                                   # Rx(alpha) Tx(a) Rz(theta) Tz(d)
            A[:3, :3], A[:3, 3] = Rx(alpha) @ Rz(theta), np.array([a, 0, 0]) + Rx(alpha) @ np.array([0, 0, d])
        T = T @ A
        frames.append(T)
    return frames


@pytest.mark.parametrize("name", ROBOTS)
def test_link_frames_are_the_convention_s_frames_and_the_tool_its_last(name):
    """kinematics.md: link i is frame i of the convention (in the standard one at the far end
    of link i, not on joint i's axis), and the tool is frame n."""
    data = tomllib.loads((EXAMPLES / name).read_text())
    eom = sd.derive(sd.load(EXAMPLES / name))
    q = np.random.default_rng(14).uniform(-1.5, 1.5, eom.n)
    expected = dh_frames(data, q)
    for k, T in enumerate(expected):
        np.testing.assert_allclose(eom.frame_pose(f"link{k + 1}", q), T, atol=1e-12)
    np.testing.assert_allclose(eom.frame_pose("tool", q), expected[-1], atol=1e-12)


def test_the_tool_of_a_standard_planar_table_is_at_the_tip():
    rows = [{"a": 1.0, "alpha": 0, "d": 0, "theta": 0}, {"a": 0.8, "alpha": 0, "d": 0, "theta": 0}]
    bodies = [sd.Body(1.0, [-0.5, 0, 0], np.eye(3) * 0.01), sd.Body(1.0, [-0.4, 0, 0], np.eye(3) * 0.01)]
    eom = sd.derive(sd.dh(rows, bodies=bodies))
    assert eom.frames == ("base", "link1", "link2", "tool")
    q = [0.3, 0.4]
    tip = [np.cos(0.3) + 0.8 * np.cos(0.7), np.sin(0.3) + 0.8 * np.sin(0.7), 0]
    np.testing.assert_allclose(eom.frame_pose("tool", q)[:3, 3], tip, atol=1e-15)
    np.testing.assert_allclose(eom.frame_pose("link1", q)[:3, 3], [np.cos(0.3), np.sin(0.3), 0], atol=1e-15)
    # The Jacobian is that of the tip: v = d(tip)/dq
    J = eom.frame_jacobian("tool", q)
    np.testing.assert_allclose(J[3:5], [[-tip[1], -0.8 * np.sin(0.7)], [tip[0], 0.8 * np.cos(0.7)]], atol=1e-15)


def test_standard_and_modified_puma_are_the_same_robot():
    standard = sd.derive(sd.load(EXAMPLES / "puma560_standard.toml"))
    modified = sd.derive(sd.load(EXAMPLES / "puma560_modified.toml"))
    rng = np.random.default_rng(13)
    for _ in range(5):
        q, v, a = (rng.uniform(-2, 2, 6) for _ in range(3))
        np.testing.assert_allclose(standard.mass_matrix(q), modified.mass_matrix(q), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(standard.inverse_dynamics(q, v, a), modified.inverse_dynamics(q, v, a),
                                   rtol=1e-12, atol=1e-11)
        np.testing.assert_allclose(standard.evaluate("gravity", theta=q), modified.evaluate("gravity", theta=q),
                                   rtol=1e-12, atol=1e-11)


def test_symbolic_dh_parameters_and_base_transform():
    """A 2R arm in DH with symbolic lengths, mounted upside down, against the planar closed form."""
    rows = [{"a": "a1", "alpha": 0, "d": 0, "theta": 0}, {"a": "a2", "alpha": 0, "d": 0, "theta": 0}]
    rod = [sd.Body("m1", ["-a1/2", 0, 0], [0, "I1", "I1", 0, 0, 0]),
           sd.Body("m2", ["-a2/2", 0, 0], [0, "I2", "I2", 0, 0, 0])]
    flip = [[1, 0, 0, 0], [0, -1, 0, 0], [0, 0, -1, 0], [0, 0, 0, 1]]
    arm = sd.derive(sd.dh(rows, bodies=rod, gravity=[0, "g", 0], base=flip))
    planar = sd.derive(sd.planar(2))
    assert set(arm.param_names) == set(planar.param_names)
    rng = np.random.default_rng(14)
    p = {k: rng.uniform(0.5, 2) for k in planar.param_names}
    q, v, a = (rng.uniform(-2, 2, 2) for _ in range(3))
    # Upside down, gravity +g along the world's y is -g along the base's y: the planar arm.
    np.testing.assert_allclose(arm.inverse_dynamics(q, v, a, p), planar.inverse_dynamics(q, v, a, p), rtol=1e-12)
