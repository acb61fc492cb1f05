<?xml version="1.0"?>
<!-- press7: a 6-axis press-tending arm on a 1 m pedestal with a 7th tooling axis (the crossbar
     rotation at the wrist), redundant by one in 6-D (kinetime). Reach about 3.4 m from the J1 axis
     (0.5 + 1.35 + 1.4 + 0.2 + 0.35 m); the crossbar (1.8 m, along the tool's y) holds the panel. -->
<robot name="press7">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <mass value="1500"/>
      <inertia ixx="226.2500" ixy="0" ixz="0" iyy="226.2500" iyz="0" izz="202.5000"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <geometry><box size="0.9 0.9 1.0"/></geometry>
      <material name="grey"><color rgba="0.55 0.57 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <geometry><box size="0.9 0.9 1.0"/></geometry>
    </collision>
  </link>
  <link name="turret">
    <inertial>
      <origin xyz="0.2 0 0.35" rpy="0 0 0"/>
      <mass value="600"/>
      <inertia ixx="56.5000" ixy="0" ixz="0" iyy="74.5000" iyz="0" izz="82.0000"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0.35" rpy="0 0 0"/>
      <geometry><box size="1.0 0.8 0.7"/></geometry>
      <material name="yellow"><color rgba="0.95 0.75 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.2 0 0.35" rpy="0 0 0"/>
      <geometry><box size="1.0 0.8 0.7"/></geometry>
    </collision>
  </link>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0 0.675" rpy="0 0 0"/>
      <mass value="350"/>
      <inertia ixx="78.2396" ixy="0" ixz="0" iyy="78.2396" iyz="0" izz="7.1458"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.675" rpy="0 0 0"/>
      <geometry><box size="0.35 0.35 1.6"/></geometry>
      <material name="yellow"><color rgba="0.95 0.75 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.675" rpy="0 0 0"/>
      <geometry><box size="0.35 0.35 1.6"/></geometry>
    </collision>
  </link>
  <link name="forearm_base">
    <inertial>
      <origin xyz="0.1 0 0.1" rpy="0 0 0"/>
      <mass value="150"/>
      <inertia ixx="4.5313" ixy="0" ixz="0" iyy="5.0625" iyz="0" izz="4.5313"/>
    </inertial>
    <visual>
      <origin xyz="0.1 0 0.1" rpy="0 0 0"/>
      <geometry><box size="0.45 0.4 0.45"/></geometry>
      <material name="yellow"><color rgba="0.95 0.75 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.1 0 0.1" rpy="0 0 0"/>
      <geometry><box size="0.45 0.4 0.45"/></geometry>
    </collision>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="120"/>
      <inertia ixx="10.5070" ixy="0" ixz="0" iyy="10.5070" iyz="0" izz="1.0140"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.570796327 0"/>
      <geometry><cylinder radius="0.13" length="1.0"/></geometry>
      <material name="yellow"><color rgba="0.95 0.75 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.5 0 0" rpy="0 1.570796327 0"/>
      <geometry><cylinder radius="0.13" length="1.0"/></geometry>
    </collision>
  </link>
  <link name="wrist">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="30"/>
      <inertia ixx="0.2420" ixy="0" ixz="0" iyy="0.2420" iyz="0" izz="0.2420"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.22 0.22 0.22"/></geometry>
      <material name="dark"><color rgba="0.2 0.2 0.22 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.22 0.22 0.22"/></geometry>
    </collision>
  </link>
  <link name="flange">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <mass value="20"/>
      <inertia ixx="0.1072" ixy="0" ixz="0" iyy="0.1072" iyz="0" izz="0.0810"/>
    </inertial>
    <visual>
      <origin xyz="0.1 0 0" rpy="0 1.570796327 0"/>
      <geometry><cylinder radius="0.09" length="0.2"/></geometry>
      <material name="dark"><color rgba="0.2 0.2 0.22 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.1 0 0" rpy="0 1.570796327 0"/>
      <geometry><cylinder radius="0.09" length="0.2"/></geometry>
    </collision>
  </link>
  <link name="tool_boom">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="25"/>
      <inertia ixx="0.0600" ixy="0" ixz="0" iyy="0.3633" iyz="0" izz="0.3633"/>
    </inertial>
    <visual>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <geometry><box size="0.4 0.12 0.12"/></geometry>
      <material name="dark"><color rgba="0.2 0.2 0.22 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <geometry><box size="0.4 0.12 0.12"/></geometry>
    </collision>
  </link>
  <link name="crossbar">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="40"/>
      <inertia ixx="10.8250" ixy="0" ixz="0" iyy="10.8250" iyz="0" izz="0.0500"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.05" length="1.8"/></geometry>
      <material name="blue"><color rgba="0.15 0.35 0.8 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.570796327 0 0"/>
      <geometry><cylinder radius="0.05" length="1.8"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><box size="0.08 1.6 0.12"/></geometry>
      <material name="blue"><color rgba="0.15 0.35 0.8 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><box size="0.08 1.6 0.12"/></geometry>
    </collision>
  </link>
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <!-- J1: base rotation on the pedestal -->
  <joint name="J1" type="revolute">
    <parent link="base_link"/>
    <child link="turret"/>
    <origin xyz="0 0 1.0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.228859116" upper="3.228859116" effort="20000" velocity="2.5"/>
  </joint>
  <!-- J2: shoulder; positive tilts the upper arm forward -->
  <joint name="J2" type="revolute">
    <parent link="turret"/>
    <child link="upper_arm"/>
    <origin xyz="0.5 0 0.75" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.047197551" upper="1.658062789" effort="20000" velocity="1.6"/>
  </joint>
  <!-- J3: elbow -->
  <joint name="J3" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm_base"/>
    <origin xyz="0 0 1.35" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.967059728" upper="1.221730476" effort="20000" velocity="1.7"/>
  </joint>
  <!-- J4: forearm roll -->
  <joint name="J4" type="revolute">
    <parent link="forearm_base"/>
    <child link="forearm"/>
    <origin xyz="0.4 0 0.15" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.108652382" upper="6.108652382" effort="20000" velocity="2.5"/>
  </joint>
  <!-- J5: wrist bend -->
  <joint name="J5" type="revolute">
    <parent link="forearm"/>
    <child link="wrist"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.181661565" upper="2.181661565" effort="20000" velocity="2.5"/>
  </joint>
  <!-- J6: flange roll -->
  <joint name="J6" type="revolute">
    <parent link="wrist"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.108652382" upper="6.108652382" effort="20000" velocity="3.5"/>
  </joint>
  <!-- the tooling boom on the flange -->
  <joint name="J6_flange" type="fixed">
    <parent link="flange"/>
    <child link="tool_boom"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
  </joint>
  <!-- J7: the crossbar rotation (tooling axis) -->
  <joint name="J7" type="revolute">
    <parent link="tool_boom"/>
    <child link="crossbar"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.141592654" upper="3.141592654" effort="20000" velocity="3.0"/>
  </joint>
  <!-- the tool frame on the crossbar axis, its z along the tooling boom (down when picking),
       so that its roll-pitch-yaw stays clear of pitch = +-90 deg -->
  <joint name="tool_mount" type="fixed">
    <parent link="crossbar"/>
    <child link="tool"/>
    <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
</robot>
