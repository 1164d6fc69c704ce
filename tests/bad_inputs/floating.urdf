<?xml version="1.0"?>
<robot name="bad">
  <link name="base"></link>
  <link name="body"></link>
  <joint name="free" type="floating"><parent link="base"/><child link="body"/></joint>
</robot>
