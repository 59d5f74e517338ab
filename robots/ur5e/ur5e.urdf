<?xml version="1.0"?>
<!-- fmp's own UR5e description, written from the public DH parameters
     (d1=0.1625, a2=-0.425, a3=-0.3922, d4=0.1333, d5=0.0997, d6=0.0996 m). Link frames are the standard
     DH frames, so FK equals the DH product. Collision geometry is the project's own: cylinders
     sized to the links, plus a tool volume on tool0 (folded into wrist_3_link). -->
<robot name="ur5e">
  <link name="base_link">
    <collision>
      <origin xyz="0.0000 0.0000 0.0450" rpy="0.000000 0.000000 0.000000"/>
      <geometry><cylinder radius="0.076" length="0.09"/></geometry>
    </collision>
  </link>
  <link name="shoulder_link">
    <collision>
      <origin xyz="0.0000 0.0000 0.0850" rpy="0.000000 0.000000 0.000000"/>
      <geometry><cylinder radius="0.065" length="0.11"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.0000 -0.0300 0.1625" rpy="1.570796 0.000000 0.000000"/>
      <geometry><cylinder radius="0.065" length="0.15"/></geometry>
    </collision>
  </link>
  <link name="upper_arm_link">
    <collision>
      <origin xyz="-0.2125 0.0000 0.1380" rpy="0.000000 1.570796 0.000000"/>
      <geometry><cylinder radius="0.054" length="0.33"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.4250 0.0000 0.0750" rpy="0.000000 0.000000 0.000000"/>
      <geometry><cylinder radius="0.06" length="0.14"/></geometry>
    </collision>
  </link>
  <link name="forearm_link">
    <collision>
      <origin xyz="-0.1911 0.0000 0.0050" rpy="0.000000 1.570796 0.000000"/>
      <geometry><cylinder radius="0.045" length="0.29"/></geometry>
    </collision>
  </link>
  <link name="wrist_1_link">
    <collision>
      <origin xyz="0.0000 0.0000 0.0650" rpy="0.000000 0.000000 0.000000"/>
      <geometry><cylinder radius="0.045" length="0.16"/></geometry>
    </collision>
  </link>
  <link name="wrist_2_link">
    <collision>
      <origin xyz="0.0000 0.0000 0.0400" rpy="0.000000 0.000000 0.000000"/>
      <geometry><cylinder radius="0.045" length="0.13"/></geometry>
    </collision>
  </link>
  <link name="wrist_3_link">
    <collision>
      <origin xyz="0.0000 0.0000 0.0300" rpy="0.000000 0.000000 0.000000"/>
      <geometry><cylinder radius="0.045" length="0.09"/></geometry>
    </collision>
  </link>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0.000000000000000 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.141592653589793"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0.1625" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.141592653589793"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0.000000000000000 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.141592653589793"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.3922 0 0" rpy="0.000000000000000 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0 0.1333" rpy="1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.0997" rpy="-1.570796326794897 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <link name="flange"/>
  <joint name="wrist_3_flange" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0.0996" rpy="0 0 0"/>
  </joint>
  <link name="tool0">
    <collision>
      <origin xyz="0.0000 0.0000 0.0300" rpy="0.000000 0.000000 0.000000"/>
      <geometry><cylinder radius="0.04" length="0.06"/></geometry>
    </collision>
  </link>
  <joint name="flange_tool0" type="fixed">
    <parent link="flange"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
