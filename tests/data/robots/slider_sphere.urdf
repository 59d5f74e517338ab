<?xml version="1.0"?>
<!-- Test robot: a sphere (r = 0.1 m) carried along x by a prismatic joint, then a revolute
     joint about z carrying a 0.2 x 0.1 x 0.1 box whose centre sits 0.5 m out along x. -->
<robot name="slider_sphere">
  <link name="base"/>
  <link name="carriage">
    <collision><geometry><sphere radius="0.1"/></geometry></collision>
  </link>
  <link name="arm">
    <collision>
      <origin xyz="0.5 0 0"/>
      <geometry><box size="0.2 0.1 0.1"/></geometry>
    </collision>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="base"/><child link="carriage"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="turn" type="continuous">
    <parent link="carriage"/><child link="arm"/>
    <origin xyz="0 0 1"/>
    <axis xyz="0 0 1"/>
  </joint>
</robot>
