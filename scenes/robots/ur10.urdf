<?xml version="1.0"?>
<!--
  Universal Robots UR10 (CB-series), kinematics only, with a capsule collision model.

  Written for edmik from the published UR10 Denavit-Hartenberg parameters
    d1 = 0.1273, a2 = -0.612, a3 = -0.5723, d4 = 0.163941, d5 = 0.1157, d6 = 0.0922 (metres),
  laid out in the link frames of the ROS-Industrial ur_description package (links world,
  base_link, shoulder_link, upper_arm_link, forearm_link, wrist_1_link, wrist_2_link,
  wrist_3_link, ee_link; plus base and tool0), so that forward kinematics to ee_link agrees
  with that package's ur10_robot.urdf. In those frames the DH offset d4 is split into the
  shoulder offset 0.220941, the elbow offset -0.1719 and the wrist-1 offset 0.1149
  (0.220941 - 0.1719 + 0.1149 = 0.163941).

  Joint limits: +-2 pi on every joint except the elbow (+-pi). Velocities are the datasheet
  maxima (120 deg/s base and shoulder, 180 deg/s elsewhere), efforts the nominal joint torques.

  Collision model: one capsule per link along its skeleton (the reference capsule model of
  edmik's benchmark scenes): radii 0.09, 0.09, 0.075, 0.065, 0.06, 0.06, 0.05 m.
  No meshes.
-->
<robot name="ur10">
  <!-- Fixed world frame, coincident with base_link. -->
  <link name="world"/>
  <joint name="world_joint" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- Base: capsule from the floor up to the shoulder pan axis height d1. -->
  <link name="base_link">
    <collision>
      <origin xyz="0 0 0.06365" rpy="0 0 0"/>
      <geometry><capsule radius="0.09" length="0.1273"/></geometry>
    </collision>
  </link>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.1273" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="330.0" velocity="2.0943951023931953"/>
  </joint>
  <link name="shoulder_link">
    <collision>
      <origin xyz="0 0.1104705 0" rpy="0 1.5707963267948966 1.5707963267948966"/>
      <geometry><capsule radius="0.09" length="0.220941"/></geometry>
    </collision>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0.220941 0" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="330.0" velocity="2.0943951023931953"/>
  </joint>
  <!-- Upper arm: |a2| = 0.612 along its z axis. -->
  <link name="upper_arm_link">
    <collision>
      <origin xyz="0 -0.08595 0.306" rpy="0 0.27382672111878986 -1.5707963267948966"/>
      <geometry><capsule radius="0.075" length="0.6356835769468958"/></geometry>
    </collision>
  </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="0 -0.1719 0.612" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150.0" velocity="3.141592653589793"/>
  </joint>
  <!-- Forearm: |a3| = 0.5723 along its z axis. -->
  <link name="forearm_link">
    <collision>
      <origin xyz="0 0 0.28615" rpy="0 0 0"/>
      <geometry><capsule radius="0.065" length="0.5723"/></geometry>
    </collision>
  </link>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="0 0 0.5723" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="56.0" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_1_link">
    <collision>
      <origin xyz="0 0.05745 0" rpy="0 1.5707963267948966 1.5707963267948966"/>
      <geometry><capsule radius="0.06" length="0.1149"/></geometry>
    </collision>
  </link>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0.1149 0" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="56.0" velocity="3.141592653589793"/>
  </joint>
  <!-- d5 = 0.1157 -->
  <link name="wrist_2_link">
    <collision>
      <origin xyz="0 0 0.05785" rpy="0 0 0"/>
      <geometry><capsule radius="0.06" length="0.1157"/></geometry>
    </collision>
  </link>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.1157" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="56.0" velocity="3.141592653589793"/>
  </joint>
  <!-- d6 = 0.0922 -->
  <link name="wrist_3_link">
    <collision>
      <origin xyz="0 0.0461 0" rpy="0 1.5707963267948966 1.5707963267948966"/>
      <geometry><capsule radius="0.05" length="0.0922"/></geometry>
    </collision>
  </link>
  <joint name="ee_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="ee_link"/>
    <origin xyz="0 0.0922 0" rpy="0 0 1.5707963267948966"/>
  </joint>
  <!-- End-effector frame of ur_description: x along the flange normal. -->
  <link name="ee_link"/>
  <joint name="wrist_3_link-tool0_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="tool0"/>
    <origin xyz="0 0.0922 0" rpy="-1.5707963267948966 0 0"/>
  </joint>
  <!-- ROS-Industrial tool flange frame: z along the flange normal. -->
  <link name="tool0"/>
  <joint name="base_link-base_fixed_joint" type="fixed">
    <parent link="base_link"/>
    <child link="base"/>
    <origin xyz="0 0 0" rpy="0 0 -3.141592653589793"/>
  </joint>
  <!-- ROS-Industrial base frame (the controller's base, rotated by pi about z). -->
  <link name="base"/>
</robot>
