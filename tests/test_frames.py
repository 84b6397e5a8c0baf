"""Frames and task space against Pinocchio, finite differences and the planar 3R by hand.

Pinocchio parses each URDF itself (tests/pin_oracle.py). Its Jacobians have rows [v; ω];
serialdyn follows the seed's twists, [ω; v].
"""

import numpy as np
import pinocchio as pin
import pytest

import serialdyn as sd
from pin_oracle import EXAMPLE_ROBOTS, Oracle

HERE = __import__("pathlib").Path(__file__).parent
ROBOTS = [
    ("panda_description/urdf/panda.urdf", "panda_hand", ["panda_link3", "panda_link7", "panda_hand", "panda_leftfinger", "tool"]),
    ("ur_description/urdf/ur5_robot.urdf", "wrist_3_link", ["shoulder_link", "wrist_3_link", "ee_link"]),
    ("kinova_description/robots/kinova.urdf", "j2s6s200_link_6", ["j2s6s200_link_6"]),   # continuous joints
    ("baxter_description/urdf/baxter.urdf", "left_gripper", ["left_gripper", "left_lower_elbow"]),
]
SWAP = [3, 4, 5, 0, 1, 2]   # [v; ω] <-> [ω; v]


@pytest.fixture(scope="module", params=ROBOTS, ids=[r[1] for r in ROBOTS])
def robot(request):
    path, tip, frames = request.param
    eom = sd.derive(sd.from_urdf(EXAMPLE_ROBOTS / path, tip=tip, friction=False))
    return eom, Oracle.from_urdf(EXAMPLE_ROBOTS / path, tip, friction=False), frames, tip


def pin_frame(oracle, name):
    """Pinocchio's frame of a link (its BODY frame, where a joint frame shares the name)."""
    model = oracle.model
    ids = [k for k, f in enumerate(model.frames) if f.name == name]
    bodies = [k for k in ids if model.frames[k].type == pin.FrameType.BODY]
    return (bodies or ids)[0]


def test_frames_name_every_link_and_the_tool(robot):
    eom, _, frames, _ = robot
    assert set(frames) <= set(eom.frames)
    assert eom.frames[0] == eom.chain.frames[0].name and "tool" in eom.frames


def test_poses_jacobians_and_accelerations_agree_with_pinocchio(robot):
    eom, oracle, frames, tip = robot
    model, data = oracle.model, oracle.data
    rng = np.random.default_rng(7)
    for _ in range(2):
        theta, dtheta = rng.uniform(-np.pi, np.pi, eom.n), rng.uniform(-2, 2, eom.n)
        q = oracle.q(theta)
        pin.forwardKinematics(model, data, q, dtheta, np.zeros(eom.n))
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobians(model, data, q)
        for name in frames:
            fid = pin_frame(oracle, tip if name == "tool" else name)   # the tool is the tip link
            # 1e-10: serialdyn reads pi/2 written to 11 digits as pi/2 (URDF snap), Pinocchio does not.
            np.testing.assert_allclose(eom.frame_pose(name, theta), data.oMf[fid].homogeneous, atol=1e-10)
            for reference, pin_reference in (("world", pin.LOCAL_WORLD_ALIGNED), ("local", pin.LOCAL)):
                J = pin.getFrameJacobian(model, data, fid, pin_reference)[SWAP]
                np.testing.assert_allclose(eom.frame_jacobian(name, theta, reference), J, atol=1e-10)
                a = pin.getFrameClassicalAcceleration(model, data, fid, pin_reference)
                np.testing.assert_allclose(eom.frame_jacobian_dot_dtheta(name, theta, dtheta, reference),
                                           np.concatenate([a.angular, a.linear]), atol=1e-10)


def test_jacobian_dot_dtheta_is_the_derivative_of_j_along_the_motion(robot):
    eom = robot[0]
    rng = np.random.default_rng(3)
    theta, dtheta = rng.uniform(-np.pi, np.pi, eom.n), rng.uniform(-2, 2, eom.n)
    step = 1e-6   # central differences: error ~ step² |J'''| ~ 1e-12, round-off ~ 1e-16 / step ~ 1e-10
    J = [eom.frame_jacobian("tool", theta + s * step * dtheta) for s in (1, -1)]
    np.testing.assert_allclose(eom.frame_jacobian_dot_dtheta("tool", theta, dtheta),
                               (J[0] - J[1]) @ dtheta / (2 * step), atol=1e-7)


def test_operational_space_inertia_and_wrenches_agree_with_pinocchio(robot):
    eom, oracle, _, tip = robot
    model, data = oracle.model, oracle.data
    rng = np.random.default_rng(11)
    theta, dtheta, ddtheta = (rng.uniform(-1, 1, eom.n) for _ in range(3))
    q, fid = oracle.q(theta), pin_frame(oracle, tip)
    J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[SWAP]
    I = oracle.mass_matrix(theta)
    rows = list(range(min(6, eom.n)))
    want = np.linalg.inv(J[rows] @ np.linalg.solve(I, J[rows].T))
    np.testing.assert_allclose(eom.operational_space_inertia("tool", theta, rows=rows), want, rtol=1e-9,
                               atol=1e-9 * np.abs(want).max())
    # A wrench [n; f] on the robot at the tool, on the world's axes, as Pinocchio's fext on the joint.
    wrench = rng.uniform(-5, 5, 6)
    pin.framesForwardKinematics(model, data, q)
    R = data.oMf[fid].rotation
    local = pin.Force(R.T @ wrench[3:], R.T @ wrench[:3])
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    fext[model.frames[fid].parentJoint] = model.frames[fid].placement.act(local)
    np.testing.assert_allclose(eom.inverse_dynamics(theta, dtheta, ddtheta, wrenches={"tool": wrench}),
                               pin.rnea(model, data, q, dtheta, ddtheta, fext), rtol=1e-10, atol=1e-9)


def test_the_planar_3r_jacobian_by_hand():
    """The seed's 3R, tool at the end of link 3: p = Σ a_i (c_1..i, s_1..i), ω_z = Σ θ̇_i."""
    a = np.array([1.0, 0.8, 0.5])
    eom = sd.derive(sd.planar(lengths=a.tolist(), masses=[3, 2, 1], inertias=[0.3, 0.2, 0.1]))
    theta, dtheta = np.array([0.3, -0.7, 1.1]), np.array([0.4, -1.2, 0.9])
    angles, rates = np.cumsum(theta), np.cumsum(dtheta)
    J = np.zeros((6, 3))
    J[2] = 1
    for j in range(3):
        J[3, j] = -np.sum(a[j:] * np.sin(angles[j:]))
        J[4, j] = np.sum(a[j:] * np.cos(angles[j:]))
    np.testing.assert_allclose(eom.frame_jacobian("tool", theta), J, atol=1e-14)
    np.testing.assert_allclose(eom.frame_pose("tool", theta)[:2, 3], [a @ np.cos(angles), a @ np.sin(angles)], atol=1e-14)
    # ẍ at θ̈ = 0: the centripetal acceleration of each link's end, -a_i ω_i² (c, s) summed.
    bias = [-np.sum(a * rates ** 2 * np.cos(angles)), -np.sum(a * rates ** 2 * np.sin(angles))]
    np.testing.assert_allclose(eom.frame_jacobian_dot_dtheta("tool", theta, dtheta)[3:5], bias, atol=1e-13)
    # Λ over the plane's task (ω_z, v_x, v_y), and Λ ẍ + μ = F reproduces the torques Jᵀ F.
    rows = [2, 3, 4]
    lam = eom.operational_space_inertia("tool", theta, rows=rows)
    np.testing.assert_allclose(lam, np.linalg.inv(J[rows] @ np.linalg.solve(eom.mass_matrix(theta), J[rows].T)))
    ddtheta = np.array([0.5, -0.2, 0.3])
    accel = J[rows] @ ddtheta + eom.frame_jacobian_dot_dtheta("tool", theta, dtheta)[rows]
    force = lam @ accel + eom.operational_space_bias("tool", theta, dtheta, rows=rows)
    np.testing.assert_allclose(J[rows].T @ force, eom.inverse_dynamics(theta, dtheta, ddtheta), atol=1e-10)


def test_symbolic_frames_and_batches():
    eom = sd.derive(sd.planar(3))
    assert eom.jacobian("tool").shape == (6, 3) and eom.pose("link2").shape == (4, 4)
    params = dict(zip(eom.param_names, [1.0, 0.8, 0.5, 3.0, 2.0, 1.0, 0.3, 0.2, 0.1, 9.81]))
    thetas = np.random.default_rng(0).uniform(-1, 1, (4, 3))
    batch = eom.frame_jacobian("tool", thetas, params=params)
    assert batch.shape == (4, 6, 3)
    np.testing.assert_allclose(batch[2], eom.frame_jacobian("tool", thetas[2], params=params))


def test_tool_frames_given_by_the_user():
    chain = sd.planar(lengths=[1, 1], masses=[1, 1], inertias=[0.1, 0.1])
    shifted = chain.with_frame("tcp", "tool", [[1, 0, 0, 0.2], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    eom = sd.derive(shifted)
    np.testing.assert_allclose(eom.frame_pose("tcp", [0, 0])[:3, 3], [2.2, 0, 0])


@pytest.mark.parametrize("call, message", [
    (lambda e: e.jacobian("nope"), r"frame: 'nope' is not a frame of 'planar2r'; expected one of \['base'"),
    (lambda e: e.jacobian("tool", reference="body"), r"reference: 'body' is unknown; expected one of \('world', 'local'\)"),
    (lambda e: e.operational_space_inertia("tool", [0.1, 0.2]), r"J has lost rank"),
    (lambda e: e.operational_space_inertia("tool", [0.1, 0.2], rows=[7]), r"rows: \[7\]; expected distinct row indices"),
    (lambda e: e.operational_space_inertia("tool", [0.1, 0.2], rows=[3, 4], damping=-1), r"damping: -1; expected"),
    (lambda e: e.chain.with_frame("x", "tool", np.diag([2.0, 1, 1, 1])), r"transform: rotation .* is not orthonormal"),
    (lambda e: e.inverse_dynamics([0, 0], [0, 0], [0, 0], wrenches=[1]), r"wrenches: \[1\] is not a dict"),
    (lambda e: e.wrench_torques("tool", np.zeros((3, 2)), np.ones((4, 6))),
     r"wrench: 4 states where theta has 3; expected 3 \(or one wrench\)"),
    (lambda e: e.inverse_dynamics(np.zeros((3, 2)), [0, 0], [0, 0], wrenches={"tool": np.ones((2, 6))}),
     r"wrench: 2 states where theta has 3"),
    (lambda e: e.operational_space_inertia("tool", [0.1, 0.2], rows=np.array([3.0, 4.0])),
     r"rows: array\(\[3., 4.\]\); expected distinct row indices"),
    (lambda e: e.operational_space_inertia("tool", [0.1, 0.2], rows=[True, 4]), r"rows: \[True, 4\]; expected"),
    (lambda e: e.operational_space_inertia("tool", [0.1, 0.2], rows=[3, 4], damping=np.float64("nan")),
     r"damping: nan; expected a number from 0 to 1e\+50"),
])
def test_bad_frame_input_is_an_error(call, message):
    eom = sd.derive(sd.planar(lengths=[1, 1], masses=[1, 1], inertias=[0.1, 0.1]))
    with pytest.raises(sd.SerialdynError, match=message):
        call(eom)


def test_numpy_numbers_are_numbers_for_damping_and_rows_and_one_wrench_serves_every_state():
    eom = sd.derive(sd.planar(lengths=[1, 1], masses=[1, 1], inertias=[0.1, 0.1]))
    theta = [0.1, 0.2]
    damped = eom.operational_space_inertia("tool", theta, rows=[3, 4], damping=0.25)
    for damping in (np.float32(0.25), np.float64(0.25)):
        np.testing.assert_allclose(eom.operational_space_inertia("tool", theta, rows=[3, 4], damping=damping),
                                   damped, rtol=1e-6)
    for rows in (np.array([3, 4]), [np.int64(3), 4], range(3, 5)):
        np.testing.assert_array_equal(eom.operational_space_inertia("tool", theta, rows=rows, damping=0.25), damped)
    thetas, wrench = np.array([theta, theta]), np.arange(6.0)
    np.testing.assert_array_equal(eom.wrench_torques("tool", thetas, wrench),
                                  [eom.wrench_torques("tool", theta, wrench)] * 2)


def test_a_payload_at_the_tool_is_a_point_mass_there():
    """A point mass m_p at the planar 2R's tool: τ grows by J_vᵀ m_p (J_v θ̈ + J̇_v θ̇ - g)."""
    chain = sd.planar(lengths=[1, 0.7], masses=[2, 1], inertias=[0.2, 0.1])
    loaded = chain.with_payload("tool", sd.Body("mp", [0, 0, 0], [0, 0, 0, 0, 0, 0]))
    assert loaded.param_names == ("mp",)
    eom, heavy = sd.derive(chain), sd.derive(loaded)
    theta, dtheta, ddtheta = np.array([0.4, -0.3]), np.array([1.0, 0.5]), np.array([0.2, -0.6])
    Jv = eom.frame_jacobian("tool", theta)[3:5]
    accel = Jv @ ddtheta + eom.frame_jacobian_dot_dtheta("tool", theta, dtheta)[3:5]
    extra = Jv.T @ (1.5 * (accel - [0, -9.81]))
    np.testing.assert_allclose(heavy.inverse_dynamics(theta, dtheta, ddtheta, params=[1.5]),
                               eom.inverse_dynamics(theta, dtheta, ddtheta) + extra, rtol=1e-12)
    # Carried as a wrench instead: the same torques.
    wrench = np.concatenate([[0, 0, 0], -1.5 * (np.append(accel, 0) - [0, -9.81, 0])])
    np.testing.assert_allclose(eom.inverse_dynamics(theta, dtheta, ddtheta, wrenches={"tool": wrench}),
                               eom.inverse_dynamics(theta, dtheta, ddtheta) + extra, rtol=1e-12)


def test_a_payload_agrees_with_pinocchio_s_appended_body():
    path, tip = EXAMPLE_ROBOTS / ROBOTS[0][0], ROBOTS[0][1]
    payload = sd.Body(0.8, [0.01, -0.02, 0.1], [[0.004, 0.0003, 0], [0.0003, 0.003, 0.0002], [0, 0.0002, 0.002]])
    eom = sd.derive(sd.from_urdf(path, tip=tip, friction=False).with_payload("tool", payload))
    oracle = Oracle.from_urdf(path, tip, friction=False)
    frame = oracle.model.frames[pin_frame(oracle, tip)]
    inertia = pin.Inertia(0.8, np.array([0.01, -0.02, 0.1]), np.array(payload.inertia))
    oracle.model.appendBodyToJoint(frame.parentJoint, inertia, frame.placement)
    oracle.data = oracle.model.createData()
    rng = np.random.default_rng(5)
    theta, dtheta, ddtheta = (rng.uniform(-1, 1, 7) for _ in range(3))
    np.testing.assert_allclose(eom.inverse_dynamics(theta, dtheta, ddtheta),
                               oracle.inverse_dynamics(theta, dtheta, ddtheta), rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(eom.mass_matrix(theta), oracle.mass_matrix(theta), atol=1e-12)


def test_the_generated_c_of_frames_equals_the_python(tmp_path):
    import ctypes

    from cbuild import compile_c

    path, tip = EXAMPLE_ROBOTS / ROBOTS[0][0], ROBOTS[0][1]
    eom = sd.derive(sd.from_urdf(path, tip=tip))
    frames = ["panda_hand", "panda_link4", "tool"]
    sources = sd.generate_c(eom, tmp_path, "panda", functions=["gravity"], frames=frames)
    header = open(sources[0]).read()
    assert all(f"int panda_{kind}_{f}(" in header for kind in ("pose", "jacobian", "jacobian_dot_dtheta", "pose_jacobian")
               for f in frames)
    dll = ctypes.CDLL(str(compile_c(sources[1:], tmp_path / "panda.so", ["-O1", "-fPIC", "-shared"])))
    pointer = ctypes.POINTER(ctypes.c_double)
    rng = np.random.default_rng(2)
    for _ in range(3):
        theta, dtheta = rng.uniform(-2, 2, 7), rng.uniform(-2, 2, 7)
        for frame in frames:
            for kind, args, want in (("pose", [theta], eom.frame_pose(frame, theta)),
                                     ("jacobian", [theta], eom.frame_jacobian(frame, theta)),
                                     ("jacobian_dot_dtheta", [theta, dtheta],
                                      eom.frame_jacobian_dot_dtheta(frame, theta, dtheta))):
                out = np.zeros(want.size)
                status = getattr(dll, f"panda_{kind}_{frame}")(*(a.ctypes.data_as(pointer) for a in args), None,
                                                             out.ctypes.data_as(pointer))
                assert status == 0
                got = out if want.ndim == 1 else out.reshape(want.shape[::-1]).T    # column-major
                np.testing.assert_allclose(got, want, atol=1e-12)
            T, J = np.zeros(16), np.zeros(42)
            assert dll[f"panda_pose_jacobian_{frame}"](theta.ctypes.data_as(pointer), None, T.ctypes.data_as(pointer),
                                                       J.ctypes.data_as(pointer)) == 0
            np.testing.assert_allclose(T.reshape(4, 4).T, eom.frame_pose(frame, theta), atol=1e-12)
            np.testing.assert_allclose(J.reshape(7, 6).T, eom.frame_jacobian(frame, theta), atol=1e-12)


def test_frame_names_become_c_identifiers_that_cannot_clash(tmp_path):
    chain = sd.planar(lengths=[1, 1], masses=[1, 1], inertias=[0.1, 0.1]).with_frame("a b", "tool")
    chain = chain.with_frame("a_b", "tool")
    paths = sd.generate_c(sd.derive(chain), tmp_path, "arm", functions=["gravity"], frames=["a b", "a_b"])
    header = open(paths[0]).read()
    assert "int arm_pose_a_b(" in header and "int arm_pose_a_b_2(" in header
    with pytest.raises(sd.SerialdynError, match=r"frames: 'nope' is not a frame|frame: 'nope'"):
        sd.generate_c(sd.derive(chain), tmp_path, "arm", frames=["nope"])


def test_the_operational_space_example_tracks_its_circle(tmp_path):
    import re
    import subprocess
    import sys

    example = HERE.parent / "examples" / "panda_osc"
    result = subprocess.run(["make", "-C", str(example), f"BUILD={tmp_path}", f"PYTHON={sys.executable}",
                             f"SERIALDYN={sys.executable} -m serialdyn.cli", "run"],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    errors = [float(x) for x in re.findall(r"^ +[\d.]+ +([\d.e+-]+)$", result.stdout, re.M)]
    assert errors[0] > 0.05 and len(errors) == 11 and max(errors[2:]) < 1e-4


def test_compiled_frames_equal_the_python_for_one_state_and_batches(tmp_path):
    import pickle

    eom = sd.derive(sd.planar(3))
    params = dict(zip(eom.param_names, [1.0, 0.8, 0.5, 3.0, 2.0, 1.0, 0.3, 0.2, 0.1, 9.81]))
    fast = eom.compile(cache=tmp_path, frames=["tool", "link2"])
    rng = np.random.default_rng(4)
    thetas, dthetas = rng.uniform(-2, 2, (5, 3)), rng.uniform(-2, 2, (5, 3))
    for frame in ("tool", "link2"):
        np.testing.assert_allclose(fast.frame_pose(frame, thetas[0], params), eom.frame_pose(frame, thetas[0], params=params),
                                   atol=1e-14)
        for reference in ("world", "local"):
            for state in (thetas, thetas[2]):
                np.testing.assert_allclose(fast.frame_jacobian(frame, state, reference, params),
                                           eom.frame_jacobian(frame, state, reference, params=params), atol=1e-14)
            np.testing.assert_allclose(fast.frame_jacobian_dot_dtheta(frame, thetas, dthetas, reference, params=params),
                                       eom.frame_jacobian_dot_dtheta(frame, thetas, dthetas, reference, params=params),
                                       atol=1e-13)
            np.testing.assert_allclose(fast.frame_jacobian_dot_dtheta(frame, thetas[1], dthetas[1], reference, params),
                                       eom.frame_jacobian_dot_dtheta(frame, thetas[1], dthetas[1], reference, params),
                                       atol=1e-13)
        vector = np.array([params[name] for name in eom.param_names])   # taken as given, by the caller
        for method, inputs in (("frame_pose", (thetas,)), ("frame_jacobian", (thetas,)),
                               ("frame_jacobian_dot_dtheta", (thetas, dthetas))):
            batch = getattr(fast, method)(frame, *inputs, params=vector)
            assert batch.flags.c_contiguous and np.array_equal(batch, getattr(fast, method)(frame, *inputs, params=params))
            assert np.array_equal(getattr(fast, method)(frame, *(x[3] for x in inputs), params=vector), batch[3])
    again = pickle.loads(pickle.dumps(fast))
    np.testing.assert_allclose(again.frame_jacobian("tool", thetas[1], params=params),
                               fast.frame_jacobian("tool", thetas[1], params=params))
    with pytest.raises(sd.SerialdynError, match=r"frame: 'link1' was not compiled; expected one of \['tool', 'link2'\]"):
        fast.frame_pose("link1", thetas[0], params)
    with pytest.raises(sd.SerialdynError, match=r"theta: shape \(2,\); expected \(3,\)"):
        fast.frame_jacobian("tool", [0.0, 0.0], params=params)
    with pytest.raises(sd.SerialdynError, match=r"reference: \{'a1'.* is unknown; expected one of \('world', 'local'\) \(params come after it"):
        fast.frame_jacobian("tool", thetas[0], params)


def test_the_compiled_jacobian_of_one_joint_is_6_by_1(tmp_path):
    """As eom's, and not the (6,) of J̇θ̇: J of a 1R arm's tip is [0, 0, 1, -a s1, a c1, 0]ᵀ."""
    eom = sd.derive(sd.planar(lengths=[0.7], masses=[1.0], inertias=[0.1]))
    fast = eom.compile(cache=tmp_path, frames=["tool"])
    column = [0, 0, 1, -0.7 * np.sin(0.3), 0.7 * np.cos(0.3), 0]
    np.testing.assert_allclose(fast.frame_jacobian("tool", [0.3]), np.reshape(column, (6, 1)), atol=1e-15)
    np.testing.assert_allclose(fast.frame_jacobian("tool", [[0.3], [0.3]]), [np.reshape(column, (6, 1))] * 2,
                               atol=1e-15)
    assert fast.frame_jacobian_dot_dtheta("tool", [0.3], [1.0]).shape == (6,)


def test_the_seed_3r_jacobian_entries_check_against_the_book_s_closed_forms():
    """sd.check reads a frame's entries: v_x = -(a1 s1 + a2 s12 + a3 s123) θ̇..., ω_z = 1."""
    eom = sd.derive(sd.planar(3))
    report = sd.check(eom, {
        "J(tool)[4,1]": "-a1 s1 - a2 s12 - a3 s123", "J(tool)[4,2]": "-a2 s12 - a3 s123", "J(tool)[4,3]": "-a3 s123",
        "J(tool)[5,1]": "a1 c1 + a2 c12 + a3 c123", "J(tool)[5,3]": "a3 c123", "J( tool )[3,2]": "1",   # spaces inside the parentheses are no part of the name
        "J(tool, local)[4,3]": "0", "J(tool, local)[5,3]": "a3",
        "pose(tool)[1,4]": "a1 c1 + a2 c12 + a3 c123", "pose(tool)[1,1]": "c123",
        "Jdot(tool)[4]": "-a1 c1 dtheta1^2 - a2 c12 (dtheta1 + dtheta2)^2 - a3 c123 (dtheta1 + dtheta2 + dtheta3)^2",
        "J(tool)[5,2]": "a2 c2 + a3 c123",     # wrong: c12, not c2
    })
    assert report.wrong == ["J(tool)[5,2]"], report.wrong
    from serialdyn.notation.entries import entry_names
    assert entry_names(eom, "Jdot(tool)")[:2] == ["Jdot(tool)[1]", "Jdot(tool)[2]"]
    assert len(entry_names(eom, "J(tool, local)")) == 18
    assert "a_{3}" in eom.latex("J(tool)[4,3]")
    with pytest.raises(sd.SerialdynError, match=r"not an entry of J\(tool\), which is 6x3"):
        sd.check(eom, {"J(tool)[7,1]": "0"})
    with pytest.raises(sd.SerialdynError, match=r"frame: 'hand' is not a frame"):
        sd.check(eom, {"J(hand)[1,1]": "0"})


def test_jacobians_of_prismatic_and_unaligned_joints_are_the_rates_of_the_pose():
    """[ω; v] from central differences of T_0f along θ̇ (Ṙ Rᵀ = [ω]×, v = ṗ), on a chain of
    revolute and prismatic joints about random axes; a middle link's columns beyond it are 0."""
    from random_chains import random_chain

    rng = np.random.default_rng(9)
    eom = sd.derive(random_chain(5, rng, prismatic=0.5))
    assert [j.kind[0] for j in eom.chain.joints] == list("rpprr")
    theta, dtheta = rng.uniform(-np.pi, np.pi, eom.n), rng.uniform(-2, 2, eom.n)
    step = 1e-6
    for frame in ("link3", "tool"):
        T = eom.frame_pose(frame, theta)
        rate = (eom.frame_pose(frame, theta + step * dtheta) - eom.frame_pose(frame, theta - step * dtheta)) / (2 * step)
        spin = rate[:3, :3] @ T[:3, :3].T
        twist = np.concatenate([[spin[2, 1], spin[0, 2], spin[1, 0]], rate[:3, 3]])
        J = eom.frame_jacobian(frame, theta)
        np.testing.assert_allclose(J @ dtheta, twist, atol=1e-8)
        R = np.kron(np.eye(2), T[:3, :3])
        np.testing.assert_allclose(eom.frame_jacobian(frame, theta, "local"), R.T @ J, atol=1e-12)
        Js = [eom.frame_jacobian(frame, theta + s * step * dtheta) for s in (1, -1)]
        np.testing.assert_allclose(eom.frame_jacobian_dot_dtheta(frame, theta, dtheta),
                                   (Js[0] - Js[1]) @ dtheta / (2 * step), atol=1e-7)
    assert not eom.frame_jacobian("link3", theta)[:, 3:].any()
