<?xml version="1.0"?>
<!-- feeder5: the planar 5-DOF redundant feeder of a tandem press line (kinetime, DOMAIN.md).
     Planar in the world x-z plane (x downstream, z up). D prismatic, R revolute; D4 and R6 are the
     redundant joints. Tool point: p = (0, D1) + (1.20 + D4) u(R2) + 1.00 u(R2 + R5) + 0.25 u(R2 + R5 + R6)
     with u(a) = (cos a, sin a) in (x, z). The tool frame's world pitch (rotation about +y) is
     -(R2 + R5 + R6). The column stands behind the arm's plane (y = -0.55). -->
<robot name="feeder5">
  <link name="base_link">
    <inertial>
      <origin xyz="0 -0.55 1.8" rpy="0 0 0"/>
      <mass value="900"/>
      <inertia ixx="990.7500" ixy="0" ixz="0" iyy="990.7500" iyz="0" izz="37.5000"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.55 1.8" rpy="0 0 0"/>
      <geometry><box size="0.5 0.5 3.6"/></geometry>
      <material name="grey"><color rgba="0.55 0.57 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 -0.55 1.8" rpy="0 0 0"/>
      <geometry><box size="0.5 0.5 3.6"/></geometry>
    </collision>
  </link>
  <link name="carriage">
    <inertial>
      <origin xyz="0 -0.3 0" rpy="0 0 0"/>
      <mass value="150"/>
      <inertia ixx="7.6250" ixy="0" ixz="0" iyy="6.2500" iyz="0" izz="7.6250"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.3 0" rpy="0 0 0"/>
      <geometry><box size="0.5 0.6 0.5"/></geometry>
      <material name="dark"><color rgba="0.2 0.2 0.22 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 -0.3 0" rpy="0 0 0"/>
      <geometry><box size="0.5 0.6 0.5"/></geometry>
    </collision>
  </link>
  <link name="boom">
    <inertial>
      <origin xyz="0.6 0 0" rpy="0 0 0"/>
      <mass value="120"/>
      <inertia ixx="0.9680" ixy="0" ixz="0" iyy="20.0840" iyz="0" izz="20.0840"/>
    </inertial>
    <visual>
      <origin xyz="0.6 0 0" rpy="0 0 0"/>
      <geometry><box size="1.4 0.22 0.22"/></geometry>
      <material name="orange"><color rgba="0.95 0.45 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.6 0 0" rpy="0 0 0"/>
      <geometry><box size="1.4 0.22 0.22"/></geometry>
    </collision>
  </link>
  <link name="boom_ext">
    <inertial>
      <origin xyz="-0.5 0 0" rpy="0 0 0"/>
      <mass value="60"/>
      <inertia ixx="0.2560" ixy="0" ixz="0" iyy="7.3280" iyz="0" izz="7.3280"/>
    </inertial>
    <visual>
      <origin xyz="-0.5 0 0" rpy="0 0 0"/>
      <geometry><box size="1.2 0.16 0.16"/></geometry>
      <material name="orange"><color rgba="0.95 0.45 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="-0.5 0 0" rpy="0 0 0"/>
      <geometry><box size="1.2 0.16 0.16"/></geometry>
    </collision>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="50"/>
      <inertia ixx="0.1633" ixy="0" ixz="0" iyy="5.1233" iyz="0" izz="5.1233"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><box size="1.1 0.14 0.14"/></geometry>
      <material name="orange"><color rgba="0.95 0.45 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><box size="1.1 0.14 0.14"/></geometry>
    </collision>
  </link>
  <link name="wrist">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="15"/>
      <inertia ixx="0.0125" ixy="0" ixz="0" iyy="0.0826" iyz="0" izz="0.0861"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.25 0.08 0.06"/></geometry>
      <material name="dark"><color rgba="0.2 0.2 0.22 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.25 0.08 0.06"/></geometry>
    </collision>
  </link>
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="25"/>
      <inertia ixx="5.3433" ixy="0" ixz="0" iyy="5.3433" iyz="0" izz="0.0200"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="1.6"/></geometry>
      <material name="blue"><color rgba="0.15 0.35 0.8 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="1.6"/></geometry>
    </collision>
  </link>
  <!-- D1: vertical lift of the column; the R2 axis is at height D1 -->
  <joint name="D1" type="prismatic">
    <parent link="base_link"/>
    <child link="carriage"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="1.2" upper="3.2" effort="20000" velocity="4.0"/>
  </joint>
  <!-- R2: shoulder; axis -y so that a positive angle turns x (downstream) towards +z (up) -->
  <joint name="R2" type="revolute">
    <parent link="carriage"/>
    <child link="boom"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.5235987756" upper="3.6651914292" effort="30000" velocity="5.5"/>
  </joint>
  <!-- D4: telescopic boom, length 1.20 m + D4 -->
  <joint name="D4" type="prismatic">
    <parent link="boom"/>
    <child link="boom_ext"/>
    <origin xyz="1.2 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.0" upper="1.2" effort="8000" velocity="3.0"/>
  </joint>
  <!-- R5: elbow, forearm 1.00 m -->
  <joint name="R5" type="revolute">
    <parent link="boom_ext"/>
    <child link="forearm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.6179938780" upper="2.6179938780" effort="10000" velocity="6.0"/>
  </joint>
  <!-- R6: tool pitch (crossbar tilt) -->
  <joint name="R6" type="revolute">
    <parent link="forearm"/>
    <child link="wrist"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.6179938780" upper="2.6179938780" effort="3000" velocity="6.0"/>
  </joint>
  <!-- the tool frame: the crossbar's axis, 0.25 m from R6 -->
  <joint name="tool_mount" type="fixed">
    <parent link="wrist"/>
    <child link="tool"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
  </joint>
</robot>
