<?xml version="1.0"?>
<!-- Test robot: a tree. A mobile base rail (prismatic, outside the chain), a two-joint arm,
     a fixed force-torque sensor, and a gripper with a driven finger and a mimic finger. -->
<robot name="arm_with_gripper">
  <link name="world"/>
  <link name="cart"><collision><geometry><box size="0.4 0.4 0.1"/></geometry></collision></link>
  <link name="arm_base"><collision><geometry><cylinder radius="0.05" length="0.1"/></geometry></collision></link>
  <link name="link1">
    <collision><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.03" length="0.4"/></geometry></collision>
  </link>
  <link name="link2">
    <collision><origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.03" length="0.3"/></geometry></collision>
  </link>
  <link name="ft_sensor"><collision><geometry><cylinder radius="0.035" length="0.02"/></geometry></collision></link>
  <link name="palm"><collision><geometry><box size="0.04 0.1 0.04"/></geometry></collision></link>
  <link name="finger_left"><collision><origin xyz="0 0 0.03"/><geometry><box size="0.01 0.01 0.06"/></geometry></collision></link>
  <link name="finger_right"><collision><origin xyz="0 0 0.03"/><geometry><box size="0.01 0.01 0.06"/></geometry></collision></link>
  <link name="tcp"/>
  <joint name="rail" type="prismatic">
    <parent link="world"/><child link="cart"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="cart_mount" type="fixed"><parent link="cart"/><child link="arm_base"/><origin xyz="0 0 0.1"/></joint>
  <joint name="j1" type="revolute">
    <parent link="arm_base"/><child link="link1"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="2"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="link1"/><child link="link2"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="2"/>
  </joint>
  <joint name="sensor_mount" type="fixed"><parent link="link2"/><child link="ft_sensor"/><origin xyz="0.4 0 0" rpy="0 1.5707963267948966 0"/></joint>
  <joint name="palm_mount" type="fixed"><parent link="ft_sensor"/><child link="palm"/><origin xyz="0 0 0.03"/></joint>
  <joint name="finger_left_joint" type="prismatic">
    <parent link="palm"/><child link="finger_left"/><origin xyz="0 0.01 0.02"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="1" velocity="0.1"/>
  </joint>
  <joint name="finger_right_joint" type="prismatic">
    <parent link="palm"/><child link="finger_right"/><origin xyz="0 -0.01 0.02"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" effort="1" velocity="0.1"/>
    <mimic joint="finger_left_joint" multiplier="1" offset="0"/>
  </joint>
  <joint name="tcp_joint" type="fixed"><parent link="palm"/><child link="tcp"/><origin xyz="0 0 0.1"/></joint>
</robot>
