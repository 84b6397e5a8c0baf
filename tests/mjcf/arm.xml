<!-- A test arm with every feature serialdyn reads: angles in degrees (MuJoCo's default,
     no <compiler angle>), every orientation form (euler, axisangle, xyaxes in a <frame>,
     zaxis, quat), hinge joints off the body origin with reference angles, a joint in a
     <frame>, a slide joint with a reference, two joints in one body, default classes with
     childclass, includes (defaults at the top, the gripper inside a body), inertia from
     geoms where a body has no <inertial> (capsule by fromto, sphere by mass, box by
     density, ellipsoid, cylinder; a geom outside inertiagrouprange), a full inertia, and a
     gripper branch whose two finger joints an equality constraint couples. -->
<mujoco model="test_arm">
  <compiler inertiagrouprange="0 3"/>
  <option gravity="0.3 -0.2 -9.7" timestep="0.001"/>
  <include file="parts/defaults.xml"/>
  <worldbody>
    <geom type="plane" size="1 1 0.1"/>
    <light pos="0 0 2"/>
    <body name="base" pos="0 0 0.1">
      <geom type="cylinder" size="0.1 0.05"/>
      <body name="link1" pos="0 0 0.1" euler="5 -10 30" childclass="arm">
        <joint name="j1" pos="0.01 -0.02 0.03" ref="20"/>
        <geom type="capsule" fromto="0 0 0 0 0.05 0.3" size="0.04"/>
        <geom type="sphere" pos="0.02 0 0.1" size="0.05" mass="0.7"/>
        <site name="marker" pos="0 0 0.1"/>
        <body name="link2" pos="0 0.05 0.3" axisangle="1 1 0 60">
          <joint name="j2" axis="0 1 0" class="stiff"/>
          <inertial pos="0.01 0.1 0.02" quat="0.9 0.1 -0.2 0.3" mass="1.5" diaginertia="0.02 0.03 0.015"/>
          <frame pos="0 0.3 0" xyaxes="0 1 0 -1 0.1 0">
            <body name="link3" zaxis="0.2 0.3 1">
              <joint name="j3" type="slide" axis="1 0.5 0" ref="0.05"/>
              <joint name="j4" axis="0 0 1" pos="0.05 0 0.02" ref="-15"/>
              <inertial pos="0 0 0.1" mass="0.8" fullinertia="0.01 0.012 0.008 0.001 -0.0005 0.0002"/>
              <body name="link4" pos="0 0 0.2" quat="0.7 0.1 0.7 0">
                <frame pos="0.01 0 0" euler="0 30 0">
                  <joint name="j5" axis="1 0 0" pos="0 0.01 0"/>
                </frame>
                <geom type="box" size="0.03 0.04 0.05" quat="1 0.2 0 0" density="2000"/>
                <geom type="ellipsoid" size="0.02 0.03 0.04" pos="0 0 0.05" euler="10 20 30"/>
                <geom type="sphere" size="0.5" group="4"/>
                <include file="parts/gripper.xml"/>
              </body>
            </body>
          </frame>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint joint1="left_slide" joint2="right_slide"/>
  </equality>
  <contact>
    <exclude body1="link1" body2="link2"/>
  </contact>
  <actuator>
    <motor joint="j1" gear="50"/>
    <position joint="j2" kp="100"/>
  </actuator>
  <sensor>
    <jointpos joint="j1"/>
  </sensor>
</mujoco>
