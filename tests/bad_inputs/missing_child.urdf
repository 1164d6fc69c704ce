<?xml version="1.0"?>
<robot name="bad">
  <link name="base"></link>
  <joint name="j1" type="revolute"><parent link="base"/></joint>
</robot>
