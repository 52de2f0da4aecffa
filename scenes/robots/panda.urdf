<?xml version="1.0"?>
<!--
  Franka Emika Panda arm (panda_link0 .. panda_link8), kinematics only, with a capsule
  collision model.

  Written for edmik from Franka's published kinematics (modified Denavit-Hartenberg, Craig):
      joint   a (m)     d (m)    alpha
        1     0         0.333    0
        2     0         0        -pi/2
        3     0         0.316    pi/2
        4     0.0825    0        pi/2
        5    -0.0825    0.384    -pi/2
        6     0         0        pi/2
        7     0.088     0        pi/2
    flange    0         0.107    0
  written as URDF joint origins in the link frames of franka_description (panda_link0 ..
  panda_link8, panda_joint1 .. panda_joint8), so forward kinematics to panda_link8 agrees
  with that package's panda.urdf. No hand, no fingers.

  Joint limits (rad), velocities (rad/s) and torques (Nm) as published by Franka:
    q1 +-2.8973, q2 +-1.7628, q3 +-2.8973, q4 [-3.0718, -0.0698], q5 +-2.8973,
    q6 [-0.0175, 3.7525], q7 +-2.8973; 2.175 rad/s and 87 Nm on joints 1-4,
    2.61 rad/s and 12 Nm on joints 5-7.

  Collision model: capsules along the skeleton, balls where a link has no length (radii 0.09,
  0.08, 0.07, 0.07, 0.07, 0.07, 0.06, 0.05 m). No meshes.
-->
<robot name="panda">
  <!-- Base: capsule up to the shoulder, d1 = 0.333. -->
  <link name="panda_link0">
    <collision>
      <origin xyz="0 0 0.1665" rpy="0 0 0"/>
      <geometry><capsule radius="0.09" length="0.333"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-2.8973" upper="2.8973" effort="87.0" velocity="2.175"/>
  </joint>
  <link name="panda_link1">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-1.7628" upper="1.7628" effort="87.0" velocity="2.175"/>
  </joint>
  <!-- Shoulder to elbow: d3 = 0.316. -->
  <link name="panda_link2">
    <collision>
      <origin xyz="0 -0.158 0" rpy="0 1.5707963267948966 -1.5707963267948966"/>
      <geometry><capsule radius="0.07" length="0.316"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-2.8973" upper="2.8973" effort="87.0" velocity="2.175"/>
  </joint>
  <!-- Elbow offset a4 = 0.0825. -->
  <link name="panda_link3">
    <collision>
      <origin xyz="0.04125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.07" length="0.0825"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87.0" velocity="2.175"/>
  </joint>
  <!-- Elbow to wrist: a5 = -0.0825, d5 = 0.384. -->
  <link name="panda_link4">
    <collision>
      <origin xyz="-0.04125 0.192 0" rpy="0 1.5707963267948966 1.7824231355605265"/>
      <geometry><capsule radius="0.07" length="0.39276233271534583"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-2.8973" upper="2.8973" effort="12.0" velocity="2.61"/>
  </joint>
  <link name="panda_link5">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-0.0175" upper="3.7525" effort="12.0" velocity="2.61"/>
  </joint>
  <!-- Wrist offset a7 = 0.088. -->
  <link name="panda_link6">
    <collision>
      <origin xyz="0.044 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.06" length="0.088"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-2.8973" upper="2.8973" effort="12.0" velocity="2.61"/>
  </joint>
  <!-- Flange distance d = 0.107. -->
  <link name="panda_link7">
    <collision>
      <origin xyz="0 0 0.0535" rpy="0 0 0"/>
      <geometry><capsule radius="0.05" length="0.107"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <!-- Flange frame. -->
  <link name="panda_link8"/>
</robot>
