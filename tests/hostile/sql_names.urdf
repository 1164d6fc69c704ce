<?xml version="1.0"?>
<robot name="x'); DROP TABLE graph_variable; --">
  <link name="base"/>
  <link name="a'; DROP TABLE graph_variable; --"><inertial><mass value="1"/><origin xyz="0.1 0 0"/><inertia ixx="0.1" iyy="0.1" izz="0.1"/></inertial></link>
  <link name="b&quot; OR 1=1; --"><inertial><mass value="2"/><origin xyz="0.2 0 0"/><inertia ixx="0.1" iyy="0.1" izz="0.1"/></inertial></link>
  <joint name="j1'; DELETE FROM mechanism; --" type="revolute"><parent link="base"/><child link="a'; DROP TABLE graph_variable; --"/><axis xyz="0 0 1"/></joint>
  <joint name="j2 ); DROP TABLE graph_addend; --" type="revolute"><parent link="a'; DROP TABLE graph_variable; --"/><child link="b&quot; OR 1=1; --"/><origin xyz="0.5 0 0"/><axis xyz="0 1 0"/></joint>
</robot>
