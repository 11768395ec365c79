<?xml version="1.0"?>
<!-- A small 4-joint SCARA-style test arm: two revolute joints about vertical axes, a
     prismatic quill that moves the tool down, and a tool roll. Primitives only; a zero velocity
     limit on the quill (webviz's default applies). -->
<robot name="scara4_prismatic">
  <link name="base"><visual><geometry><cylinder radius="0.08" length="0.4"/></geometry></visual></link>
  <link name="arm1"><visual><geometry><box size="0.3 0.06 0.04"/></geometry></visual></link>
  <link name="arm2"><visual><geometry><box size="0.25 0.05 0.04"/></geometry></visual></link>
  <link name="quill"><visual><geometry><cylinder radius="0.015" length="0.3"/></geometry></visual></link>
  <link name="flange"><visual><geometry><cylinder radius="0.03" length="0.02"/></geometry></visual></link>
  <link name="tcp"/>

  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm1"/>
    <origin xyz="0 0 0.45" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="3.0"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="arm1"/><child link="arm2"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="10" velocity="3.0"/>
  </joint>
  <joint name="quill" type="prismatic">
    <parent link="arm2"/><child link="quill"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/><axis xyz="0 0 -1"/>
    <limit lower="0.0" upper="0.3" effort="10" velocity="0"/>
  </joint>
  <joint name="roll" type="revolute">
    <parent link="quill"/><child link="flange"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="5" velocity="4.0"/>
  </joint>
  <joint name="tcp_joint" type="fixed">
    <parent link="flange"/><child link="tcp"/>
    <origin xyz="0 0 -0.04" rpy="3.141592653589793 0 0"/>
  </joint>
</robot>
