<?xml version="1.0"?>
<robot name="bad">
  <link name="base"></link>
  <link name="a"></link>
  <link name="b"></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="j9" multiplier="1"/></joint>
</robot>
