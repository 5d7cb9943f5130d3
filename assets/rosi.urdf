<?xml version="1.0"?>
<!--
  ROSI, the wheel/tracked inspection robot with four tracked flippers.

  The one source of geometry for every crate of the framework (DESIGN.md, "The robot").
  Frames follow REP 103 (x forward, y left, z up), SI units, radians.

  Traction modules, numbered as in the ROSI challenge:
    1 front-right, 2 rear-right, 3 front-left, 4 rear-left.
  Each module has a wheel and a tracked flipper arm that turn about the same axis
  (the flipper pivot is the wheel axis).

  Flipper angle convention (documented in rosi-kinematics): every flipper joint frame has
  its x axis along the arm, pointing outward (forward for the front modules, backward for
  the rear ones) at angle 0, and its y axis as the joint axis; a positive angle turns the
  tip down toward the ground. pi/2 points the arm straight down, pi points it inward.
  The rear joint frames are turned by yaw pi so that the same rule holds for them.

  Flipper limits: the real prototype's 20 deg .. 160 deg are measured from the arm pointing
  straight up (the thesis' workspace [0, pi] of eq. 4.5 and its "theta_f < pi/2" for raised
  flippers in Table 4.1), i.e. raw = ours + 90 deg; in the project convention they are
  -70 deg .. +70 deg. Speed limit: the prototype's 30 deg/s.

  Wheel speed limit: the 1 m/s top speed through the skid-steer model, 1 / (lambda r_eff)
  = 1 / (0.965 * 0.1324 m) = 7.8268 rad/s, rounded up to 7.827.

  Mass budget (60 kg in all, thesis 2.1.2): chassis 44 kg, each wheel 2 kg, each flipper 2 kg.
-->
<robot name="rosi">

  <!-- Skid-steer ICR model and speed limit of the traction system (ROSI challenge scripts,
       thesis): not expressible in plain URDF, read by rosi-kinematics. -->
  <rosi_drive lambda="0.965" y_icr="0.531" effective_wheel_radius="0.1324" max_linear_speed="1.0"/>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="44.0"/>
      <inertia ixx="1.0329" ixy="0" ixz="0" iyy="2.7289" iyz="0" izz="2.8114"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.784 0.390 0.360"/></geometry>
    </visual>
    <collision name="chassis">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.784 0.390 0.360"/></geometry>
    </collision>
  </link>

  <!-- ===================== module 1: front-right ===================== -->
  <link name="wheel_1">
    <inertial>
      <mass value="2.0"/>
      <inertia ixx="0.0098" ixy="0" ixz="0" iyy="0.0169" iyz="0" izz="0.0098"/>
    </inertial>
    <collision name="wheel_1">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.13" length="0.09"/></geometry>
    </collision>
  </link>
  <joint name="wheel_joint_1" type="continuous">
    <parent link="base_link"/>
    <child link="wheel_1"/>
    <origin xyz="0.3152 -0.288 -0.0993" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="60.0" velocity="7.827"/>
  </joint>
  <link name="flipper_1">
    <inertial>
      <origin xyz="0.225 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0021" ixy="0" ixz="0" iyy="0.0354" iyz="0" izz="0.0342"/>
    </inertial>
    <collision name="flipper_1">
      <origin xyz="0.225 0 0" rpy="0 0 0"/>
      <geometry><box size="0.45 0.05 0.10"/></geometry>
    </collision>
  </link>
  <joint name="flipper_joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="flipper_1"/>
    <origin xyz="0.3152 -0.2210 -0.0993" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2217304763960306" upper="1.2217304763960306" effort="200.0" velocity="0.5235987755982988"/>
  </joint>
  <link name="flipper_tip_1"/>
  <joint name="flipper_tip_joint_1" type="fixed">
    <parent link="flipper_1"/>
    <child link="flipper_tip_1"/>
    <origin xyz="0.45 0 0" rpy="0 0 0"/>
  </joint>

  <!-- ===================== module 2: rear-right ===================== -->
  <link name="wheel_2">
    <inertial>
      <mass value="2.0"/>
      <inertia ixx="0.0098" ixy="0" ixz="0" iyy="0.0169" iyz="0" izz="0.0098"/>
    </inertial>
    <collision name="wheel_2">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.13" length="0.09"/></geometry>
    </collision>
  </link>
  <joint name="wheel_joint_2" type="continuous">
    <parent link="base_link"/>
    <child link="wheel_2"/>
    <origin xyz="-0.3152 -0.288 -0.0993" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="60.0" velocity="7.827"/>
  </joint>
  <link name="flipper_2">
    <inertial>
      <origin xyz="0.225 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0021" ixy="0" ixz="0" iyy="0.0354" iyz="0" izz="0.0342"/>
    </inertial>
    <collision name="flipper_2">
      <origin xyz="0.225 0 0" rpy="0 0 0"/>
      <geometry><box size="0.45 0.05 0.10"/></geometry>
    </collision>
  </link>
  <joint name="flipper_joint_2" type="revolute">
    <parent link="base_link"/>
    <child link="flipper_2"/>
    <origin xyz="-0.3152 -0.2210 -0.0993" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2217304763960306" upper="1.2217304763960306" effort="200.0" velocity="0.5235987755982988"/>
  </joint>
  <link name="flipper_tip_2"/>
  <joint name="flipper_tip_joint_2" type="fixed">
    <parent link="flipper_2"/>
    <child link="flipper_tip_2"/>
    <origin xyz="0.45 0 0" rpy="0 0 0"/>
  </joint>

  <!-- ===================== module 3: front-left ===================== -->
  <link name="wheel_3">
    <inertial>
      <mass value="2.0"/>
      <inertia ixx="0.0098" ixy="0" ixz="0" iyy="0.0169" iyz="0" izz="0.0098"/>
    </inertial>
    <collision name="wheel_3">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.13" length="0.09"/></geometry>
    </collision>
  </link>
  <joint name="wheel_joint_3" type="continuous">
    <parent link="base_link"/>
    <child link="wheel_3"/>
    <origin xyz="0.3152 0.288 -0.0993" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="60.0" velocity="7.827"/>
  </joint>
  <link name="flipper_3">
    <inertial>
      <origin xyz="0.225 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0021" ixy="0" ixz="0" iyy="0.0354" iyz="0" izz="0.0342"/>
    </inertial>
    <collision name="flipper_3">
      <origin xyz="0.225 0 0" rpy="0 0 0"/>
      <geometry><box size="0.45 0.05 0.10"/></geometry>
    </collision>
  </link>
  <joint name="flipper_joint_3" type="revolute">
    <parent link="base_link"/>
    <child link="flipper_3"/>
    <origin xyz="0.3152 0.2210 -0.0993" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2217304763960306" upper="1.2217304763960306" effort="200.0" velocity="0.5235987755982988"/>
  </joint>
  <link name="flipper_tip_3"/>
  <joint name="flipper_tip_joint_3" type="fixed">
    <parent link="flipper_3"/>
    <child link="flipper_tip_3"/>
    <origin xyz="0.45 0 0" rpy="0 0 0"/>
  </joint>

  <!-- ===================== module 4: rear-left ===================== -->
  <link name="wheel_4">
    <inertial>
      <mass value="2.0"/>
      <inertia ixx="0.0098" ixy="0" ixz="0" iyy="0.0169" iyz="0" izz="0.0098"/>
    </inertial>
    <collision name="wheel_4">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.13" length="0.09"/></geometry>
    </collision>
  </link>
  <joint name="wheel_joint_4" type="continuous">
    <parent link="base_link"/>
    <child link="wheel_4"/>
    <origin xyz="-0.3152 0.288 -0.0993" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="60.0" velocity="7.827"/>
  </joint>
  <link name="flipper_4">
    <inertial>
      <origin xyz="0.225 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0021" ixy="0" ixz="0" iyy="0.0354" iyz="0" izz="0.0342"/>
    </inertial>
    <collision name="flipper_4">
      <origin xyz="0.225 0 0" rpy="0 0 0"/>
      <geometry><box size="0.45 0.05 0.10"/></geometry>
    </collision>
  </link>
  <joint name="flipper_joint_4" type="revolute">
    <parent link="base_link"/>
    <child link="flipper_4"/>
    <origin xyz="-0.3152 0.2210 -0.0993" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2217304763960306" upper="1.2217304763960306" effort="200.0" velocity="0.5235987755982988"/>
  </joint>
  <link name="flipper_tip_4"/>
  <joint name="flipper_tip_joint_4" type="fixed">
    <parent link="flipper_4"/>
    <child link="flipper_tip_4"/>
    <origin xyz="0.45 0 0" rpy="0 0 0"/>
  </joint>

  <!-- ===================== sensors ===================== -->
  <!-- IMU (Advanced Navigation Motus) at the chassis centre, aligned with base_link. -->
  <link name="imu_link"/>
  <joint name="imu_joint" type="fixed">
    <parent link="base_link"/>
    <child link="imu_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <!-- Velodyne VLP-16 on top of the chassis, level. -->
  <link name="velodyne">
    <collision name="velodyne">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0515" length="0.0717"/></geometry>
    </collision>
  </link>
  <joint name="velodyne_joint" type="fixed">
    <parent link="base_link"/>
    <child link="velodyne"/>
    <origin xyz="0.1 0 0.2159" rpy="0 0 0"/>
  </joint>

  <!-- 2D laser (Hokuyo, thesis 4.1) at the top front, its scan plane turned vertical (roll pi/2)
       and its centre ray pitched 30 degrees down to profile the terrain ahead. -->
  <link name="laser_link"/>
  <joint name="laser_joint" type="fixed">
    <parent link="base_link"/>
    <child link="laser_link"/>
    <origin xyz="0.37 0 0.20" rpy="1.5707963267948966 0.5235987755982988 0"/>
  </joint>
</robot>
