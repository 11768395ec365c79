<?xml version="1.0"?>
<!--
  webviz's 5-DOF arm (base yaw, shoulder, elbow, wrist pitch, wrist roll).

  Link lengths (m), from the seed project's hardware measurements:
    l1 = 0.155 (base to shoulder), l2 = 0.099 (upper arm), l3 = 0.095 (forearm),
    l4 = 0.055 (wrist pitch to wrist roll), l5 = 0.105 (wrist roll to tool centre point).

  Every link frame is parallel to the base frame at q = 0, where the arm points straight up
  and the tool centre point is at (0, 0, l1 + l2 + l3 + l4 + l5) = (0, 0, 0.509).
  The joint axes (z, -y, +y, -y, z) reproduce the seed's standard DH table
    [theta, d, a, alpha] = [q1, l1, 0, pi/2], [q2 + pi/2, 0, l2, pi], [q3, 0, l3, pi],
                           [q4 - pi/2, 0, 0, -pi/2], [q5, l4 + l5, 0, 0]
  exactly: the tests compare this file with the DH product at thousands of configurations.

  Joint limits (rad) are the seed's; the speed limit 2*pi rad/s is the seed's joint speed limit.
  Visual geometry is primitives only (no mesh files).
-->
<robot name="webviz_arm5">
  <material name="base_grey"><color rgba="0.22 0.23 0.25 1"/></material>
  <material name="joint_grey"><color rgba="0.40 0.42 0.45 1"/></material>
  <material name="arm_orange"><color rgba="0.93 0.49 0.13 1"/></material>
  <material name="tool_dark"><color rgba="0.12 0.12 0.14 1"/></material>
  <material name="steel"><color rgba="0.72 0.74 0.77 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.03"/></geometry>
      <material name="base_grey"/>
    </visual>
  </link>

  <link name="link1">
    <visual>
      <origin xyz="0 0 0.0925" rpy="0 0 0"/>
      <geometry><cylinder radius="0.036" length="0.125"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.155" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.028" length="0.074"/></geometry>
      <material name="joint_grey"/>
    </visual>
  </link>

  <link name="link2">
    <visual>
      <origin xyz="0 0 0.0495" rpy="0 0 0"/>
      <geometry><box size="0.03 0.05 0.099"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.099" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.022" length="0.064"/></geometry>
      <material name="joint_grey"/>
    </visual>
  </link>

  <link name="link3">
    <visual>
      <origin xyz="0 0 0.0475" rpy="0 0 0"/>
      <geometry><box size="0.026 0.04 0.095"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.095" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.018" length="0.052"/></geometry>
      <material name="joint_grey"/>
    </visual>
  </link>

  <link name="link4">
    <visual>
      <origin xyz="0 0 0.0275" rpy="0 0 0"/>
      <geometry><cylinder radius="0.016" length="0.055"/></geometry>
      <material name="steel"/>
    </visual>
  </link>

  <link name="link5">
    <visual>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.021" length="0.01"/></geometry>
      <material name="joint_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.0175" rpy="0 0 0"/>
      <geometry><box size="0.064 0.022 0.015"/></geometry>
      <material name="tool_dark"/>
    </visual>
    <visual>
      <origin xyz="0.024 0 0.065" rpy="0 0 0"/>
      <geometry><box size="0.008 0.018 0.08"/></geometry>
      <material name="tool_dark"/>
    </visual>
    <visual>
      <origin xyz="-0.024 0 0.065" rpy="0 0 0"/>
      <geometry><box size="0.008 0.018 0.08"/></geometry>
      <material name="tool_dark"/>
    </visual>
  </link>

  <!-- the tool centre point, between the fingertips -->
  <link name="tool"/>

  <joint name="base_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" velocity="6.283185307179586" effort="10"/>
  </joint>

  <joint name="shoulder" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.155" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.0471975511965976" upper="3.141592653589793" velocity="6.283185307179586" effort="10"/>
  </joint>

  <joint name="elbow" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.099" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8797932657906435" upper="2.356194490192345" velocity="6.283185307179586" effort="10"/>
  </joint>

  <joint name="wrist_pitch" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.095" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.8797932657906435" upper="2.8797932657906435" velocity="6.283185307179586" effort="10"/>
  </joint>

  <joint name="wrist_roll" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.055" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" velocity="6.283185307179586" effort="10"/>
  </joint>

  <joint name="tool_fixed" type="fixed">
    <parent link="link5"/>
    <child link="tool"/>
    <origin xyz="0 0 0.105" rpy="0 0 0"/>
  </joint>
</robot>
