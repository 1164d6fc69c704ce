<?xml version="1.0"?>
<robot name="r">
  <link name="base"/>
  <link name="a"><inertial><mass value="1e300"/><inertia ixx="1e300" iyy="1e300" izz="1e300"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/></joint>
</robot>
