"""URDF import: each odd feature against Pinocchio's own parser, exact constants, snap,
mimic joints, friction and gravity options, and every error."""

import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import serialdyn as sd
from pin_oracle import EXAMPLE_ROBOTS, Oracle, assert_agrees, random_states
from serialdyn.cli import main
from serialdyn.descriptions.symbols import MAGNITUDE
from serialdyn.descriptions.urdf import Inertial, lumped

ODD_ARM = Path(__file__).parent / "urdf" / "odd_arm.urdf"
EXAMPLES = Path(__file__).parent.parent / "examples"
INERTIA = 'ixx="0.1" iyy="0.2" izz="0.15" ixy="0.01" ixz="0" iyz="0.02"'


def inertial(mass=1.0, xyz="0 0 0.1", inertia=INERTIA):
    return f'<inertial><origin xyz="{xyz}"/><mass value="{mass}"/><inertia {inertia}/></inertial>'


def link(name, body=None):
    return f'<link name="{name}">{inertial() if body is None else body}</link>'


def joint(name, parent, child, kind="revolute", xyz="0 0 0.5", rpy="0 0 0", axis="0 1 0", extra=""):
    limit = '<limit lower="-1" upper="1" effort="1" velocity="1"/>' if kind in ("revolute", "prismatic") else ""
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{limit}{extra}</joint>')


def robot(*elements):
    return '<robot name="t">' + "".join(elements) + "</robot>"


def two_link(*extra, ja="", jb="", a=None, b=None):
    """base -ja-> a -jb-> b, both revolute, plus ``extra`` elements."""
    return robot('<link name="base"/>', link("a", a), link("b", b),
                 joint("ja", "base", "a", axis="0 0 1", extra=ja), joint("jb", "a", "b", extra=jb), *extra)


def body_with(**attributes):
    values = {"ixx": "0.1", "iyy": "0.1", "izz": "0.1", "ixy": "0", "ixz": "0", "iyz": "0", **attributes}
    return inertial(inertia=" ".join(f'{k}="{v}"' for k, v in values.items() if v is not None))


@pytest.fixture
def write(tmp_path):
    def write(text, name="robot.urdf"):
        path = tmp_path / name
        path.write_text(text)
        return path
    return write


def rotation(joint):
    return np.array(ca.DM(joint.rotation))


# The odd arm (tests/urdf/odd_arm.urdf) against Pinocchio, ending at links of each kind

@pytest.mark.parametrize("tip", ["l4", "tool", "l3c", "l1b", "finger", "fingertip"])
def test_odd_arm_against_pinocchio(tip):
    eom = sd.derive(sd.from_urdf(ODD_ARM, tip=tip))
    assert_agrees(eom, Oracle.from_urdf(ODD_ARM, tip), random_states(np.random.default_rng(7), eom.n))


def test_odd_arm_joints_axes_and_massless_link():
    chain = sd.from_urdf(ODD_ARM, tip="l4")
    assert chain.kinds == ("revolute", "revolute", "prismatic", "revolute")
    assert chain.link_names == ("l1", "l2", "l3", "l4")
    axes = [np.array(ca.DM(j.axis)).ravel() for j in chain.joints]
    np.testing.assert_array_equal(axes[0], [0, 0, -1])      # "0 0 -3"
    np.testing.assert_allclose(axes[1], np.array([1, 2, -2]) / 3, rtol=1e-15)
    np.testing.assert_array_equal(axes[2], [0, -1, 0])
    assert float(chain.bodies[1].mass) == 0.0                # l2 has no <inertial>
    assert float(chain.bodies[0].mass) == pytest.approx(3.2 + 0.7)   # l1 with l1b merged
    assert float(chain.bodies[3].mass) == pytest.approx(0.8 + 0.25 + 0.1 + 0.05)   # tool and fingers locked


def test_friction_is_imported_from_dynamics_and_can_be_left_out():
    chain = sd.from_urdf(ODD_ARM, tip="l4")
    assert [float(j.viscous) for j in chain.joints] == [0.4, 0.1, 0.0, 0.0]
    assert [float(j.coulomb) for j in chain.joints] == [0.2, 0.0, 0.0, 0.0]
    eom = sd.derive(sd.from_urdf(ODD_ARM, tip="l4", friction=False))
    assert not eom.chain.has_friction
    oracle = Oracle.from_urdf(ODD_ARM, "l4", friction=False)
    assert_agrees(eom, oracle, random_states(np.random.default_rng(8), 4))


def test_gravity_in_the_root_frame_numeric_or_symbolic():
    eom = sd.derive(sd.from_urdf(ODD_ARM, tip="l4", gravity=(1.0, -2.0, 3.0)))
    oracle = Oracle.from_urdf(ODD_ARM, "l4")
    oracle.model.gravity.linear = np.array([1.0, -2.0, 3.0])
    assert_agrees(eom, oracle, random_states(np.random.default_rng(9), 4))
    symbolic = sd.derive(sd.from_urdf(ODD_ARM, tip="l4", gravity=(0, 0, "-g")))
    assert symbolic.param_names == ("g",)
    theta = np.array([0.3, -0.2, 0.1, 0.5])
    np.testing.assert_allclose(symbolic.evaluate("gravity", theta=theta, params={"g": 9.81}),
                               Oracle.from_urdf(ODD_ARM, "l4").gravity(theta), rtol=1e-12)


# Exact constants and snap

def test_right_angles_and_float_noise_become_exact(write):
    text = two_link(jb="").replace('rpy="0 0 0"', 'rpy="1.5707963267948966 0 -1.5707963267948966"', 1)
    text = text.replace('xyz="0 0 0.5"', 'xyz="4.1e-17 0 0.5"', 1)
    chain = sd.from_urdf(write(text))
    R = rotation(chain.joints[0])
    assert set(np.unique(R)) <= {-1.0, 0.0, 1.0}
    np.testing.assert_array_equal(R, [[0, 0, -1], [-1, 0, 0], [0, 1, 0]])
    assert float(chain.joints[0].translation[0]) == 0.0


def test_snap_rounds_near_right_angles_and_near_axes(write):
    rounded = two_link().replace('rpy="0 0 0"', 'rpy="1.5708 0 3.14159"', 1).replace('axis xyz="0 1 0"', 'axis xyz="1e-7 1 0"')
    exact = two_link().replace('rpy="0 0 0"', f'rpy="{np.pi / 2!r} 0 {np.pi!r}"', 1)
    default = sd.from_urdf(write(rounded, "rounded.urdf"))
    snapped = sd.from_urdf(write(rounded, "rounded.urdf"), snap=1e-5)
    twin = sd.from_urdf(write(exact, "exact.urdf"))
    assert np.max(np.abs(rotation(default.joints[0]) - rotation(twin.joints[0]))) == pytest.approx(3.7e-6, rel=0.1)
    for ours, theirs in zip(snapped.joints, twin.joints):
        np.testing.assert_array_equal(rotation(ours), rotation(theirs))
        np.testing.assert_array_equal(np.array(ca.DM(ours.axis)), np.array(ca.DM(theirs.axis)))
    costs = [sd.derive(c).function("tau").n_instructions() for c in (default, snapped, twin)]
    assert costs[0] > costs[1] == costs[2]


def test_snap_on_a_real_arm_costs_fewer_operations_and_stays_close():
    """The xArm's rpy="1.5708 0 0" rounded: fewer operations, the model within 1e-4."""
    xarm = EXAMPLE_ROBOTS / "xarm_description/urdf/xarm7.urdf"
    default, snapped = (sd.derive(sd.from_urdf(xarm, snap=s)) for s in (None, 1e-5))
    assert snapped.function("tau").n_instructions() < default.function("tau").n_instructions()
    theta = np.linspace(-1, 1, 7)
    change = np.abs(snapped.mass_matrix(theta) - default.mass_matrix(theta)).max()
    assert 0 < change < 1e-4 * np.abs(default.mass_matrix(theta)).max()


def test_the_default_takes_pi_over_2_to_nine_digits_and_snap_zero_keeps_the_digits(write):
    """1.57079632679 (4.9e-12 off) is a right angle by default, not with snap=0; 1.570796325
    (1.8e-9 off) and 1.5708 (3.7e-6 off) stay as written unless snap says otherwise."""
    path = write(two_link().replace('rpy="0 0 0"', 'rpy="1.57079632679 0 0"', 1))
    np.testing.assert_array_equal(rotation(sd.from_urdf(path).joints[0]), [[1, 0, 0], [0, 0, -1], [0, 1, 0]])
    assert np.abs(rotation(sd.from_urdf(path, snap=0).joints[0])[1, 1]) == pytest.approx(4.9e-12, rel=0.05)
    for angle in ("1.570796325", "1.5708"):
        path = write(two_link().replace('rpy="0 0 0"', f'rpy="{angle} 0 0"', 1))
        np.testing.assert_array_equal(rotation(sd.from_urdf(path, snap=0).joints[0]), rotation(sd.from_urdf(path).joints[0]))



def test_rpy_in_numbers_is_rpy_in_sx_bit_for_bit():
    """The parser's numeric roll–pitch–yaw: the same numbers, signs of zero included."""
    from serialdyn.geometry.rotations import rpy, rpy_numbers
    right = [0.0, np.pi / 2, np.pi, -np.pi / 2, 0.3]
    angles = [*np.random.default_rng(0).uniform(-7, 7, (300, 3)), *np.array(np.meshgrid(right, right, right)).reshape(3, -1).T]
    for a in angles:
        theirs, ours = np.array(ca.DM(rpy(*(ca.SX(v) for v in a)))), rpy_numbers(*a)
        np.testing.assert_array_equal(ours, theirs)
        np.testing.assert_array_equal(np.signbit(ours), np.signbit(theirs))

@pytest.mark.parametrize("snap", [-1e-6, 0.5, "1e-5", True])
def test_snap_must_be_a_small_angle(write, snap):
    with pytest.raises(sd.SerialdynError, match="snap"):
        sd.from_urdf(write(two_link()), snap=snap)


# Locking and lumping

def test_lumped_bodies_follow_the_parallel_axis_theorem():
    """Two point masses m at ±d on x: m_total 2m, c = 0, I = diag(0, 2 m d², 2 m d²)."""
    m, d = 1.5, 0.4
    parts = [Inertial(name, m, np.array([s * d, 0, 0]), np.zeros((3, 3))) for name, s in (("p", 1), ("q", -1))]
    body = lumped("p", parts)
    assert body.mass == 2 * m
    np.testing.assert_allclose(body.com, 0, atol=1e-16)
    np.testing.assert_allclose(body.inertia, np.diag([0, 2 * m * d**2, 2 * m * d**2]), atol=1e-15)


@pytest.mark.parametrize("kind", ["revolute", "prismatic"])
def test_off_path_mimic_joint_is_locked_at_its_offset(write, kind):
    """A mimic of a locked joint sits at its offset: the same robot as a fixed joint moved by it."""
    offset = 0.4
    mimic = joint("jm", "a", "m", kind=kind, axis="0 0 1", xyz="0.2 0 0", extra=f'<mimic joint="jc" offset="{offset}"/>')
    branch = (link("c"), joint("jc", "a", "c", axis="1 0 0", xyz="0 0.1 0"), link("m"))
    moved = {"revolute": dict(xyz="0.2 0 0", rpy=f"0 0 {offset!r}"), "prismatic": dict(xyz=f"0.2 0 {offset!r}")}[kind]
    frozen = joint("jm", "a", "m", kind="fixed", **moved)
    ours = sd.derive(sd.from_urdf(write(two_link(*branch, mimic), "mimic.urdf"), tip="b"))
    oracle = Oracle.from_urdf(write(two_link(*branch, frozen), "frozen.urdf"), "b")
    assert_agrees(ours, oracle, random_states(np.random.default_rng(3), 2))


def test_default_tip_goes_through_fixed_branches(write):
    text = two_link(link("tool"), joint("tool_joint", "b", "tool", kind="fixed"),
                    link("cam"), joint("cam_joint", "a", "cam", kind="fixed"))
    chain = sd.from_urdf(write(text))
    assert chain.link_names == ("a", "b")


def test_load_and_command_line_read_urdf(write, capsys):
    path = write(two_link(link("c"), joint("jc", "a", "c")))
    assert sd.load(path, tip="b").link_names == ("a", "b")
    assert main(["show", str(path), "I[2,2]", "--tip", "c"]) == 0
    assert "I[2,2] =" in capsys.readouterr().out
    assert main(["show", str(path), "I[1,1]"]) == 2
    assert "several links: 'b', 'c';" in capsys.readouterr().err
    assert main(["derive", str(path), "--tip", "b", "--out", str(path.parent / "c")]) == 0
    assert (path.parent / "c" / "robot.c").exists()


# URDFs as found in the wild

def same_dynamics(a, b, seed=5):
    """Two chains with the same I and τ at random states."""
    ea, eb = sd.derive(a), sd.derive(b)
    for theta, dtheta, ddtheta, _ in random_states(np.random.default_rng(seed), ea.n, 2):
        np.testing.assert_array_equal(ea.mass_matrix(theta), eb.mass_matrix(theta))
        np.testing.assert_array_equal(ea.inverse_dynamics(theta, dtheta, ddtheta), eb.inverse_dynamics(theta, dtheta, ddtheta))


def test_prefixed_elements_and_attributes_are_ignored_declared_or_not(write):
    """drake:, xacro: and gazebo extensions, with and without xmlns declarations, as urdfdom reads them."""
    plain = two_link()
    extended = two_link(
        '<xacro:property name="width" value="0.2"/><gazebo reference="a"><mu1>0.2</mu1></gazebo>',
        '<drake:collision_filter_group name="g"><drake:member link="a"/></drake:collision_filter_group>',
        ja='<drake:rotor_inertia value="0.3"/>', b=inertial().replace("<mass", '<mass drake:note="x"'),
    ).replace('effort="1"', 'drake:acceleration="2.5" effort="1"')
    declared = extended.replace('<robot name="t">', '<robot name="t" xmlns:drake="http://drake.mit.edu">')
    default_namespace = plain.replace('<robot name="t">', '<robot name="t" xmlns="http://www.ros.org">')
    reference = sd.from_urdf(write(plain, "plain.urdf"))
    for text in (extended, declared, default_namespace):
        same_dynamics(sd.from_urdf(write(text, "extended.urdf")), reference)


def test_a_parent_named_world_needs_no_link(write):
    """As Drake and Gazebo read it: 'world' is the fixed frame the root hangs from."""
    text = two_link(joint("to_world", "world", "base", kind="fixed", xyz="0 0 1", rpy="0 0 0.3"))
    chain = sd.from_urdf(write(text))
    defined = sd.from_urdf(write(text.replace('<link name="base"/>', '<link name="world"/><link name="base"/>'), "defined.urdf"))
    same_dynamics(chain, defined)
    assert chain.link_names == ("a", "b")
    with pytest.raises(sd.SerialdynError, match="link 'world' is not defined"):
        sd.from_urdf(write(two_link(joint("bad", "b", "world", kind="fixed")), "child.urdf"))


@pytest.mark.parametrize("declaration, use", [
    ('<!ENTITY x SYSTEM "file:///etc/passwd">', "&x;"),
    ('<!ENTITY x "t">', "&x;"),
    ('<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;"><!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;">', "&c;"),
    ('<!ENTITY % p SYSTEM "file:///etc/passwd"> %p;', "t"),
])
def test_entity_declarations_are_refused(write, declaration, use):
    text = f'<?xml version="1.0"?><!DOCTYPE robot [{declaration}]>' + two_link().replace('name="t"', f'name="{use}"', 1)
    with pytest.raises(sd.SerialdynError, match="entity"):
        sd.from_urdf(write(text))


@pytest.mark.parametrize("declaration", ["", '<?xml version="1.0" encoding="bogus"?>', '<?xml version="1.0" encoding="shift_jis"?>'])
def test_an_undeclared_entity_or_an_unknown_encoding_is_not_valid_xml(write, declaration):
    text = declaration + two_link().replace('name="t"', 'name="&x;"' if not declaration else 'name="t"', 1)
    with pytest.raises(sd.SerialdynError, match="not valid XML"):
        sd.from_urdf(write(text))


def test_other_encodings_are_read(tmp_path):
    path = tmp_path / "robot.urdf"
    for data in (two_link().encode("utf-16"), ('<?xml version="1.0" encoding="latin-1"?>' + two_link().replace('"t"', '"\xe9"')).encode("latin-1")):
        path.write_bytes(data)
        assert sd.from_urdf(path).link_names == ("a", "b")


# Numbers and magnitudes

def test_an_axis_is_a_direction_of_any_finite_size(write):
    reference = sd.from_urdf(write(two_link().replace('axis xyz="0 1 0"', 'axis xyz="1 1 0"'), "unit.urdf"))
    for axis in ("1e200 1e200 0", "1e-300 1e-300 0", "5e-324 5e-324 0", "1.7e308 1.7e308 0"):
        chain = sd.from_urdf(write(two_link().replace('axis xyz="0 1 0"', f'axis xyz="{axis}"')))
        np.testing.assert_array_equal(np.array(ca.DM(chain.joints[1].axis)), np.array(ca.DM(reference.joints[1].axis)))
    huge = sd.from_urdf(write(two_link().replace('axis xyz="0 1 0"', 'axis xyz="1e200 0 0"')))
    np.testing.assert_array_equal(np.array(ca.DM(huge.joints[1].axis)).ravel(), [1, 0, 0])


def test_the_axis_rotation_of_a_non_unit_constant_is_no_error():
    """spatial.axis_rotation once rounded NaN entries to int (issue 18, item 6)."""
    from serialdyn.geometry.rotations import axis_rotation
    R = axis_rotation(ca.SX([[np.nan], [0.0], [1.0]]), ca.SX(0.5))
    assert R.shape == (3, 3)
    np.testing.assert_array_equal(np.array(ca.DM(axis_rotation(ca.SX([[0.0], [0.0], [-1.0]]), ca.SX(0.0)))), np.eye(3))


MAGNITUDES = [
    (two_link().replace('xyz="0 0 0.5"', 'xyz="1e200 0 0.5"', 1), "joint 'ja' <origin xyz>: '1e200 0 0.5' is beyond ±1e\\+50"),
    (two_link(b=inertial(xyz="0 1e200 0")), "link 'b' <inertial> <origin xyz>: '0 1e200 0' is beyond"),
    (two_link(b=inertial(mass="1e51")), "link 'b' <inertial> <mass> value: '1e51' is beyond"),
    (two_link(b=body_with(ixx="1e308")), "link 'b' <inertial> <inertia> ixx: '1e308' is beyond"),
    (two_link(jb='<dynamics damping="1e308"/>'), "joint 'jb' <dynamics> damping: '1e308' is beyond"),
    (two_link(jb='<dynamics friction="-1e400"/>'), "joint 'jb' <dynamics> friction: '-1e400' is beyond"),
    (two_link().replace('rpy="0 0 0"', 'rpy="0 1e150 0"', 1), "joint 'ja' <origin rpy>: '0 1e150 0' is beyond"),
]


@pytest.mark.parametrize("text, message", MAGNITUDES, ids=[m.split(":")[0] for _, m in MAGNITUDES])
def test_magnitudes_whose_squares_overflow_are_refused(write, text, message):
    with pytest.raises(sd.SerialdynError, match=message):
        sd.from_urdf(write(text))


def test_magnitudes_that_add_up_beyond_the_limit_are_refused(write):
    """Each number within MAGNITUDE, but two fixed offsets of 0.6 MAGNITUDE or two such masses lumped."""
    far = two_link(link("c"), joint("jc", "b", "c", kind="fixed", xyz="6e49 0 0"),
                   link("d"), joint("jd", "c", "d", kind="fixed", xyz="6e49 0 0"))
    with pytest.raises(sd.SerialdynError, match=r"joint 'jd' <origin xyz>: composed with the fixed joints before it"):
        sd.from_urdf(write(far), tip="b")
    heavy = two_link(link("c", inertial(mass="6e49")), joint("jc", "b", "c", kind="fixed"), b=inertial(mass="6e49"))
    with pytest.raises(sd.SerialdynError, match=r"link 'b' \(with c lumped into it\): the lumped mass 1.2e\+50 is beyond"):
        sd.from_urdf(write(heavy), tip="b")


def test_the_largest_magnitude_gives_finite_dynamics(write):
    """Every number at MAGNITUDE: I, gravity and τ stay finite."""
    big = f"{MAGNITUDE:g}"
    text = two_link(b=inertial(mass=big, xyz=f"{big} 0 0")).replace('xyz="0 0 0.5"', f'xyz="0 {big} 0"')
    eom = sd.derive(sd.from_urdf(write(text)))
    theta = np.array([0.3, -0.4])
    for value in (eom.mass_matrix(theta), eom.evaluate("gravity", theta=theta), eom.inverse_dynamics(theta, theta, theta)):
        assert np.all(np.isfinite(value))


@pytest.mark.parametrize("text", ["1_000", "\u0661", "0x10", "1e", ".", "infinity", "1,5", "1.0f"])
def test_numbers_are_read_as_urdfdom_reads_them(write, text):
    """Python's float() takes "1_000" and Arabic-Indic digits; urdfdom (strtod) does not."""
    with pytest.raises(sd.SerialdynError, match=f"'{text}' is not a finite number"):
        sd.from_urdf(write(two_link(b=inertial(mass=text))))


def test_numbers_urdfdom_reads_are_read(write):
    for text in ("+2", "2.", ".5e1", "5E-1", "  2 "):
        mass = float(sd.from_urdf(write(two_link(b=inertial(mass=text)))).bodies[1].mass)
        assert mass == float(text)


@pytest.mark.parametrize("path", [None, 3, b"robot.urdf", ["robot.urdf"]])
def test_a_path_that_is_no_path_is_an_error(path):
    with pytest.raises(sd.SerialdynError, match="path: .* is not a path"):
        sd.from_urdf(path)


@pytest.mark.parametrize("friction", ["no", 0, None])
def test_friction_is_true_or_false(write, friction):
    with pytest.raises(sd.SerialdynError, match="friction: .* is not True or False"):
        sd.from_urdf(write(two_link()), friction=friction)


# Mimic joints

def test_a_mimic_of_a_mimic_is_locked_at_multiplier_times_its_position_plus_offset(write):
    """m2 copies m1 (q = 2 q_m1 + 0.1), m1 copies the locked jc (q = 0.3): m2 sits at 0.7."""
    branch = (link("c"), joint("jc", "a", "c", axis="1 0 0"), link("m1"), link("m2"))
    mimics = (joint("jm1", "a", "m1", axis="0 0 1", xyz="0.2 0 0", extra='<mimic joint="jc" multiplier="5" offset="0.3"/>'),
              joint("jm2", "m1", "m2", axis="1 0 0", xyz="0 0.3 0", extra='<mimic joint="jm1" multiplier="2" offset="0.1"/>'))
    frozen = (joint("jm1", "a", "m1", kind="fixed", xyz="0.2 0 0", rpy="0 0 0.3"),
              joint("jm2", "m1", "m2", kind="fixed", xyz="0 0.3 0", rpy=f"{2 * 0.3 + 0.1!r} 0 0"))
    ours = sd.derive(sd.from_urdf(write(two_link(*branch, *mimics), "mimic.urdf"), tip="b"))
    oracle = Oracle.from_urdf(write(two_link(*branch, *frozen), "frozen.urdf"), "b")
    assert_agrees(ours, oracle, random_states(np.random.default_rng(4), 2))


def test_mimic_joints_copying_each_other_in_a_cycle_are_refused(write):
    cycle = (link("m1"), link("m2"), joint("jm1", "a", "m1", extra='<mimic joint="jm2"/>'),
             joint("jm2", "a", "m2", extra='<mimic joint="jm1"/>'))
    with pytest.raises(sd.SerialdynError, match="the mimic joints 'jm.' -> 'jm.' -> 'jm.' copy each other in a cycle"):
        sd.from_urdf(write(two_link(*cycle)), tip="b")


# The default tip

def test_without_a_tip_only_chains_that_load_are_offered(write):
    """Two arms off the base; on one, fingers (a mimic pair) beyond a fixed hand: the hand is
    offered, the fingers are not."""
    fingers = (link("hand"), joint("hand_joint", "b", "hand", kind="fixed"), link("f1"), link("f2"),
               joint("jf1", "hand", "f1", kind="prismatic"), joint("jf2", "hand", "f2", kind="prismatic", extra='<mimic joint="jf1"/>'))
    other = (link("c"), joint("jc", "base", "c"))
    path = write(two_link(*fingers, *other))
    with pytest.raises(sd.SerialdynError, match=r"several links: 'b' \(or, fixed beyond it, 'hand'\), 'c';"):
        sd.from_urdf(path)
    assert sd.from_urdf(path, tip="hand").link_names == ("a", "b")
    assert sd.from_urdf(write(two_link(*fingers), "one.urdf")).link_names == ("a", "b")


# Errors, each naming what is wrong

ERRORS = [
    ("<robot", {}, "not valid XML"),
    ('<model name="t"/>', {}, "top element is <model>"),
    ('<robot name="t"/>', {}, "no <link>"),
    (robot('<link/>'), {}, "no name attribute"),
    (two_link(link("a")), {}, "link 'a': defined twice"),
    (two_link(joint("ja", "a", "b")), {}, "joint 'ja': defined twice"),
    (two_link().replace('<parent link="a"/>', ""), {}, "joint 'jb': no <parent>"),
    (two_link().replace('<child link="b"/>', "<child/>"), {}, "joint 'jb' <child>: no link attribute"),
    (two_link().replace('<child link="b"/>', '<child link="zzz"/>'), {}, "link 'zzz' is not defined"),
    (two_link(b='<inertial><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>'), {},
     "link 'b' <inertial>: no <mass>"),
    (two_link(b=body_with(iyz=None)), {}, "link 'b' <inertial> <inertia>: no iyz"),
    (two_link(b=inertial(mass="heavy")), {}, "'heavy' is not a finite number"),
    (two_link(b=inertial(xyz="0 0")), {}, r"link 'b' <inertial> <origin xyz>: '0 0' is not 3 finite numbers separated by spaces"),
    (two_link().replace('rpy="0 0 0"', 'rpy="0 0 nan"', 1), {}, "joint 'ja' <origin rpy>"),
    (two_link(b=inertial(mass=-1)), {}, "link 'b' <inertial> <mass>: -1.0 is negative"),
    (two_link(b=body_with(ixx="0.01", iyy="0.01", izz="1")), {"strict": True}, "link 'b'.*triangle inequality"),
    (two_link(link("f"), joint("jf", "base", "f", kind="floating")), {"tip": "b"}, "joint 'jf': type 'floating'"),
    (two_link().replace('type="revolute"', 'type="planar"', 1), {}, "joint 'ja': type 'planar'"),
    (two_link().replace('type="revolute"', 'type="ball"', 1), {}, "joint 'ja': type 'ball'"),
    (two_link().replace(' type="revolute"', "", 1), {}, "joint 'ja': type None"),
    (two_link().replace('axis xyz="0 1 0"', 'axis xyz="0 0 0"'), {}, "joint 'jb' <axis xyz>: '0 0 0' is the zero vector"),
    (two_link(jb='<mimic joint="ja"/>'), {"tip": "b"}, "joint 'jb': a mimic joint on the path"),
    (two_link(jb='<mimic joint="ja"/>'), {}, "every movable joint is a mimic joint, copied by one"),
    (two_link(link("c"), joint("jc", "a", "c", extra='<mimic joint="ja"/>')), {"tip": "b"},
     "joint 'jc': mimics 'ja', which moves"),
    (two_link(link("c"), joint("jc", "a", "c", extra='<mimic joint="nope"/>')), {"tip": "b"},
     "joint 'jc' <mimic>: 'nope' is not a joint"),
    (two_link(joint("jx", "base", "b")), {}, "link 'b': child of both joints 'jb' and 'jx'"),
    (two_link(joint("jx", "b", "base")), {}, "no root link"),
    (two_link(link("c"), link("d"), joint("jc", "c", "d"), joint("jd", "d", "c")), {}, r"links \['c', 'd'\]: not reachable"),
    (two_link(link("lonely")), {}, r"several root links \['base', 'lonely'\]"),
    (two_link(), {"tip": "nope"}, "tip: 'nope' is not a link of 't'"),
    (two_link(), {"tip": 3}, "tip: 3 is not a link"),
    (two_link(), {"tip": "base"}, "path from 'base' to 'base' has no movable joint"),
    (two_link().replace('type="revolute"', 'type="fixed"'), {}, "no revolute, continuous or prismatic joint"),
    (two_link(jb='<dynamics damping="-0.1"/>'), {}, "joint 'jb' <dynamics damping>: -0.1 is negative"),
]


@pytest.mark.parametrize("text, options, message", ERRORS, ids=[m for _, _, m in ERRORS])
def test_errors_name_what_is_wrong(write, text, options, message):
    with pytest.raises(sd.SerialdynError, match=message):
        sd.from_urdf(write(text), **options)


def test_a_missing_file_is_an_error(tmp_path):
    with pytest.raises(sd.SerialdynError, match="cannot be read"):
        sd.from_urdf(tmp_path / "none.urdf")


def test_the_panda_example_runs(tmp_path):
    result = subprocess.run([sys.executable, str(EXAMPLES / "panda.py"), "--out", str(tmp_path)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "7 joints" in result.stdout and (tmp_path / "panda.c").exists()
