<?xml version="1.0"?>
<!-- A small 6-joint test arm: continuous base, wrist roll and flange joints, one wrist axis
     that is not a principal axis, a fixed tool frame, and a one-finger gripper with a mimic
     jaw off the arm's chain. Primitives only. -->
<robot name="arm6_continuous">
  <link name="base"><visual><geometry><cylinder radius="0.06" length="0.04"/></geometry></visual></link>
  <link name="link1"><visual><geometry><cylinder radius="0.04" length="0.1"/></geometry></visual></link>
  <link name="link2"><visual><geometry><box size="0.04 0.04 0.3"/></geometry></visual></link>
  <link name="link3"><visual><geometry><box size="0.03 0.03 0.25"/></geometry></visual></link>
  <link name="link4"><visual><geometry><sphere radius="0.03"/></geometry></visual></link>
  <link name="link5"><visual><geometry><sphere radius="0.025"/></geometry></visual></link>
  <link name="link6"><visual><geometry><cylinder radius="0.02" length="0.02"/></geometry></visual></link>
  <link name="tool0"/>
  <link name="finger"><visual><geometry><box size="0.01 0.01 0.04"/></geometry></visual></link>
  <link name="jaw"><visual><geometry><box size="0.01 0.01 0.04"/></geometry></visual></link>

  <joint name="base_turn" type="continuous">
    <parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit effort="10" velocity="2.0"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0.05 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="1.5"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0 -0.05 0.3" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="10" velocity="1.5"/>
  </joint>
  <joint name="forearm_roll" type="continuous">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0.02 0 0.25" rpy="0 0 0.3"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="wrist_bend" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0 0 0.05" rpy="0.2 0 0"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-2.0" upper="2.0" effort="5" velocity="3.0"/>
  </joint>
  <joint name="flange" type="continuous">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/><axis xyz="0 0 -1"/>
    <limit effort="5" velocity="3.0"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="link6"/><child link="tool0"/>
    <origin xyz="0 0 0.05" rpy="0 1.5707963267948966 0"/>
  </joint>
  <joint name="finger_joint" type="prismatic">
    <parent link="link6"/><child link="finger"/>
    <origin xyz="0.01 0 0.02" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="0.0" upper="0.03" effort="5" velocity="0.1"/>
  </joint>
  <joint name="jaw_joint" type="prismatic">
    <parent link="link6"/><child link="jaw"/>
    <origin xyz="-0.01 0 0.02" rpy="0 0 0"/><axis xyz="-1 0 0"/>
    <limit lower="0.0" upper="0.03" effort="5" velocity="0.1"/>
    <mimic joint="finger_joint" multiplier="1" offset="0.005"/>
  </joint>
</robot>
