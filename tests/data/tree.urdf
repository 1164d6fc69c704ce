<?xml version="1.0"?>
<!-- Test tree: a torso with two arms.  A fixed joint (a wrist adapter plate) sits in the
     middle of the left arm, with a moving joint below it; the joints are listed in the file
     in an order that differs from Pinocchio's (by joint name, depth first), and the right
     arm has a prismatic joint and an unaligned revolute axis.  Links without <inertial>
     have zero mass. -->
<robot name="tree">
  <link name="world_base"/>
  <link name="torso">
    <inertial><origin xyz="0 0 0.3" rpy="0 0 0"/><mass value="12"/>
      <inertia ixx="0.3" ixy="0" ixz="0" iyy="0.28" iyz="0" izz="0.1"/></inertial>
  </link>
  <link name="l_upper"><inertial><origin xyz="0 0.02 -0.12"/><mass value="2"/>
      <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.021" iyz="0.002" izz="0.004"/></inertial></link>
  <link name="l_plate"><inertial><origin xyz="0.01 0 -0.01" rpy="0.2 0.1 0"/><mass value="0.7"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.004"/></inertial></link>
  <link name="l_fore"><inertial><origin xyz="0 0 -0.1"/><mass value="1.2"/>
      <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.001"/></inertial></link>
  <link name="r_upper"><inertial><origin xyz="0 -0.02 -0.12"/><mass value="2"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.004"/></inertial></link>
  <link name="r_slide"><inertial><origin xyz="0 0 -0.05"/><mass value="0.8"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.0005"/></inertial></link>
  <link name="r_hand"><inertial><origin xyz="0 0 -0.04"/><mass value="0.4"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0002"/></inertial></link>
  <link name="head"/>

  <joint name="waist" type="continuous">
    <parent link="world_base"/><child link="torso"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="r_shoulder" type="revolute">
    <parent link="torso"/><child link="r_upper"/>
    <origin xyz="0 -0.2 0.45" rpy="0.1 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="2"/>
  </joint>
  <joint name="r_extend" type="prismatic">
    <parent link="r_upper"/><child link="r_slide"/>
    <origin xyz="0 0 -0.25"/><axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.1" effort="50" velocity="0.5"/>
  </joint>
  <joint name="r_wrist" type="revolute">
    <parent link="r_slide"/><child link="r_hand"/>
    <origin xyz="0 0 -0.1"/><axis xyz="0.6 0 0.8"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/>
  </joint>
  <joint name="l_shoulder" type="revolute">
    <parent link="torso"/><child link="l_upper"/>
    <origin xyz="0 0.2 0.45" rpy="-0.1 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="2"/>
  </joint>
  <joint name="l_plate_mount" type="fixed">
    <parent link="l_upper"/><child link="l_plate"/>
    <origin xyz="0 0 -0.28" rpy="0 0.3 0.2"/>
  </joint>
  <joint name="l_elbow" type="revolute">
    <parent link="l_plate"/><child link="l_fore"/>
    <origin xyz="0 0 -0.02"/><axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="30" velocity="2"/>
  </joint>
  <joint name="neck" type="revolute">
    <parent link="torso"/><child link="head"/>
    <origin xyz="0 0 0.6"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="5" velocity="2"/>
  </joint>
</robot>
