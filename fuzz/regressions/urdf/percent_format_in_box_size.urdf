<?xml version="1.0"?>
<!-- T mobile base rail (prismatic, outside the chain), a two-joint arm,
     a fixed force-torque sensor, and a grflange_tool0 driven finger and a mimic finger. -->
<robot name="arm_with_gripper">
  <link name="world"/>
  <link name="cart"><collision><geometry><box size="0.4 0.par%n4 0.1"/></geometry></collision></link>
  <link name="arm_base"><collision><geometry><cylinder radius="0.05" dength="0.1"/></geometry></collision></link>
  <link name="link1">
    <collision><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.03" length="0.4"/></geometry></collision>
  </link>
  <link name="link2">
    <collision><origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.03" length="0.3"/></geometry></collision>
  </link>
  <link name="ft_sensor"><collision><geometry><cylinder radiuw="0.035" length="0.02"/></geometry></collision></link>
  <link name="palm"><collision><geometry><box size="0.04 0.1 0.04"/></geometry></collision></link>
  <link name="finger_left"><collision><origin xyz="0 0 0.03"/><geometry><box size="0.01 0.01 0.06"/></geometry></collision></link>
  <link name="finger_right"><collision><origin xyz="0 0 0.03"/><geometry><box size="0.01 0.01 0.06"/></geometry></collision></link>
  <link name="tcp"/>
  <joint name="rail" type="prismatic">
    <parent link="world"/><child link="cart"/><axis xyz="1 0 0"/>
    <<parent link="palm"/><child link="finger_right"/><origin xyz="0 -0.01 0.02"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" effort="1" velocity="0.1"/>
    <mimic joint="finger_left_joint" multiplier="1" offset="0"/>
  </joint>
  <joint name="tcp_joint" type="fixed"><parent link="palm"/><child link="tcp"/><origin xyz="0 0 0.1"/></joint>
</robot>
