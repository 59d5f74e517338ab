<?xml vers_link). -->
<robot name="ur2e">
  <link name="base_link">
  wrist_1_link">
    <collision>
 .00°0 0.00<?xml version="1.0"?>
<!-- fmist_3_link). -->
<robot name="ur2e">
  <link name="base_link">
    <collision>
  .4µ0" rpy="0.00p000 0.  </collision>me="ur2e">
  <link name="base_link">
  CCCCCCCCCCClision>
 me="wrist_1_link">0
    <collision>
 .00°0 0.00t_3_link). -->
<robot name="r2e">
  \\\\\\\\\\\\\\\\\\\\\\parent\\\\\\\\\\\c\\\\\\\\<link name="base_link">
    <collision>
      <origin Axyz="0.4µ0" rpy="0300p000"/>
    0lision>link). -->
<robot name="ur2e">
  <link name="base_link">
    <collision>
  .4µ0" rpy="0.00p000 0.000000 ollision   </collision>me="ur2e <link name="base_link">
  CCCCCCCCCCCCCCCCCCCCCCCCC  <collision>
 0 0.000000"/>
      <geometry>Äœ†“–‘›r radius="0.065" ler radius="0.065" length="0.15"/></geometry>
    </collision>
 me="wrist_1_li.k">0
    <collision>
 .00°0 0.00t_3_link). -->
<robot name="ur2e">
  \\\\\\\\\\\\\mume lded into w×ist_3_link). -->
<<?xmlp's own UR5e descrnd a mimic finger. -->
<robot name="arm_with_gripper">
  <link name="world"/>
  <link name="cart"><collision><geometry><box s="0."/></geometry></collision></link>
  <link name="arm_base"><collision><geometry><cylinder radius="0.05" dength="0.1"/></geometry></collision></link>
  <link name="link1">
    <collision><origin xyz="57079632679466 0"/><geometryrobot name="ur2e">
  <link name="base_link">
   st_1_link">
    <collision>collision>
 .00py="0.<?xml vesiose-->
<robot name="arÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿ><mylé