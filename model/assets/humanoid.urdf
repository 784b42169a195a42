<?xml version="1.0"?>
<!--
  motif_humanoid: the humanoid bundled with motif, designed for it.

  An upper-body humanoid, 1.385 m tall, on a planar mobile base; about 49 kg.
  Coordinates (document order): base_x, base_y, base_yaw, torso_yaw, torso_pitch, head_pan,
  head_tilt, then per arm (left first) shoulder_pitch, shoulder_roll, shoulder_yaw, elbow,
  wrist_yaw, wrist_pitch, wrist_roll, gripper; <side>_gripper_mimic follows <side>_gripper.

  Conventions
  - Every link frame is parallel to the world (x forward, y left, z up) at q = 0, except the
    forearms, wrists and hands, which are turned forward about y by the built-in elbow bend
    (0.5 rad), and the grasp frames (see below).
  - Yaw joints turn about +z, pitch joints about +y, roll joints about +x (right-hand rule).
    So positive torso_pitch leans forward, positive head_tilt looks down, and for the hanging
    arm positive shoulder_pitch swings it backwards (reaching forward is negative).
  - q = 0 is inside every limit: standing straight, head level, arms hanging with the forearms
    bent 0.5 rad forward, grippers closed. No two links that are not parent and child touch.
  - Key heights at q = 0: waist yaw 0.66 m, torso pitch 0.76 m, shoulders 1.10 m
    (y = +-0.24), head camera 1.29 m. Shoulder to grasp frame (arm stretched): 0.65 m.
  - Collision geometry: boxes, spheres and cylinders only. Inertias are those of the collision
    primitives of each link at uniform density (links without geometry: a small sphere).
  - <side>_grasp: between the finger pads; z along the fingers, y towards finger_a.
  - head_camera: looks along its +x axis.
-->
<robot name="motif_humanoid">
  <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
  <material name="dark"><color rgba="0.25 0.25 0.28 1"/></material>
  <material name="white"><color rgba="0.9 0.9 0.9 1"/></material>

  <!-- Root: the world frame (floor level, x forward, y left, z up). -->
  <link name="world"/>

  <!-- Planar mobile base: two virtual prismatic joints and a yaw joint through massless links. -->
  <joint name="base_x" type="prismatic">
    <parent link="world"/>
    <child link="base_x_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="400" velocity="0.5"/>
  </joint>
  <link name="base_x_link"/>
  <joint name="base_y" type="prismatic">
    <parent link="base_x_link"/>
    <child link="base_y_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="400" velocity="0.5"/>
  </joint>
  <link name="base_y_link"/>
  <joint name="base_yaw" type="revolute">
    <parent link="base_y_link"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="200" velocity="1"/>
  </joint>
  <!-- Wheeled platform; frame on the floor below the centre of the platform. -->
  <link name="base_link">
    <inertial>
      <origin xyz="-0.02 0 0.16" rpy="0 0 0"/>
      <mass value="18"/>
      <inertia ixx="0.3504" ixy="0" ixz="0" iyy="0.3504" iyz="0" izz="0.5808"/>
    </inertial>
    <visual>
      <origin xyz="-0.02 0 0.16" rpy="0 0 0"/>
      <geometry><box size="0.44 0.44 0.2"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="-0.02 0 0.16" rpy="0 0 0"/>
      <geometry><box size="0.44 0.44 0.2"/></geometry>
    </collision>
  </link>

  <!-- Pelvis: a fixed column (stands in for the legs) with a hip block on top. -->
  <joint name="pelvis_joint" type="fixed">
    <parent link="base_link"/>
    <child link="pelvis"/>
    <origin xyz="0 0 0.26" rpy="0 0 0"/>
  </joint>
  <link name="pelvis">
    <inertial>
      <origin xyz="0 0 0.243223565" rpy="0 0 0"/>
      <mass value="7"/>
      <inertia ixx="0.118877116" ixy="0" ixz="0" iyy="0.101475384" iyz="0" izz="0.0477775261"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.3"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.33" rpy="0 0 0"/>
      <geometry><box size="0.18 0.3 0.12"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.3"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.33" rpy="0 0 0"/>
      <geometry><box size="0.18 0.3 0.12"/></geometry>
    </collision>
  </link>

  <!-- Torso: waist yaw, then pitch (positive pitch leans forward). -->
  <joint name="torso_yaw" type="revolute">
    <parent link="pelvis"/>
    <child link="torso_lower"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="150" velocity="1"/>
  </joint>
  <link name="torso_lower">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.00571666667" ixy="0" ixz="0" iyy="0.00571666667" iyz="0" izz="0.0081"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.1"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="torso_pitch" type="revolute">
    <parent link="torso_lower"/>
    <child link="torso"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.3" upper="0.8" effort="200" velocity="0.8"/>
  </joint>
  <!-- Chest: box, abdomen cylinder and two shoulder spheres; frame at the torso_pitch axis. -->
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.203507861" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0.167563094" ixy="0" ixz="0" iyy="0.131737154" iyz="0" izz="0.0943892281"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><box size="0.2 0.26 0.3"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.085" length="0.06"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0 0.12 0.33" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0 -0.12 0.33" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><box size="0.2 0.26 0.3"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.085" length="0.06"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.12 0.33" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.12 0.33" rpy="0 0 0"/>
      <geometry><sphere radius="0.065"/></geometry>
    </collision>
  </link>

  <!-- Head: pan (z), then tilt (y; positive tilt looks down). -->
  <joint name="head_pan" type="revolute">
    <parent link="torso"/>
    <child link="neck"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.4" upper="1.4" effort="10" velocity="2"/>
  </joint>
  <link name="neck">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000303125" ixy="0" ixz="0" iyy="0.000303125" iyz="0" izz="0.00030625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.06"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.06"/></geometry>
    </collision>
  </link>
  <joint name="head_tilt" type="revolute">
    <parent link="neck"/>
    <child link="head"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.6" upper="0.9" effort="10" velocity="2"/>
  </joint>
  <!-- Skull sphere and a camera visor box. -->
  <link name="head">
    <inertial>
      <origin xyz="0.0148946434 0 0.08" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.00863321001" ixy="0" ixz="0" iyy="0.00925652682" iyz="0" izz="0.00943679829"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0 0.08" rpy="0 0 0"/>
      <geometry><sphere radius="0.095"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0.08 0 0.08" rpy="0 0 0"/>
      <geometry><box size="0.05 0.12 0.045"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.01 0 0.08" rpy="0 0 0"/>
      <geometry><sphere radius="0.095"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.08 0 0.08" rpy="0 0 0"/>
      <geometry><box size="0.05 0.12 0.045"/></geometry>
    </collision>
  </link>

  <!-- head_camera looks along its +x axis (y left, z up in the image): NOT the optical z-forward
       convention. At q = 0 it looks horizontally forward from 1.29 m above the floor. -->
  <joint name="head_camera_joint" type="fixed">
    <parent link="head"/>
    <child link="head_camera"/>
    <origin xyz="0.105 0 0.08" rpy="0 0 0"/>
  </joint>
  <link name="head_camera"/>

  <!-- Left arm. Shoulder pitch (y, positive swings the arm backwards: raising it forward
       is negative), roll (x, positive moves the left arm towards +y), yaw (z, along the
       hanging upper arm); all three axes meet in the shoulder centre. -->
  <joint name="left_shoulder_pitch" type="revolute">
    <parent link="torso"/>
    <child link="left_shoulder"/>
    <origin xyz="0 0.24 0.34" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="1" effort="60" velocity="2"/>
  </joint>
  <link name="left_shoulder">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000605" ixy="0" ixz="0" iyy="0.000605" iyz="0" izz="0.000605"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
  </link>
  <joint name="left_shoulder_roll" type="revolute">
    <parent link="left_shoulder"/>
    <child link="left_shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="2.8" effort="60" velocity="2"/>
  </joint>
  <link name="left_shoulder_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.000192" ixy="0" ixz="0" iyy="0.000192" iyz="0" izz="0.000192"/>
    </inertial>
  </link>
  <joint name="left_shoulder_yaw" type="revolute">
    <parent link="left_shoulder_roll_link"/>
    <child link="left_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="1.6" effort="40" velocity="2"/>
  </joint>
  <!-- Upper arm cylinder and elbow sphere. -->
  <link name="left_upper_arm">
    <inertial>
      <origin xyz="0 0 -0.178302408" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.00848300045" ixy="0" ixz="0" iyy="0.00848300045" iyz="0" izz="0.00123976003"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.17"/></geometry>
      <material name="grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.27" rpy="0 0 0"/>
      <geometry><sphere radius="0.042"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.17"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.27" rpy="0 0 0"/>
      <geometry><sphere radius="0.042"/></geometry>
    </collision>
  </link>

  <!-- Elbow: axis y of a frame turned 0.5 rad forward, so q = 0 is already bent by 0.5 rad;
       flexing further is negative. Limits [-2.0, 0.45]: total flexion 0.05 .. 2.5 rad, never
       hyperextended. -->
  <joint name="left_elbow" type="revolute">
    <parent link="left_upper_arm"/>
    <child link="left_forearm"/>
    <origin xyz="0 0 -0.27" rpy="0 -0.5 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="0.45" effort="40" velocity="2"/>
  </joint>
  <!-- Forearm cylinder and wrist sphere; the forearm points along its -z axis. -->
  <link name="left_forearm">
    <inertial>
      <origin xyz="0 0 -0.145846154" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0046689571" ixy="0" ixz="0" iyy="0.0046689571" iyz="0" izz="0.000586115385"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.17"/></geometry>
      <material name="grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.24" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.17"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.24" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
  </link>

  <!-- Spherical wrist at the end of the forearm: yaw (z, along the forearm), pitch (y), roll (x). -->
  <joint name="left_wrist_yaw" type="revolute">
    <parent link="left_forearm"/>
    <child link="left_wrist"/>
    <origin xyz="0 0 -0.24" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="3"/>
  </joint>
  <link name="left_wrist">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="7.2e-05" ixy="0" ixz="0" iyy="7.2e-05" iyz="0" izz="7.2e-05"/>
    </inertial>
  </link>
  <joint name="left_wrist_pitch" type="revolute">
    <parent link="left_wrist"/>
    <child link="left_wrist_pitch_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" effort="10" velocity="3"/>
  </joint>
  <link name="left_wrist_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="7.2e-05" ixy="0" ixz="0" iyy="7.2e-05" iyz="0" izz="7.2e-05"/>
    </inertial>
  </link>
  <joint name="left_wrist_roll" type="revolute">
    <parent link="left_wrist_pitch_link"/>
    <child link="left_hand"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="10" velocity="3"/>
  </joint>
  <!-- Palm (frame in the wrist centre; the fingers point along -z). -->
  <link name="left_hand">
    <inertial>
      <origin xyz="0 0 -0.075" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000541666667" ixy="0" ixz="0" iyy="0.000270833333" iyz="0" izz="0.000404166667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.075" rpy="0 0 0"/>
      <geometry><box size="0.04 0.09 0.07"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.075" rpy="0 0 0"/>
      <geometry><box size="0.04 0.09 0.07"/></geometry>
    </collision>
  </link>

  <!-- Grasp frame between the finger pads: z along the fingers (out of the palm, the approach
       direction), y along the jaw opening towards finger_a, x = y cross z. An object's grasp
       frame is where this frame should be when the object is held. -->
  <joint name="left_grasp_joint" type="fixed">
    <parent link="left_hand"/>
    <child link="left_grasp"/>
    <origin xyz="0 0 -0.14" rpy="0 3.14159265 0"/>
  </joint>
  <link name="left_grasp"/>

  <!-- Parallel gripper, jaws opening along the hand's y axis. q = finger travel: the gap between
       the finger pads is 0.02 + 2 q (0.02 .. 0.10 m). finger_b follows through the mimic joint. -->
  <joint name="left_gripper" type="prismatic">
    <parent link="left_hand"/>
    <child link="left_finger_a"/>
    <origin xyz="0 0.01 -0.11" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="40" velocity="0.1"/>
  </joint>
  <link name="left_finger_a">
    <inertial>
      <origin xyz="0 0.005 -0.03" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.54166667e-05" ixy="0" ixz="0" iyy="1.66666667e-05" iyz="0" izz="2.08333333e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0.005 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.06"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0.005 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.06"/></geometry>
    </collision>
  </link>
  <joint name="left_gripper_mimic" type="prismatic">
    <parent link="left_hand"/>
    <child link="left_finger_b"/>
    <origin xyz="0 -0.01 -0.11" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" effort="40" velocity="0.1"/>
    <mimic joint="left_gripper" multiplier="1" offset="0"/>
  </joint>
  <link name="left_finger_b">
    <inertial>
      <origin xyz="0 -0.005 -0.03" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.54166667e-05" ixy="0" ixz="0" iyy="1.66666667e-05" iyz="0" izz="2.08333333e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.005 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.06"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 -0.005 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.06"/></geometry>
    </collision>
  </link>

  <!-- Right arm. Shoulder pitch (y, positive swings the arm backwards: raising it forward
       is negative), roll (x, positive moves the right arm towards +y), yaw (z, along the
       hanging upper arm); all three axes meet in the shoulder centre. -->
  <joint name="right_shoulder_pitch" type="revolute">
    <parent link="torso"/>
    <child link="right_shoulder"/>
    <origin xyz="0 -0.24 0.34" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="1" effort="60" velocity="2"/>
  </joint>
  <link name="right_shoulder">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000605" ixy="0" ixz="0" iyy="0.000605" iyz="0" izz="0.000605"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
  </link>
  <joint name="right_shoulder_roll" type="revolute">
    <parent link="right_shoulder"/>
    <child link="right_shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.8" upper="0.6" effort="60" velocity="2"/>
  </joint>
  <link name="right_shoulder_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.000192" ixy="0" ixz="0" iyy="0.000192" iyz="0" izz="0.000192"/>
    </inertial>
  </link>
  <joint name="right_shoulder_yaw" type="revolute">
    <parent link="right_shoulder_roll_link"/>
    <child link="right_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6" upper="1.2" effort="40" velocity="2"/>
  </joint>
  <!-- Upper arm cylinder and elbow sphere. -->
  <link name="right_upper_arm">
    <inertial>
      <origin xyz="0 0 -0.178302408" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.00848300045" ixy="0" ixz="0" iyy="0.00848300045" iyz="0" izz="0.00123976003"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.17"/></geometry>
      <material name="grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.27" rpy="0 0 0"/>
      <geometry><sphere radius="0.042"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.17"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.27" rpy="0 0 0"/>
      <geometry><sphere radius="0.042"/></geometry>
    </collision>
  </link>

  <!-- Elbow: axis y of a frame turned 0.5 rad forward, so q = 0 is already bent by 0.5 rad;
       flexing further is negative. Limits [-2.0, 0.45]: total flexion 0.05 .. 2.5 rad, never
       hyperextended. -->
  <joint name="right_elbow" type="revolute">
    <parent link="right_upper_arm"/>
    <child link="right_forearm"/>
    <origin xyz="0 0 -0.27" rpy="0 -0.5 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="0.45" effort="40" velocity="2"/>
  </joint>
  <!-- Forearm cylinder and wrist sphere; the forearm points along its -z axis. -->
  <link name="right_forearm">
    <inertial>
      <origin xyz="0 0 -0.145846154" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0046689571" ixy="0" ixz="0" iyy="0.0046689571" iyz="0" izz="0.000586115385"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.17"/></geometry>
      <material name="grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.24" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.17"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.24" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
  </link>

  <!-- Spherical wrist at the end of the forearm: yaw (z, along the forearm), pitch (y), roll (x). -->
  <joint name="right_wrist_yaw" type="revolute">
    <parent link="right_forearm"/>
    <child link="right_wrist"/>
    <origin xyz="0 0 -0.24" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="3"/>
  </joint>
  <link name="right_wrist">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="7.2e-05" ixy="0" ixz="0" iyy="7.2e-05" iyz="0" izz="7.2e-05"/>
    </inertial>
  </link>
  <joint name="right_wrist_pitch" type="revolute">
    <parent link="right_wrist"/>
    <child link="right_wrist_pitch_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" effort="10" velocity="3"/>
  </joint>
  <link name="right_wrist_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="7.2e-05" ixy="0" ixz="0" iyy="7.2e-05" iyz="0" izz="7.2e-05"/>
    </inertial>
  </link>
  <joint name="right_wrist_roll" type="revolute">
    <parent link="right_wrist_pitch_link"/>
    <child link="right_hand"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="10" velocity="3"/>
  </joint>
  <!-- Palm (frame in the wrist centre; the fingers point along -z). -->
  <link name="right_hand">
    <inertial>
      <origin xyz="0 0 -0.075" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000541666667" ixy="0" ixz="0" iyy="0.000270833333" iyz="0" izz="0.000404166667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.075" rpy="0 0 0"/>
      <geometry><box size="0.04 0.09 0.07"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.075" rpy="0 0 0"/>
      <geometry><box size="0.04 0.09 0.07"/></geometry>
    </collision>
  </link>

  <!-- Grasp frame between the finger pads: z along the fingers (out of the palm, the approach
       direction), y along the jaw opening towards finger_a, x = y cross z. An object's grasp
       frame is where this frame should be when the object is held. -->
  <joint name="right_grasp_joint" type="fixed">
    <parent link="right_hand"/>
    <child link="right_grasp"/>
    <origin xyz="0 0 -0.14" rpy="0 3.14159265 0"/>
  </joint>
  <link name="right_grasp"/>

  <!-- Parallel gripper, jaws opening along the hand's y axis. q = finger travel: the gap between
       the finger pads is 0.02 + 2 q (0.02 .. 0.10 m). finger_b follows through the mimic joint. -->
  <joint name="right_gripper" type="prismatic">
    <parent link="right_hand"/>
    <child link="right_finger_a"/>
    <origin xyz="0 0.01 -0.11" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="40" velocity="0.1"/>
  </joint>
  <link name="right_finger_a">
    <inertial>
      <origin xyz="0 0.005 -0.03" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.54166667e-05" ixy="0" ixz="0" iyy="1.66666667e-05" iyz="0" izz="2.08333333e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0.005 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.06"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0.005 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.06"/></geometry>
    </collision>
  </link>
  <joint name="right_gripper_mimic" type="prismatic">
    <parent link="right_hand"/>
    <child link="right_finger_b"/>
    <origin xyz="0 -0.01 -0.11" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" effort="40" velocity="0.1"/>
    <mimic joint="right_gripper" multiplier="1" offset="0"/>
  </joint>
  <link name="right_finger_b">
    <inertial>
      <origin xyz="0 -0.005 -0.03" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.54166667e-05" ixy="0" ixz="0" iyy="1.66666667e-05" iyz="0" izz="2.08333333e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.005 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.06"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 -0.005 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.02 0.01 0.06"/></geometry>
    </collision>
  </link>
</robot>
