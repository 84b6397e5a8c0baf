"""The arms of example-robot-data, from their URDFs, against Pinocchio.

Pinocchio parses each URDF itself and locks every joint off the root–tip path with
buildReducedModel (tests/pin_oracle.py), independently of serialdyn's parser. Compared at
random states, to 1e-10 relative: I, τ, ∂V/∂θ, h - ½γ, C, T, V (up to a constant), forward
dynamics and the friction imported from <dynamics>.
"""

import importlib.metadata

import numpy as np
import pytest

import serialdyn as sd
from pin_oracle import Oracle

ROBOTS_DIR = importlib.metadata.distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots")

# (URDF, tip link, whether serialdyn finds that tip by itself)
SERIAL_ARMS = [
    ("panda_description/urdf/panda.urdf", "panda_hand", False),   # the fingers locked
    ("ur_description/urdf/ur3_robot.urdf", "wrist_3_link", True),
    ("ur_description/urdf/ur3_joint_limited_robot.urdf", "wrist_3_link", True),
    ("ur_description/urdf/ur3_gripper.urdf", "wrist_3_link", True),
    ("ur_description/urdf/ur5_robot.urdf", "wrist_3_link", True),
    ("ur_description/urdf/ur5_joint_limited_robot.urdf", "wrist_3_link", True),
    ("ur_description/urdf/ur5_gripper.urdf", "wrist_3_link", True),
    ("ur_description/urdf/ur10_robot.urdf", "wrist_3_link", True),
    ("ur_description/urdf/ur10_joint_limited_robot.urdf", "wrist_3_link", True),
    ("kinova_description/robots/kinova.urdf", "j2s6s200_link_6", True),   # continuous joints
    ("xarm_description/urdf/xarm7.urdf", "link7", True),                    # damping and friction
    ("z1_description/urdf/z1.urdf", "gripperMover", True),
    ("so_arm_description/urdf/so100.urdf", "jaw", True),
    ("so_arm_description/urdf/so101.urdf", "moving_jaw_so101_v1_link", True),
    ("double_pendulum_description/urdf/double_pendulum.urdf", "link2", True),
    ("double_pendulum_description/urdf/double_pendulum_continuous.urdf", "link2", True),
    ("double_pendulum_description/urdf/double_pendulum_simple.urdf", "link2", True),
    ("asr_twodof_description/urdf/TwoDofs.urdf", "Link2", True),
    ("finger_edu_description/robots/finger_edu.urdf", "finger_lower_link", True),
    ("talos_data/robots/talos_left_arm.urdf", "gripper_left_motor_double_link", True),   # fixed mimic joints
    ("borinot_description/urdf/borinot_flying_arm_2.urdf", "flying_arm_2__link2", True),
    ("hextilt_description/urdf/hextilt_flying_arm_5.urdf", "flying_arm_5__link_5", True),
]
# Arms on branched robots: everything else (legs, head, the other arm, wheels) locked and lumped.
ARMS_ON_ROBOTS = [
    ("baxter_description/urdf/baxter.urdf", "left_gripper"),
    ("b1_description/urdf/b1-z1.urdf", "gripperMover"),
    ("anymal_b_simple_description/robots/anymal-kinova.urdf", "j2s6s200_link_6"),
    ("talos_data/robots/talos_full_v2.urdf", "gripper_left_base_link"),
    ("tiago_description/robots/tiago.urdf", "arm_7_link"),                  # prismatic torso
    ("pr2_description/urdf/pr2.urdf", "l_wrist_roll_link"),
    ("allegro_hand_description/urdf/allegro_left_hand.urdf", "link_3.0"),
]
CASES = [(path, tip, default) for path, tip, default in SERIAL_ARMS] + [(p, t, False) for p, t in ARMS_ON_ROBOTS]
STATES = 3


@pytest.fixture(scope="module", params=CASES, ids=[f"{p.split('/')[-1]}:{t}" for p, t, _ in CASES])
def robot(request):
    path, tip, default = request.param
    chain = sd.from_urdf(ROBOTS_DIR / path, tip=None if default else tip)
    return sd.derive(chain), Oracle.from_urdf(ROBOTS_DIR / path, tip)


@pytest.fixture(scope="module")
def states(robot):
    eom, _ = robot
    rng = np.random.default_rng(eom.n)
    return [tuple(rng.uniform(-s, s, eom.n) for s in (np.pi, 2.0, 3.0, 5.0)) for _ in range(STATES)]


def close(ours, theirs, rtol=1e-10):
    ours, theirs = np.asarray(ours), np.asarray(theirs)
    assert ours.shape == theirs.shape
    assert np.max(np.abs(ours - theirs)) <= rtol * np.max(np.abs(theirs))


def test_same_joints_in_the_same_order(robot):
    eom, oracle = robot
    assert [j.name for j in eom.chain.joints] == oracle.joint_names


def test_mass_matrix(robot, states):
    eom, oracle = robot
    for theta, *_ in states:
        close(eom.mass_matrix(theta), oracle.mass_matrix(theta))


def test_inverse_dynamics_with_friction(robot, states):
    eom, oracle = robot
    for theta, dtheta, ddtheta, _ in states:
        close(eom.inverse_dynamics(theta, dtheta, ddtheta), oracle.inverse_dynamics(theta, dtheta, ddtheta))
        close(eom.evaluate("friction", dtheta=dtheta), oracle.friction(dtheta))


def test_gravity_coriolis_and_coriolis_matrix(robot, states):
    eom, oracle = robot
    for theta, dtheta, *_ in states:
        close(eom.evaluate("gravity", theta=theta), oracle.gravity(theta))
        close(eom.evaluate("coriolis", theta=theta, dtheta=dtheta), oracle.coriolis(theta, dtheta))
        close(eom.evaluate("C", theta=theta, dtheta=dtheta), oracle.C(theta, dtheta))


def test_forward_dynamics(robot, states):
    eom, oracle = robot
    for theta, dtheta, _, tau in states:
        close(eom.forward_dynamics(theta, dtheta, tau), oracle.forward_dynamics(theta, dtheta, tau))


def test_kinetic_energy_and_potential_energy_up_to_a_constant(robot, states):
    eom, oracle = robot
    offsets, scale = [], 0.0
    for theta, dtheta, *_ in states:
        close(eom.evaluate("T", theta=theta, dtheta=dtheta), oracle.kinetic_energy(theta, dtheta))
        V = oracle.potential_energy(theta)
        offsets.append(eom.evaluate("V", theta=theta) - V)
        scale = max(scale, abs(V))
    assert np.ptp(offsets) <= 1e-10 * scale


def test_the_chain_built_from_our_numbers_is_the_urdf_s_robot():
    """Pinocchio built joint by joint from serialdyn's Panda chain = Pinocchio's own Panda."""
    path = ROBOTS_DIR / "panda_description/urdf/panda.urdf"
    ours = Oracle.from_chain(sd.from_urdf(path, tip="panda_hand"))
    theirs = Oracle.from_urdf(path, "panda_hand")
    rng = np.random.default_rng(1)
    theta, dtheta, ddtheta = (rng.uniform(-2, 2, 7) for _ in range(3))
    close(ours.mass_matrix(theta), theirs.mass_matrix(theta))
    close(ours.inverse_dynamics(theta, dtheta, ddtheta), theirs.inverse_dynamics(theta, dtheta, ddtheta))


def test_the_empty_ur3_file_is_an_error():
    with pytest.raises(sd.SerialdynError, match="no <link>"):
        sd.from_urdf(ROBOTS_DIR / "ur_description/urdf/ur3.urdf")


def test_panda_without_a_tip_lists_the_candidate_tips():
    with pytest.raises(sd.SerialdynError, match=r"\['panda_leftfinger', 'panda_rightfinger'\]"):
        sd.from_urdf(ROBOTS_DIR / "panda_description/urdf/panda.urdf")


def test_panda_to_a_finger_is_refused_because_the_other_finger_mimics_it():
    with pytest.raises(sd.SerialdynError, match="panda_finger_joint2.*mimics 'panda_finger_joint1'"):
        sd.from_urdf(ROBOTS_DIR / "panda_description/urdf/panda.urdf", tip="panda_leftfinger")
