"""The arms of example-robot-data, from their URDFs, against Pinocchio.

Pinocchio parses each URDF itself and locks every joint off the root–tip path with
buildReducedModel (tests/pin_oracle.py), independently of serialdyn's parser. Compared at
random states, to 1e-10 relative: I, τ, ∂V/∂θ, h - ½γ, C, T, V (up to a constant), forward
dynamics and the friction imported from <dynamics>.
"""

import re
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import serialdyn as sd
from pin_oracle import EXAMPLE_ROBOTS, Oracle, assert_agrees, random_states, relative_error

# (URDF, tip link, whether serialdyn finds that tip by itself)
SERIAL_ARMS = [
    ("panda_description/urdf/panda.urdf", "panda_hand", True),    # the fingers locked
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
CASES = SERIAL_ARMS + [(path, tip, False) for path, tip in ARMS_ON_ROBOTS]
# Unmodified copies from other packages (tests/urdf/PROVENANCE): (path, tip or None for the
# default, the links whose body breaks the triangle inequality and so warns).
FIXTURES = Path(__file__).parent / "urdf"
OTHER_PACKAGES = [
    ("pybullet_data/xarm/xarm6_robot.urdf", None, {"link2", "link3"}),
    ("pybullet_data/TwoJointRobot_w_fixedJoints.urdf", None, {"link_01_cyl", "link_21_cyl"}),
    ("pybullet_data/kuka_iiwa/model.urdf", None, set()),
    ("pybullet_data/franka_panda/panda.urdf", None, set()),               # the fingers a mimic pair
    ("airo_models/arms/ur3e/ur3e.urdf", None, set()),                     # undeclared drake: prefixes
    ("airo_models/arms/ur5e/ur5e.urdf", None, set()),
    ("stretch_urdf/RE1V0/stretch_description_RE1V0_tool_stretch_gripper.urdf", "link_gripper_finger_left", set()),
    ("stretch_urdf/RE2V0/stretch_description_RE2V0_tool_stretch_dex_wrist.urdf", "link_gripper_finger_left",
     {"link_wrist_roll"}),                                                   # prismatic lift and telescoping arm
    ("stretch_urdf/RE2V0/stretch_description_RE2V0_tool_stretch_dex_wrist.urdf", "link_head_tilt", set()),
]


@pytest.fixture(params=CASES, ids=[f"{p.split('/')[-1]}:{t}" for p, t, _ in CASES])
def robot(request):
    path, tip, default = request.param
    chain = sd.from_urdf(EXAMPLE_ROBOTS / path, tip=None if default else tip)
    return sd.derive(chain), Oracle.from_urdf(EXAMPLE_ROBOTS / path, tip)


def test_against_pinocchio(robot):
    eom, oracle = robot
    assert_agrees(eom, oracle, random_states(np.random.default_rng(eom.n), eom.n))


def test_the_chain_built_from_our_numbers_is_the_urdf_s_robot():
    """Pinocchio built joint by joint from serialdyn's Panda chain = Pinocchio's own Panda."""
    path = EXAMPLE_ROBOTS / "panda_description/urdf/panda.urdf"
    ours = Oracle.from_chain(sd.from_urdf(path, tip="panda_hand"))
    theirs = Oracle.from_urdf(path, "panda_hand")
    rng = np.random.default_rng(1)
    theta, dtheta, ddtheta = (rng.uniform(-2, 2, 7) for _ in range(3))
    assert relative_error(ours.mass_matrix(theta), theirs.mass_matrix(theta)) < 1e-12
    assert relative_error(ours.inverse_dynamics(theta, dtheta, ddtheta),
                          theirs.inverse_dynamics(theta, dtheta, ddtheta)) < 1e-12


def test_the_empty_ur3_file_is_an_error():
    with pytest.raises(sd.SerialdynError, match="no <link>"):
        sd.from_urdf(EXAMPLE_ROBOTS / "ur_description/urdf/ur3.urdf")


def test_panda_without_a_tip_is_the_arm_up_to_the_hand():
    """The fingers (a mimic pair) cannot be a tip, so the one chain that loads is the arm,
    the hand fixed beyond panda_link7 lumped into its body: the same chain as tip="panda_hand"."""
    path = EXAMPLE_ROBOTS / "panda_description/urdf/panda.urdf"
    default, hand = sd.from_urdf(path), sd.from_urdf(path, tip="panda_hand")
    assert default.link_names == hand.link_names == tuple(f"panda_link{i}" for i in range(1, 8))
    assert ca.is_equal(ca.vertcat(*(b.inertia.reshape((9, 1)) for b in default.bodies)),
                       ca.vertcat(*(b.inertia.reshape((9, 1)) for b in hand.bodies)))


@pytest.mark.parametrize("path", [p for p, _ in ARMS_ON_ROBOTS])
def test_without_a_tip_the_message_lists_only_tips_that_load(path):
    with pytest.raises(sd.SerialdynError, match="several links") as error:
        sd.from_urdf(EXAMPLE_ROBOTS / path)
    listed = re.findall(r"'([^']+)'", str(error.value).split(";")[0])
    assert len(listed) >= 2
    for tip in listed:
        assert sd.from_urdf(EXAMPLE_ROBOTS / path, tip=tip).n >= 1


def test_panda_to_a_finger_is_refused_because_the_other_finger_mimics_it():
    with pytest.raises(sd.SerialdynError, match="panda_finger_joint2.*mimics 'panda_finger_joint1'"):
        sd.from_urdf(EXAMPLE_ROBOTS / "panda_description/urdf/panda.urdf", tip="panda_leftfinger")


@pytest.mark.parametrize("path, tip, warns", OTHER_PACKAGES, ids=[f"{p.split('/')[-1]}:{t}" for p, t, _ in OTHER_PACKAGES])
def test_urdfs_of_other_packages_load_as_published_and_agree_with_pinocchio(path, tip, warns):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        chain = sd.from_urdf(FIXTURES / path, tip=tip)
    warned = {re.match(r"link '([^']+)'", str(w.message)).group(1) for w in caught
              if issubclass(w.category, sd.PhysicalConsistencyWarning)}
    assert warned == warns
    if warns:
        with pytest.raises(sd.SerialdynError, match="triangle inequality"):
            sd.from_urdf(FIXTURES / path, tip=tip, strict=True)
    eom = sd.derive(chain)
    oracle = Oracle.from_urdf(FIXTURES / path, tip or chain.link_names[-1])
    assert_agrees(eom, oracle, random_states(np.random.default_rng(eom.n), eom.n))


def test_the_airo_files_use_prefixes_a_namespace_aware_parser_refuses():
    """What makes the airo-models files a test: ElementTree stops at their drake: attributes."""
    path = FIXTURES / "airo_models/arms/ur5e/ur5e.urdf"
    assert "drake:acceleration" in path.read_text() and "xmlns:drake" not in path.read_text()
    with pytest.raises(ET.ParseError, match="unbound prefix"):
        ET.parse(path)
