<?xml version="1.0"?>
<!-- fmp's own Franka Panda, written from Franka's published kinematics (modified DH, Craig's
     convention: a/d/alpha of joints 1-7 and the flange, d1=0.333, d3=0.316, a4=0.0825,
     a5=-0.0825, d5=0.384, a7=0.088, d_flange=0.107 m) and joint limits. Link frames are the DH
     frames, so FK equals the DH product. Collision geometry is fmp's own: cylinders, boxes, no
     meshes; the hand's fingers are fixed, open (0.04 m each). See README.md. -->
<robot name="panda">
  <link name="panda_link0">
    <collision>
      <origin xyz="-0.02 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.14"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.09 0 0.035" rpy="0 0 0"/>
      <geometry><box size="0.1 0.15 0.07"/></geometry>
    </collision>
  </link>
  <link name="panda_link1">
    <collision>
      <origin xyz="0 0 -0.095" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.19"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.07" length="0.14"/></geometry>
    </collision>
  </link>
  <link name="panda_link2">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.14"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.1 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.07" length="0.2"/></geometry>
    </collision>
  </link>
  <link name="panda_link3">
    <collision>
      <origin xyz="0 0 -0.065" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.13"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.065" length="0.13"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.04 0 -0.01" rpy="0 0 0"/>
      <geometry><box size="0.08 0.1 0.1"/></geometry>
    </collision>
  </link>
  <link name="panda_link4">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.13"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.04 0.07 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.1"/></geometry>
    </collision>
  </link>
  <link name="panda_link5">
    <collision>
      <origin xyz="0 0 -0.16" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.2"/></geometry>
    </collision>
  </link>
  <link name="panda_link6">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.044 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.088"/></geometry>
    </collision>
  </link>
  <link name="panda_link7">
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
    </collision>
  </link>
  <link name="panda_link8"></link>
  <link name="panda_hand">
    <collision>
      <origin xyz="0 0 0.029" rpy="0 0 0"/>
      <geometry><box size="0.065 0.21 0.058"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.01"/></geometry>
    </collision>
  </link>
  <link name="panda_leftfinger">
    <collision>
      <origin xyz="0 0.01 0.026" rpy="0 0 0"/>
      <geometry><box size="0.022 0.02 0.052"/></geometry>
    </collision>
  </link>
  <link name="panda_rightfinger">
    <collision>
      <origin xyz="0 0.01 0.026" rpy="0 0 0"/>
      <geometry><box size="0.022 0.02 0.052"/></geometry>
    </collision>
  </link>
  <link name="panda_hand_tcp"></link>
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.175"/>
  </joint>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.175"/>
  </joint>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.61"/>
  </joint>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/>
  </joint>
  <joint name="panda_finger_joint1" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_leftfinger"/>
    <origin xyz="0 0.04 0.0584" rpy="0 0 0"/>
  </joint>
  <joint name="panda_finger_joint2" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_rightfinger"/>
    <origin xyz="0 -0.04 0.0584" rpy="0 0 3.141592653589793"/>
  </joint>
  <joint name="panda_hand_tcp_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_hand_tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
  </joint>
</robot>
