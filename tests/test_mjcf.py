"""MJCF models against MuJoCo itself.

MuJoCo compiles each file on its own and is the oracle, at random states in MuJoCo's
qpos (the joints off the path at their reference, qpos0): the mass matrix mj_fullM
(armature included), the gravity torque qfrc_bias at zero velocity, h − ½γ as
qfrc_bias(θ, θ̇) − qfrc_bias(θ, 0), and τ as mj_rne plus what mj_rne leaves out, armature
J θ̈, damping b θ̇ and frictionloss f sign θ̇; the path's rows and columns of MuJoCo's
matrices are the chain's, since locking a joint removes its row and column. Relative to
the term's largest entry, 1e-10. The files: tests/mjcf/arm.xml (every feature, with
includes), variants of a small arm written here, MuJoCo Menagerie's Panda and UR5e
(tests/mjcf/menagerie, mesh geoms left out), and MJCF that MuJoCo writes itself
(mj_saveLastXML) from example-robot-data's URDFs.
"""

import shutil
import time
import warnings
import xml.etree.ElementTree as ET

import casadi as ca
import mujoco
import numpy as np
import pytest

import serialdyn as sd
from pin_oracle import EXAMPLE_ROBOTS, random_states, relative_error

HERE = __import__("pathlib").Path(__file__).parent / "mjcf"
ARM = HERE / "arm.xml"


class MuJoCo:
    """MuJoCo's dynamics of one MJCF file, at the joints of a serialdyn chain."""

    def __init__(self, path, joint_names):
        self.model = mujoco.MjModel.from_xml_path(str(path))
        self.data = mujoco.MjData(self.model)
        ids = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, name) for name in joint_names]
        assert min(ids) >= 0, joint_names
        self.qpos = self.model.jnt_qposadr[ids]
        self.dof = self.model.jnt_dofadr[ids]

    def _at(self, theta, dtheta=None):
        m, d = self.model, self.data
        d.qpos[:], d.qvel[:] = m.qpos0, 0.0
        d.qpos[self.qpos] = theta
        if dtheta is not None:
            d.qvel[self.dof] = dtheta
        mujoco.mj_forward(m, d)

    def mass_matrix(self, theta):
        self._at(theta)
        full = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, self.data, full)
        return full[np.ix_(self.dof, self.dof)]

    def gravity(self, theta):
        self._at(theta)
        return self.data.qfrc_bias[self.dof].copy()

    def coriolis(self, theta, dtheta):
        self._at(theta, dtheta)
        return self.data.qfrc_bias[self.dof] - self.gravity(theta)

    def friction(self, dtheta):
        """Damping and frictionloss, unless <option><flag> switches them off."""
        off = self.model.opt.disableflags
        damping = 0.0 if off & mujoco.mjtDisableBit.mjDSBL_DAMPER else self.model.dof_damping[self.dof]
        coulomb = 0.0 if off & (mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT) \
            else self.model.dof_frictionloss[self.dof]
        return damping * dtheta + coulomb * np.sign(dtheta)

    def frame(self, kind, name, theta):
        """A body's or site's pose (4, 4) and world-aligned Jacobian at its origin, rows
        [jacr; jacp] = [ω; v] as serialdyn's, over the chain's joints."""
        self._at(theta)
        m, d = self.model, self.data
        k = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY if kind == "body" else mujoco.mjtObj.mjOBJ_SITE, name)
        assert k >= 0, (kind, name)
        jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        if kind == "body":
            mujoco.mj_jacBody(m, d, jacp, jacr, k)
            position, rotation = d.xpos[k], d.xmat[k]
        else:
            mujoco.mj_jacSite(m, d, jacp, jacr, k)
            position, rotation = d.site_xpos[k], d.site_xmat[k]
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = rotation.reshape(3, 3), position
        return pose, np.vstack([jacr, jacp])[:, self.dof]

    def inverse_dynamics(self, theta, dtheta, ddtheta):
        self._at(theta, dtheta)
        self.data.qacc[:] = 0.0
        self.data.qacc[self.dof] = ddtheta
        tau = np.zeros(self.model.nv)
        mujoco.mj_rne(self.model, self.data, 1, tau)
        return tau[self.dof] + self.model.dof_armature[self.dof] * ddtheta + self.friction(dtheta)


def assert_agrees_with_mujoco(path, chain, rtol=1e-10, seed=0):
    eom = sd.derive(chain)
    oracle = MuJoCo(path, [joint.name for joint in chain.joints])
    for theta, dtheta, ddtheta, _ in random_states(np.random.default_rng(seed), eom.n):
        tau = oracle.inverse_dynamics(theta, dtheta, ddtheta)
        scale = np.max(np.abs(tau))
        ours = {
            "I": (eom.mass_matrix(theta), oracle.mass_matrix(theta), 0.0),
            "tau": (eom.inverse_dynamics(theta, dtheta, ddtheta), tau, 0.0),
            "gravity": (eom.evaluate("gravity", theta), oracle.gravity(theta), scale),
            "h - gamma/2": (eom.evaluate("h", theta, dtheta) - 0.5 * eom.evaluate("gamma", theta, dtheta),
                            oracle.coriolis(theta, dtheta), scale),
            "friction": (eom.evaluate("friction", dtheta=dtheta), oracle.friction(dtheta), scale),
        }
        for name, (mine, theirs, floor) in ours.items():
            error = relative_error(np.ravel(mine), np.ravel(theirs), floor)
            assert error < rtol, f"{chain.name} {name}: relative error {error:.1e}"
    return eom


# The test arm: every feature at once

@pytest.mark.parametrize("tip, kinds", [("hand", "RRPRR"), ("link4", "RRPRR"), ("link3", "RRPR"), ("link2", "RR")])
def test_the_test_arm_agrees_with_mujoco(tip, kinds):
    chain = sd.from_mjcf(ARM, tip=tip)
    assert "".join("R" if k == "revolute" else "P" for k in chain.kinds) == kinds
    assert_agrees_with_mujoco(ARM, chain)


def test_two_joints_in_one_body_are_consecutive_joints_with_a_massless_body_between():
    chain = sd.from_mjcf(ARM, tip="link3")
    assert [j.name for j in chain.joints] == ["j1", "j2", "j3", "j4"]
    assert chain.link_names == ("link1", "link2", "link3::j3", "link3")
    assert float(chain.bodies[2].mass) == 0.0
    assert float(chain.bodies[3].mass) == pytest.approx(subtree_mass("link3"), rel=1e-14)


def test_the_gripper_is_lumped_into_the_last_link_at_its_reference():
    """The hand and both fingers ride on link4: the chain's last body is link4's subtree."""
    assert float(sd.from_mjcf(ARM, tip="hand").bodies[-1].mass) == pytest.approx(subtree_mass("link4"), rel=1e-14)


def subtree_mass(body):
    model = mujoco.MjModel.from_xml_path(str(ARM))
    return model.body_subtreemass[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)]


def test_a_finger_chain_with_the_coupling_switched_off_agrees_with_mujoco(tmp_path):
    arm = _copy_arm(tmp_path, lambda text: text.replace('<joint joint1=', '<joint active="false" joint1='))
    chain = sd.from_mjcf(arm, tip="left_finger")
    assert [j.name for j in chain.joints][-1] == "left_slide"
    assert_agrees_with_mujoco(arm, chain)


def test_a_coupled_finger_on_the_chain_is_an_error():
    with pytest.raises(sd.SerialdynError, match=r"<equality><joint>: constrains \['left_slide'\]"):
        sd.from_mjcf(ARM, tip="left_finger")


def test_the_default_tip_is_the_one_end_of_the_moving_joints(tmp_path):
    with pytest.raises(sd.SerialdynError, match=r"several bodies \['left_finger', 'right_finger'\]"):
        sd.from_mjcf(ARM)
    chain = sd.from_mjcf(write(tmp_path, ARM_TEMPLATE.format(compiler="", option="", extra="", extra2="")))
    assert chain.link_names[-1] == "b3"


def test_load_reads_mjcf_and_friction_false_drops_damping_and_frictionloss():
    chain = sd.load(ARM, tip="hand")
    assert chain.n == 5 and chain.has_friction and chain.source == str(ARM)
    assert not sd.from_mjcf(ARM, tip="hand", friction=False).has_friction
    symbolic = sd.from_mjcf(ARM, tip="hand", gravity=(0, 0, "-g"))
    assert symbolic.param_names == ("g",)
    assert numeric(chain.gravity).ravel().tolist() == [0.3, -0.2, -9.7]
    with pytest.raises(sd.SerialdynError, match="snap: 1e-05 given for arm.xml"):
        sd.load(ARM, tip="hand", snap=1e-5)


# Frames: MuJoCo's bodies and sites

ANCHORS = """<mujoco model="anchors">
  <worldbody>
    <body name="cube" pos="1 0 0"><freejoint/><geom size="0.1"/><site name="on_cube"/></body>
    <body name="base" pos="0.1 -0.2 0.05" euler="0 0 30"><geom size="0.1"/><site name="world" pos="0 0 0.1"/></body>
    <body name="b1" pos="0.1 0 0.2" euler="20 -30 40">
      <joint name="q1" axis="0 1 0" pos="0.3 0 0.1" ref="10"/>
      <geom type="capsule" size="0.05 0.1"/>
      <body name="b2" pos="0 0 0.3" axisangle="0.3 1 0 -50">
        <joint name="q2" type="slide" axis="1 0 1" pos="0.1 0.2 0" ref="0.1"/>
        <geom type="box" size="0.04 0.05 0.12" pos="0.01 0 0.05"/>
        <frame pos="0.02 0 0" euler="0 0 30"><site name="grip" pos="0 0.03 0" quat="0.9 0.1 0.2 0.3"/></frame>
        <body name="b3" pos="0.2 0 0" euler="-15 25 70">
          <joint name="q3" axis="1 1 1" pos="0.02 0.01 0.05" ref="-35"/>
          <joint name="q4" axis="0 1 0" pos="-0.03 0.02 0.01" ref="15"/>
          <geom type="cylinder" fromto="0 0 0 0.2 0.05 0" size="0.03"/>
          <site name="tool" pos="0.05 0.02 0.1" euler="10 -20 30"/>
          <body name="finger" pos="0.1 0 0.05" euler="0 40 0">
            <joint name="f1" type="slide" axis="0 1 0" ref="0.02"/>
            <joint name="f2" axis="1 0 0" pos="0.01 0.02 0" ref="25"/>
            <geom size="0.02"/>
            <site name="b2" type="capsule" fromto="0 0 0 0.05 0.02 0.01" size="0.01"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""
TOOL_BODY = """<mujoco><worldbody><body name="a" pos="0 0 0.1"><joint name="q" pos="0.2 0 0" axis="0 1 0"/><geom size="0.1"/>
    <body name="tool" pos="0.3 0 0.1" euler="0 90 0"><geom size="0.02"/></body></body></worldbody></mujoco>"""
ARM_FRAMES = ("world", "base", "link1", "link2", "link3", "link4", "hand", "left_finger", "right_finger",
              "marker", "tool")
ANCHOR_FRAMES = ("world", "base", "b1", "b2", "b3", "finger", "site:world", "grip", "tool", "site:b2")
FRAMED = [
    *((None, tip, ("world", "link3::j3") + ARM_FRAMES[1:]) for tip in ("hand", "link4", "link3")),
    (None, "link2", ARM_FRAMES),                    # link3 and what it carries locked
    (ANCHORS, "b3", ("world", "b3::q3") + ANCHOR_FRAMES[1:]),   # hinges off their bodies' origins, with references
    (ANCHORS, "b2", ANCHOR_FRAMES),                 # b3 and the finger locked, their frames at qpos0
    (TOOL_BODY, None, ("world", "a", "tool")),      # a body called tool is the tool
]


@pytest.mark.parametrize("text, tip, frames", FRAMED, ids=[f"{ {None: 'arm', ANCHORS: 'anchors'}.get(t, 'tool body')} {tip}" for t, tip, _ in FRAMED])
def test_frames_are_mujoco_s_bodies_and_sites(tmp_path, text, tip, frames):
    """Each body's frame at MuJoCo's xpos and xmat (not at its hinge's anchor), each site's
    at site_xpos and site_xmat, Jacobians as mj_jacBody and mj_jacSite; "tool" the tip
    body's unless a body or site has that name; the world body "world", a free object none."""
    path = ARM if text is None else write(tmp_path, text)
    chain = sd.from_mjcf(path, tip=tip)
    assert chain.frame_names == frames
    eom, oracle = sd.derive(chain), MuJoCo(path, [joint.name for joint in chain.joints])
    tip = tip or chain.link_names[-1]
    for theta in np.random.default_rng(1).uniform(-2, 2, (2, chain.n)):
        for name in frames:
            if "::" in name:   # an intermediate massless body: the chain frame at its joint
                continue
            kind, mujoco_name = mujoco_frame(oracle.model, name, tip)
            pose, jacobian = oracle.frame(kind, mujoco_name, theta)
            assert np.max(np.abs(eom.frame_pose(name, theta) - pose)) < 1e-10, name
            assert np.max(np.abs(eom.frame_jacobian(name, theta, "world") - jacobian)) < 1e-10, name


def mujoco_frame(model, name, tip):
    """The MuJoCo body or site a serialdyn frame names (see docs/mjcf.md, Frames)."""
    if name.startswith("site:"):
        return "site", name.removeprefix("site:")
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) >= 0:
        return "body", name
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name) >= 0:
        return "site", name
    assert name == "tool", name
    return "body", tip


# A small arm, written for each setting

ARM_TEMPLATE = """<mujoco model="small">
  <compiler {compiler}/>
  <option gravity="0 -1 -9" {option}/>
  <worldbody>
    <body name="b1" pos="0.1 0 0.2" euler="20 -30 40">
      <joint name="q1" axis="0 1 0" pos="0 0 0.05" ref="10" damping="0.3" armature="0.02"/>
      <inertial pos="0.01 0.02 0.1" mass="2" diaginertia="0.03 0.02 0.025" euler="5 10 15"/>
      <geom type="capsule" size="0.05 0.1"/>
      <body name="b2" pos="0 0 0.3" axisangle="0.3 1 0 -50">
        <joint name="q2" type="slide" axis="1 0 1" ref="0.1" frictionloss="0.4"/>
        <geom type="box" size="0.04 0.05 0.12" pos="0.01 0 0.05"/>
        {extra2}
        <body name="b3" pos="0.2 0 0" euler="-15 25 70">
          <joint name="q3" axis="1 1 1" pos="0.02 0.01 0" ref="-35" damping="0.1"/>
          <geom type="cylinder" fromto="0 0 0 0.2 0.05 0" size="0.03"/>
          {extra}
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""

INERTIAL = '<inertial pos="0.01 0 0.02" mass="0.5" diaginertia="1e-3 2e-3 1.5e-3"/>'
VARIANTS = {
    "degrees": ("", "", ""),
    "radians": ('angle="radian"', "", ""),
    "fixed axes ZYX": ('eulerseq="ZYX"', "", ""),
    "mixed axes xYz": ('eulerseq="xYz"', "", ""),
    "moving axes zyx": ('eulerseq="zyx" angle="radian"', "", ""),
    "inertia from geoms always": ('inertiafromgeom="true"', "", ""),
    # geoms ignored: b2 and b3 by their <inertial>, the static 'decor' massless
    "inertia from geoms never": ('inertiafromgeom="false"', "", INERTIAL + '<body name="decor"><geom size="0.3"/></body>'),
    "gravity off": ("", "", ""),
    "damping off": ("", "", ""),
    "a ball joint off the path, locked": ("", "", '<body name="ball"><joint type="ball"/><geom size="0.05" pos="0.1 0 0"/></body>'),
}
FLAGS = {"gravity off": '<flag gravity="disable"/>', "damping off": '<flag damper="disable" frictionloss="disable"/>'}


@pytest.mark.parametrize("variant", VARIANTS)
def test_compiler_and_option_settings_are_mujoco_s(tmp_path, variant):
    compiler, option, extra = VARIANTS[variant]
    text = ARM_TEMPLATE.format(compiler=compiler, option=option, extra=extra,
                               extra2=INERTIAL if variant.startswith("inertia") else "")
    if variant in FLAGS:
        text = text.replace('-9" />', '-9">' + FLAGS[variant] + "</option>")
    path = write(tmp_path, text)
    chain = sd.from_mjcf(path, tip="b3")
    if variant == "gravity off":
        assert chain.gravity.is_zero()
    if variant == "damping off":
        assert not chain.has_friction
    assert_agrees_with_mujoco(path, chain)


ORIENTATIONS = [
    ("", 'quat="0.3 -0.5 0.2 0.7"'),
    ("", 'quat="0 0 0 2"'),
    ("", 'axisangle="1 -2 0.5 70"'),
    ('angle="radian"', 'axisangle="0 0 -3 2.5"'),
    ("", 'euler="10 20 30"'),
    ('eulerseq="XYZ"', 'euler="10 20 30"'),
    ('eulerseq="zxz"', 'euler="10 -20 130"'),
    ('eulerseq="ZyX" angle="radian"', 'euler="1 -2 0.3"'),
    ("", 'xyaxes="1 0.2 0 -0.3 1 0.4"'),
    ("", 'xyaxes="0 0 2 1 1 1"'),
    ("", 'zaxis="0.2 -0.3 0.9"'),
    ("", 'zaxis="0 0 -1"'),
    ("", 'zaxis="0 0 5"'),
]


@pytest.mark.parametrize("compiler, orientation", ORIENTATIONS)
def test_each_orientation_form_is_mujoco_s(tmp_path, compiler, orientation):
    path = write(tmp_path, f"""<mujoco><compiler {compiler}/><worldbody>
        <body name="b" pos="0.1 0.2 0.3" {orientation}><joint/><geom size="0.1"/></body></worldbody></mujoco>""")
    rotation = numeric(sd.from_mjcf(path).joints[0].rotation)
    model = mujoco.MjModel.from_xml_path(str(path))
    theirs = np.zeros(9)
    mujoco.mju_quat2Mat(theirs, model.body_quat[1])
    assert np.max(np.abs(rotation - theirs.reshape(3, 3))) < 1e-14


GEOMS = [
    '<geom type="sphere" size="0.1" pos="0.1 0 0"/>',
    '<geom type="capsule" size="0.05 0.2" euler="30 0 10"/>',
    '<geom type="capsule" fromto="0 0 0 0.1 0.2 -0.3" size="0.04" mass="1.3"/>',
    '<geom type="cylinder" size="0.05 0.2" quat="1 1 0 0" density="2700"/>',
    '<geom type="cylinder" fromto="0.1 0 0 0.1 0 -0.4" size="0.02"/>',
    '<geom type="box" size="0.1 0.2 0.3" xyaxes="0 1 0 -1 0 1"/>',
    '<geom type="box" fromto="0 0 0 0 0.3 0" size="0.02 0.05 0"/>',
    '<geom type="ellipsoid" size="0.1 0.2 0.3" zaxis="1 1 0" pos="0 0 0.1"/>',
    '<geom type="ellipsoid" fromto="0 0 0 0.3 0 0.1" size="0.05 0.02 0" density="500"/>',
    '<geom size="0.05" mass="0"/><geom type="box" size="0.01 0.02 0.03" pos="0.2 0 0"/>',
    '<frame pos="0.1 0 0" euler="0 90 0"><geom type="capsule" size="0.03 0.1" pos="0 0 0.1"/></frame>'
    '<geom type="box" size="0.05 0.05 0.05" mass="2" pos="-0.1 0 0"/>',
]


@pytest.mark.parametrize("geoms", GEOMS)
def test_inertia_from_geoms_is_mujoco_s(tmp_path, geoms):
    path = write(tmp_path, f'<mujoco><worldbody><body name="b"><joint/>{geoms}</body></worldbody></mujoco>')
    body = sd.from_mjcf(path).bodies[0]
    model = mujoco.MjModel.from_xml_path(str(path))
    axes = np.zeros(9)
    mujoco.mju_quat2Mat(axes, model.body_iquat[1])
    axes = axes.reshape(3, 3)
    assert float(body.mass) == pytest.approx(model.body_mass[1], rel=1e-13)
    assert np.allclose(numeric(body.com).ravel(), model.body_ipos[1], rtol=0, atol=1e-14)
    inertia = axes @ np.diag(model.body_inertia[1]) @ axes.T
    assert relative_error(numeric(body.inertia), inertia) < 1e-12


# MJCF that MuJoCo writes from example-robot-data's URDFs

CONVERTED = [
    ("panda_description/urdf/panda.urdf", "panda_link7"),   # the fingers (and their equality) locked
    ("ur_description/urdf/ur5_robot.urdf", None),
    ("xarm_description/urdf/xarm7.urdf", None),             # damping and frictionloss
    ("kinova_description/robots/kinova.urdf", None),        # continuous joints
    ("z1_description/urdf/z1.urdf", None),
]


def converted(urdf, directory):
    """MuJoCo's own MJCF of a URDF, meshes stripped: what a user gets from MuJoCo's compiler."""
    robot = ET.parse(EXAMPLE_ROBOTS / urdf).getroot()
    for link in robot.iter("link"):
        for element in link.findall("visual") + link.findall("collision"):
            link.remove(element)
    model = mujoco.MjModel.from_xml_string(ET.tostring(robot, encoding="unicode"))
    path = directory / (urdf.split("/")[-1].removesuffix(".urdf") + ".xml")
    mujoco.mj_saveLastXML(str(path), model)
    return path


@pytest.mark.parametrize("urdf, tip", CONVERTED, ids=[u.split("/")[-1] for u, _ in CONVERTED])
def test_mjcf_written_by_mujoco_agrees_with_mujoco(tmp_path, urdf, tip):
    path = converted(urdf, tmp_path)
    chain = sd.from_mjcf(path, tip=tip)
    assert chain.n == sd.from_urdf(EXAMPLE_ROBOTS / urdf, tip=tip or None).n if tip else chain.n >= 6
    assert_agrees_with_mujoco(path, chain, seed=chain.n)


# MuJoCo Menagerie's arms, mesh geoms left out (every number as published; see each file's head)

@pytest.mark.parametrize("name, tip, n", [("panda", "hand", 7), ("ur5e", None, 6)])
def test_menagerie_arms_agree_with_mujoco(name, tip, n):
    path = HERE / "menagerie" / f"{name}.xml"
    chain = sd.from_mjcf(path, tip=tip)
    assert chain.n == n and chain.has_friction
    assert_agrees_with_mujoco(path, chain, seed=n)


def test_a_scene_with_a_free_object_loads_the_arm(tmp_path):
    """A free body in the world is not on the path: the default tip ignores it, nothing lumps
    it. A static mesh body (a table) needs no inertia, since the world carries it."""
    scene = ('<worldbody><body name="cube" pos="1 0 0"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body>'
             '<body name="table"><geom type="mesh" mesh="table"/></body>')
    path = write(tmp_path, ARM_TEMPLATE.format(compiler="", option="", extra="", extra2="").replace("<worldbody>", scene))
    chain = sd.from_mjcf(path)
    assert chain.link_names == ("b1", "b2", "b3")
    # MuJoCo needs the table's mesh file: it checks the scene without the table.
    without_table = write(tmp_path, path.read_text().replace(scene[scene.index("<body name=\"table\""):], ""), "mujoco.xml")
    assert_agrees_with_mujoco(without_table, chain)


# Physical consistency, massless bodies

def test_an_impossible_inertia_warns_and_strict_refuses(tmp_path):
    path = write(tmp_path, """<mujoco><worldbody><body name="b"><joint/>
        <inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.3"/></body></worldbody></mujoco>""")
    with pytest.warns(sd.PhysicalConsistencyWarning, match="triangle inequality"):
        sd.from_mjcf(path)
    with pytest.raises(sd.SerialdynError, match=r"body 'b'.inertia: .*triangle inequality.*strict=True"):
        sd.from_mjcf(path, strict=True)


def test_a_massless_body_is_valid(tmp_path):
    path = write(tmp_path, """<mujoco><worldbody><body name="a"><joint/>
        <body name="b" pos="0.3 0 0"><joint axis="0 1 0"/><inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
        </body></body></worldbody></mujoco>""")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        chain = sd.from_mjcf(path, strict=True)
    assert float(chain.bodies[0].mass) == 0.0
    assert np.all(np.linalg.eigvalsh(sd.derive(chain).mass_matrix([0.3, -0.4])) > 0)   # MuJoCo refuses a massless moving body


# Errors

BODY = '<body name="b"><joint name="q"/><geom size="0.1"/>{}</body>'
ERRORS = [
    ("<robot name='r'/>", r"top element is <robot>; expected <mujoco> \(an MJCF file; a URDF is read by sd.from_urdf\)"),
    ("<mujoco><worldbody>", "not valid XML"),
    ('<?xml version="1.0"?><!DOCTYPE m [<!ENTITY a "aaaa"><!ENTITY b "&a;&a;&a;&a;">]><mujoco>&b;</mujoco>',
     "declares the XML entity 'a'"),
    ('<!DOCTYPE m [<!ENTITY x SYSTEM "file:///etc/passwd">]><mujoco>&x;</mujoco>', "declares the XML entity 'x'"),
    ("<mujoco>" + "<frame>" * 130 + "</frame>" * 130 + "</mujoco>", "nested 129 deep"),
    ('<mujoco><worldbody><body name="b"><freejoint/><geom size="0.1"/>'
     '<body name="c"><joint/><geom size="0.1"/></body></body></worldbody></mujoco>',
     r"body 'b' joint 'joint0': a free joint on the path to the tip; expected hinge or slide joints"),
    ('<mujoco><worldbody><body name="b"><joint type="ball"/><geom size="0.1"/>'
     '<body name="c"><joint/><geom size="0.1"/></body></body></worldbody></mujoco>',
     "a ball joint on the path to the tip"),
    ('<mujoco><worldbody><body name="b"><joint type="screw"/></body></worldbody></mujoco>',
     r"joint 'joint0' type: 'screw'; expected one of \('hinge', 'slide', 'ball', 'free'\)"),
    ('<mujoco><worldbody><body name="b"><geom size="0.1"/></body></worldbody></mujoco>', "no hinge or slide joint"),
    ('<mujoco><worldbody><body name="b"><joint/><geom type="mesh" mesh="m"/></body></worldbody></mujoco>',
     r"body 'b' <geom 1> type: 'mesh' gives no inertia serialdyn can compute .* expected an <inertial> in the body"),
    ('<mujoco><worldbody><body name="b"><joint/><geom size="0.1" shellinertia="true"/></body></worldbody></mujoco>',
     "shellinertia"),
    ('<mujoco><worldbody><body name="b"><joint/><geom type="box" size="0.1 0.2"/></body></worldbody></mujoco>',
     r"size: \[0.1, 0.2, 0.0\]; expected 3 positive sizes for a box"),
    ('<mujoco><worldbody><body name="b" quat="1 0 0 0" euler="0 0 1"><joint/></body></worldbody></mujoco>',
     r"body 'b': orientations \['quat', 'euler'\] given together"),
    ('<mujoco><worldbody><body name="b" quat="0 0 0 0"><joint/></body></worldbody></mujoco>', "the zero quaternion"),
    ('<mujoco><worldbody><body name="b" quat="1 0 0"><joint/></body></worldbody></mujoco>',
     r"body 'b' quat: '1 0 0' is not 4 finite numbers"),
    ('<mujoco><worldbody><body name="b"><joint axis="0 0 0"/></body></worldbody></mujoco>',
     r"joint 'joint0' axis: \[0.0, 0.0, 0.0\] is the zero vector"),
    ('<mujoco><worldbody><body name="b" xyaxes="1 0 0 2 0 0"><joint/></body></worldbody></mujoco>',
     "y made orthogonal to x"),
    ('<mujoco><worldbody><body name="b" pos="0 nan 0"><joint/></body></worldbody></mujoco>', "body 'b' pos: '0 nan 0'"),
    ('<mujoco><worldbody><body name="b" childclass="arm"><joint/></body></worldbody></mujoco>',
     r"body 'b' childclass: 'arm' is not a <default> class; expected one of main"),
    ('<mujoco><worldbody><body name="b"><joint class="x"/></body></worldbody></mujoco>', "class: 'x' is not a <default>"),
    ('<mujoco><default><default/></default></mujoco>', "a nested <default> without a class"),
    ('<mujoco><default><default class="a"/><default class="a"/></default></mujoco>', "<default class='a'>: defined twice"),
    ('<mujoco><worldbody><body name="b"><joint/></body><body name="b"/></worldbody></mujoco>', "body 'b': defined twice"),
    ('<mujoco><worldbody><body name="a"><joint name="q"/><body name="b"><joint name="q"/></body></body></worldbody></mujoco>',
     "joint 'q': defined twice"),
    ('<mujoco><worldbody><site name="s"/>' + BODY.format('<site name="s"/>') + '</worldbody></mujoco>',
     "body 'b' site 's': defined twice; expected unique site names"),
    ('<mujoco><worldbody>' + BODY.format('<site name="s" type="mesh"/>') + '</worldbody></mujoco>',
     r"body 'b' site 's' type: 'mesh'; expected one of \('sphere', 'capsule'"),
    ('<mujoco><worldbody><body name="b"><joint stiffness="10"/><geom size="0.1"/></body></worldbody></mujoco>',
     "stiffness: 10.0 is a joint spring, which serialdyn does not model"),
    ('<mujoco><worldbody><body name="b"><joint springdamper="0.1 1"/><geom size="0.1"/></body></worldbody></mujoco>',
     "springdamper: sets a spring and damping from the joint's inertia"),
    ('<mujoco><worldbody><body name="b"><joint damping="-1"/><geom size="0.1"/></body></worldbody></mujoco>',
     r"body 'b' joint 'joint0' damping: -1.0 is negative"),
    ('<mujoco><worldbody><body name="b"><joint armature="-1"/><geom size="0.1"/></body></worldbody></mujoco>',
     "armature: -1.0 is negative"),
    ('<mujoco><option density="1.2"/><worldbody>' + BODY.format("") + '</worldbody></mujoco>',
     "<option density>: 1.2 adds fluid forces"),
    ('<mujoco><option gravity="0 0"/></mujoco>', "<option> gravity: '0 0' is not 3 finite numbers"),
    ('<mujoco><option><flag gravity="off"/></option></mujoco>', r"<option><flag gravity>: 'off'; expected one of"),
    ('<mujoco><compiler boundmass="0.01"/></mujoco>', "<compiler boundmass>: '0.01' rewrites masses"),
    ('<mujoco><compiler settotalmass="10"/></mujoco>', "<compiler settotalmass>"),
    ('<mujoco><compiler angle="grad"/></mujoco>', r"<compiler angle>: 'grad'; expected one of \('degree', 'radian'\)"),
    ('<mujoco><compiler eulerseq="xyw"/></mujoco>', "<compiler eulerseq>: 'xyw'; expected three of x, y, z"),
    ('<mujoco><compiler inertiafromgeom="maybe"/></mujoco>', "<compiler inertiafromgeom>: 'maybe'"),
    ('<mujoco><compiler coordinate="global"/></mujoco>', "<compiler coordinate>: 'global'"),
    ('<mujoco><worldbody><body name="b"><joint/><inertial pos="0 0 0" mass="-1" diaginertia="1 1 1"/></body></worldbody></mujoco>',
     r"body 'b' <inertial> mass: -1.0 is negative"),
    ('<mujoco><worldbody><body name="b"><joint/><inertial mass="1" diaginertia="1 1 1"/></body></worldbody></mujoco>',
     r"body 'b' <inertial>: no pos attribute"),
    ('<mujoco><worldbody><body name="b"><joint/><inertial pos="0 0 0" mass="1"/></body></worldbody></mujoco>',
     "neither given; expected exactly one of diaginertia, fullinertia"),
    ('<mujoco><worldbody><body name="b"><joint/><inertial pos="0 0 0" mass="1" quat="1 0 0 0" '
     'fullinertia="1 1 1 0 0 0"/></body></worldbody></mujoco>', "fullinertia with an orientation"),
    ('<mujoco><worldbody><body name="b"><joint/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>'
     '<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body></worldbody></mujoco>', "2 <inertial> elements"),
    ('<mujoco><worldbody><body name="b"><joint/><inertial pos="0 0 0" mass="1" diaginertia="1 -1 1"/></body></worldbody></mujoco>',
     "include a negative one"),
    ('<mujoco><worldbody><body name="b"><joint/><replicate count="2"/></body></worldbody></mujoco>',
     "body 'b' <replicate>: not supported"),
    ('<mujoco><worldbody><joint/></worldbody></mujoco>', "the world cannot move"),
    ('<mujoco><worldbody>' + BODY.format("") + '</worldbody><equality><weld body1="b"/></equality></mujoco>',
     r"<equality><weld>: constrains \['b'\], which the chain moves"),
    ('<mujoco><worldbody><body name="b"><joint name="q"/><geom size="0.1"/><site name="s"/></body></worldbody>'
     '<equality><connect name="c" site1="s" site2="s"/></equality></mujoco>', r"<equality><connect name='c'>: constrains \['b'\]"),
    ('<mujoco><worldbody>' + BODY.format("") + '</worldbody><equality><joint joint1="q" polycoef="0.1 0 0 0 0"/>'
     '</equality></mujoco>', r"constrains \['q'\]"),
    ('<mujoco><worldbody>' + BODY.format("") + '</worldbody><tendon><fixed name="t"><joint joint="q" coef="1"/></fixed>'
     '</tendon><equality><tendon tendon1="t"/></equality></mujoco>', r"<equality><tendon>: constrains \['q'\]"),
    ('<mujoco><worldbody>' + BODY.format("") + '</worldbody><tendon><spatial name="t"/></tendon>'
     '<equality><tendon tendon1="t"/></equality></mujoco>', r"constrains \[\"spatial tendon 't'\"\]"),
]


@pytest.mark.parametrize("text, message", ERRORS, ids=range(len(ERRORS)))
def test_bad_input_is_an_error_naming_it(tmp_path, text, message):
    path = tmp_path / "model.xml"
    path.write_text(text)
    with pytest.raises(sd.SerialdynError, match=message):
        sd.from_mjcf(path)


def test_the_errors_are_also_mujoco_s_or_serialdyn_s_own_limits(tmp_path):
    """An equality constraint off the chain, and one switched off, do not stop the chain."""
    body = BODY.format('<body name="c"><joint name="r"/><geom size="0.1"/></body>')
    for equality, tip in (('<joint joint1="r"/>', "b"), ('<joint joint1="q" active="false"/>', "c")):
        path = write(tmp_path, f"<mujoco><worldbody>{body}</worldbody><equality>{equality}</equality></mujoco>")
        assert sd.from_mjcf(path, tip=tip).n == (1 if tip == "b" else 2)
    path = write(tmp_path, f'<mujoco><option><flag equality="disable"/></option><worldbody>{body}</worldbody>'
                           '<equality><joint joint1="q"/></equality></mujoco>')
    assert sd.from_mjcf(path).n == 2


def test_bad_arguments_are_errors():
    with pytest.raises(sd.SerialdynError, match=r"tip: 'nowhere' is not a body of 'test_arm'; expected one of base, hand"):
        sd.from_mjcf(ARM, tip="nowhere")
    with pytest.raises(sd.SerialdynError, match="tip: 'base'.*no hinge or slide joint|path from the world to 'base'"):
        sd.from_mjcf(ARM, tip="base")
    with pytest.raises(sd.SerialdynError, match="friction: 1 is not True or False"):
        sd.from_mjcf(ARM, tip="hand", friction=1)
    with pytest.raises(sd.SerialdynError, match="path: b'arm.xml' is not a path"):
        sd.from_mjcf(b"arm.xml")
    with pytest.raises(sd.SerialdynError, match="cannot be read"):
        sd.from_mjcf(HERE / "missing.xml")


def test_a_billion_laughs_is_refused_at_once(tmp_path):
    entities = "".join(f'<!ENTITY e{k} "{f"&e{k - 1};" * 10 if k else "lol"}">' for k in range(10))
    path = tmp_path / "laughs.xml"
    path.write_text(f'<?xml version="1.0"?><!DOCTYPE mujoco [{entities}]><mujoco model="&e9;"/>')
    start = time.perf_counter()
    with pytest.raises(sd.SerialdynError, match="declares the XML entity 'e0'"):
        sd.from_mjcf(path)
    assert time.perf_counter() - start < 1.0


# Includes: confined to the model's directory

def include_case(tmp_path, file, parts=None):
    """A model in tmp_path/model including ``file``, with ``parts`` (name -> text) beside it."""
    directory = tmp_path / "model"
    directory.mkdir(exist_ok=True)
    for name, text in (parts or {}).items():
        (directory / name).parent.mkdir(parents=True, exist_ok=True)
        (directory / name).write_text(text)
    return write(directory, f'<mujoco><include file="{file}"/><worldbody>{BODY.format("")}</worldbody></mujoco>')


@pytest.mark.parametrize("file, parts, message", [
    ("/etc/passwd", None, "not a path inside the model's directory"),
    ("../outside.xml", None, "not a path inside the model's directory"),
    ("sub/../../outside.xml", None, "not a path inside the model's directory"),
    ("C:/models/part.xml", None, "not a path inside the model's directory"),
    ("..\\outside.xml", None, "not a path inside the model's directory"),
    ("missing.xml", None, "cannot be read"),
    ("", None, "<include>: no file attribute"),
    ("part.xml", {"part.xml": "<robot/>"}, r"<include file='part.xml'>: the top element is <robot>; expected <mujoco>"),
    ("a.xml", {"a.xml": '<mujoco><include file="b.xml"/></mujoco>', "b.xml": '<mujoco><include file="a.xml"/></mujoco>'},
     "'a.xml'>: .*a.xml' is included twice"),
    ("model.xml", None, "model.xml' is included twice"),
    ("p0.xml", {f"p{k}.xml": f'<mujoco><include file="p{k + 1}.xml"/></mujoco>' for k in range(10)}, "includes nest 9 deep"),
    ("part.xml", {"part.xml": '<!DOCTYPE m [<!ENTITY a "a">]><mujoco/>'}, "part.xml: declares the XML entity 'a'"),
])
def test_includes_stay_inside_the_model_s_directory(tmp_path, file, parts, message):
    with pytest.raises(sd.SerialdynError, match=message):
        sd.from_mjcf(include_case(tmp_path, file, parts))


def test_includes_nest_at_most_max_nesting_deep_together(tmp_path):
    """Each file nests 127 deep, inside a body of the model 129 deep: too deep for the reader."""
    (tmp_path / "deep.xml").write_text("<mujoco>" + "<frame>" * 126 + "</frame>" * 126 + "</mujoco>")
    path = write(tmp_path, '<mujoco><worldbody><body><include file="deep.xml"/></body></worldbody></mujoco>')
    with pytest.raises(sd.SerialdynError, match="model.xml: <frame> is nested 129 deep with its includes"):
        sd.from_mjcf(path)


def test_an_include_cannot_follow_a_link_out_of_the_directory(tmp_path):
    (tmp_path / "secret.xml").write_text('<mujoco><worldbody><body name="x"/></worldbody></mujoco>')
    path = include_case(tmp_path, "link.xml")
    (path.parent / "link.xml").symlink_to(tmp_path / "secret.xml")
    with pytest.raises(sd.SerialdynError, match="leads out of the model's directory"):
        sd.from_mjcf(path)


def test_an_include_through_a_loop_of_links_is_an_error(tmp_path):
    path = include_case(tmp_path, "loop.xml")
    (path.parent / "loop.xml").symlink_to(path.parent / "loop.xml")
    with pytest.raises(sd.SerialdynError, match="<include file='loop.xml'>"):
        sd.from_mjcf(path)


def test_includes_in_subdirectories_are_read(tmp_path):
    path = include_case(tmp_path, "sub/part.xml", {"sub/part.xml": '<mujoco><option gravity="0 0 -1"/></mujoco>'})
    assert numeric(sd.from_mjcf(path).gravity).ravel().tolist() == [0.0, 0.0, -1.0]


# Helpers

def numeric(sx):
    return np.array(ca.DM(sx))


def write(directory, text, name="model.xml"):
    path = directory / name
    path.write_text(text)
    return path


def _copy_arm(tmp_path, edit):
    shutil.copytree(HERE, tmp_path / "mjcf")
    arm = tmp_path / "mjcf" / "arm.xml"
    arm.write_text(edit(arm.read_text()))
    return arm
