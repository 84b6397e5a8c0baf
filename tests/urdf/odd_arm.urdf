<?xml version="1.0"?>
<!-- A 4-joint arm with every odd feature serialdyn's URDF import must handle: unaligned,
     negative and non-unit axes; rpy origins, right angles and not; inertial origins with rpy;
     full inertia tensors; a link without <inertial> in the middle; fixed joints in the
     middle and in a row; a continuous and a prismatic joint; branches to lock (off the base,
     off a middle link, and beyond the tip, nested). The chain is base -> l4. -->
<robot name="odd_arm">
  <link name="base"/>
  <link name="mount">
    <inertial><mass value="9.0"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="mount_joint" type="fixed">
    <parent link="base"/><child link="mount"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.1 0.2 0.3"/>
  </joint>

  <link name="other">
    <inertial><mass value="2.0"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="other_joint" type="revolute">
    <parent link="base"/><child link="other"/>
    <origin xyz="1 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>

  <link name="l1">
    <inertial>
      <origin xyz="0.05 0.02 -0.1" rpy="0.4 -0.3 1.2"/>
      <mass value="3.2"/>
      <inertia ixx="0.031" iyy="0.027" izz="0.012" ixy="0.002" ixz="-0.003" iyz="0.001"/>
    </inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="mount"/><child link="l1"/>
    <origin xyz="0 0 0.25" rpy="0.3 -0.2 0.5"/>
    <axis xyz="0 0 -3"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>
    <dynamics damping="0.4" friction="0.2"/>
  </joint>

  <link name="l1b">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.004" iyy="0.003" izz="0.002" ixy="0.0005" ixz="0" iyz="-0.0004"/>
    </inertial>
  </link>
  <joint name="j1_fixed" type="fixed">
    <parent link="l1"/><child link="l1b"/>
    <origin xyz="0.2 0.0 0.1" rpy="1.5707963267948966 0 -1.5707963267948966"/>
  </joint>

  <link name="l2"/>
  <joint name="j2" type="continuous">
    <parent link="l1b"/><child link="l2"/>
    <origin xyz="0 0.3 0" rpy="0 0 0.7"/>
    <axis xyz="1 2 -2"/>
    <dynamics damping="0.1"/>
  </joint>

  <link name="l3">
    <inertial>
      <origin xyz="0 0.1 0.02" rpy="-0.5 0.1 0.2"/>
      <mass value="1.9"/>
      <inertia ixx="0.02" iyy="0.018" izz="0.01" ixy="-0.001" ixz="0.002" iyz="0.0015"/>
    </inertial>
  </link>
  <joint name="j3" type="prismatic">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="0.05 0.1 0.2" rpy="3.141592653589793 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.5" upper="0.5" effort="100" velocity="1"/>
  </joint>

  <link name="side">
    <inertial>
      <origin xyz="0.03 0 0" rpy="0.2 0.1 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.002" iyy="0.003" izz="0.0025" ixy="0.0001" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="side_joint" type="revolute">
    <parent link="l3"/><child link="side"/>
    <origin xyz="0 0 0.1" rpy="0 0.6 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>

  <link name="l3b">
    <inertial><mass value="0.3"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="j3_fixed_a" type="fixed">
    <parent link="l3"/><child link="l3b"/>
    <origin xyz="0 0.2 0" rpy="0 0 1.5707963267948966"/>
  </joint>
  <link name="l3c">
    <inertial>
      <origin xyz="0.01 0.02 0.03"/>
      <mass value="0.4"/>
      <inertia ixx="0.002" iyy="0.002" izz="0.001" ixy="0" ixz="0.0002" iyz="0"/>
    </inertial>
  </link>
  <joint name="j3_fixed_b" type="fixed">
    <parent link="l3b"/><child link="l3c"/>
    <origin xyz="0.1 0 0" rpy="0.25 0 0"/>
  </joint>

  <link name="l4">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0.1 0.2 0.3"/>
      <mass value="0.8"/>
      <inertia ixx="0.003" iyy="0.004" izz="0.002" ixy="0.0003" ixz="0.0001" iyz="-0.0002"/>
    </inertial>
  </link>
  <joint name="j4" type="revolute">
    <parent link="l3c"/><child link="l4"/>
    <origin xyz="0 0 0.15" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0.6 0 0.8"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>
  </joint>

  <link name="tool">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.25"/><inertia ixx="0.0004" iyy="0.0004" izz="0.0002" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="l4"/><child link="tool"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.5"/>
  </joint>
  <link name="finger">
    <inertial><origin xyz="0.02 0 0"/><mass value="0.1"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="finger_joint" type="revolute">
    <parent link="tool"/><child link="finger"/>
    <origin xyz="0.03 0 0.02" rpy="0 0 1.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="fingertip">
    <inertial><mass value="0.05"/><inertia ixx="0.00002" iyy="0.00002" izz="0.00001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="fingertip_joint" type="prismatic">
    <parent link="finger"/><child link="fingertip"/>
    <origin xyz="0.04 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.02" effort="1" velocity="1"/>
  </joint>
</robot>
