<?xml version="1.0"?>
<!-- A 7-DOF arm in the style of the KUKA LBR iiwa 14 R820: joint origins and inertial
     values follow the public iiwa14 description (drake / iiwa_stack), rounded; no meshes.
     The flange and the tool are attached by fixed joints and are merged into link 7 on input
     (robosym and Pinocchio both do this). -->
<robot name="arm7">
  <link name="link_0">
    <inertial>
      <origin xyz="-0.1 0 0.07" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.03"/>
    </inertial>
  </link>
  <link name="link_1">
    <inertial>
      <origin xyz="0 -0.03 0.12" rpy="0 0 0"/>
      <mass value="3.4525"/>
      <inertia ixx="0.02183" ixy="0" ixz="0" iyy="0.007703" iyz="-0.003887" izz="0.02083"/>
    </inertial>
  </link>
  <link name="link_2">
    <inertial>
      <origin xyz="0.0003 0.059 0.042" rpy="0 0 0"/>
      <mass value="3.4821"/>
      <inertia ixx="0.02076" ixy="0" ixz="-0.003626" iyy="0.02179" iyz="0" izz="0.00779"/>
    </inertial>
  </link>
  <link name="link_3">
    <inertial>
      <origin xyz="0 0.03 0.13" rpy="0 0 0"/>
      <mass value="4.05623"/>
      <inertia ixx="0.03204" ixy="0" ixz="0" iyy="0.00972" iyz="0.006227" izz="0.03042"/>
    </inertial>
  </link>
  <link name="link_4">
    <inertial>
      <origin xyz="0 0.067 0.034" rpy="0 0 0"/>
      <mass value="3.4822"/>
      <inertia ixx="0.02178" ixy="0" ixz="0" iyy="0.02075" iyz="-0.003625" izz="0.007785"/>
    </inertial>
  </link>
  <link name="link_5">
    <inertial>
      <origin xyz="0.0001 0.021 0.076" rpy="0 0 0"/>
      <mass value="2.1633"/>
      <inertia ixx="0.01287" ixy="0" ixz="0" iyy="0.005708" iyz="-0.003946" izz="0.01112"/>
    </inertial>
  </link>
  <link name="link_6">
    <inertial>
      <origin xyz="0 0.0006 0.0004" rpy="0 0 0"/>
      <mass value="2.3466"/>
      <inertia ixx="0.006509" ixy="0" ixz="0" iyy="0.006259" iyz="0.00031891" izz="0.004527"/>
    </inertial>
  </link>
  <link name="link_7">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.3129"/>
      <inertia ixx="0.01464" ixy="0.0005912" ixz="0" iyy="0.01465" iyz="0" izz="0.002872"/>
    </inertial>
  </link>
  <link name="flange">
    <inertial>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.00018"/>
    </inertial>
  </link>
  <link name="tool">
    <inertial>
      <origin xyz="0.01 -0.005 0.06" rpy="0.3 0 0.5"/>
      <mass value="0.9"/>
      <inertia ixx="0.003" ixy="0.0002" ixz="0" iyy="0.0025" iyz="0" izz="0.0012"/>
    </inertial>
  </link>
  <link name="tool_tip"/>

  <joint name="joint_1" type="revolute">
    <parent link="link_0"/> <child link="link_1"/>
    <origin xyz="0 0 0.1575" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="320" velocity="1.483"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/> <child link="link_2"/>
    <origin xyz="0 0 0.2025" rpy="1.5707963267948966 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.094" upper="2.094" effort="320" velocity="1.483"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/> <child link="link_3"/>
    <origin xyz="0 0.2045 0" rpy="1.5707963267948966 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="176" velocity="1.745"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/> <child link="link_4"/>
    <origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.094" upper="2.094" effort="176" velocity="1.309"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <parent link="link_4"/> <child link="link_5"/>
    <origin xyz="0 0.1845 0" rpy="-1.5707963267948966 3.141592653589793 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="110" velocity="2.269"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <parent link="link_5"/> <child link="link_6"/>
    <origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.094" upper="2.094" effort="40" velocity="2.356"/>
  </joint>
  <joint name="joint_7" type="revolute">
    <parent link="link_6"/> <child link="link_7"/>
    <origin xyz="0 0.081 0" rpy="-1.5707963267948966 3.141592653589793 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.054" upper="3.054" effort="40" velocity="2.356"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="link_7"/> <child link="flange"/>
    <origin xyz="0 0 0.045" rpy="0 0 0"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="flange"/> <child link="tool"/>
    <origin xyz="0 0 0.01" rpy="0 0 0.7853981633974483"/>
  </joint>
  <joint name="tool_tip_joint" type="fixed">
    <parent link="tool"/> <child link="tool_tip"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/>
  </joint>
</robot>
