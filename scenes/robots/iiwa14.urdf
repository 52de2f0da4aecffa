<?xml version="1.0"?>
<!--
  KUKA LBR iiwa 14 R820, kinematics only, with a capsule collision model.

  Written for edmik from the published iiwa 14 R820 dimensions: base to shoulder (axis A2)
  0.36 m, shoulder to elbow (A4) 0.42 m, elbow to wrist (A6) 0.4 m, wrist to flange
  0.126 m; all seven axes alternate z, y, z, -y, z, y, z at q = 0 (arm straight up).
  Link and joint names follow the ROS-Industrial kuka_description model (base_link, link_1 ..
  link_7, tool0, joint_a1 .. joint_a7), including its small x offsets of axes A2 and A4
  (-/+ 0.00043624 m), so that forward kinematics base_link -> tool0 agrees with that model.

  Joint limits from the datasheet: A1, A3, A5 +-170 deg; A2, A4, A6 +-120 deg; A7 +-175 deg.
  Velocities: datasheet maxima (85, 85, 100, 75, 130, 135, 135 deg/s); efforts: maximum torques.

  Collision model: capsules along the skeleton, balls at the joints between them (radii 0.09,
  0.09, 0.08, 0.08, 0.07, 0.07, 0.06, 0.05 m). No meshes.
-->
<robot name="iiwa14">
  <!-- Base: axis A1 passes through the base_link origin. -->
  <link name="base_link">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.09"/></geometry>
    </collision>
  </link>
  <joint name="joint_a1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="320.0" velocity="1.4835298641951802"/>
  </joint>
  <!-- Base to shoulder: 0.36 m. -->
  <link name="link_1">
    <collision>
      <origin xyz="-0.00021812 0 0.18" rpy="0 0.0012117771847069026 3.141592653589793"/>
      <geometry><capsule radius="0.09" length="0.36000026431287185"/></geometry>
    </collision>
  </link>
  <joint name="joint_a2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="-0.00043624 0 0.36" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="320.0" velocity="1.4835298641951802"/>
  </joint>
  <link name="link_2">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
  </link>
  <joint name="joint_a3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="176.0" velocity="1.7453292519943295"/>
  </joint>
  <!-- Shoulder to elbow: 0.42 m. -->
  <link name="link_3">
    <collision>
      <origin xyz="0.00021812 0 0.21" rpy="0 0.0010386662930248897 0"/>
      <geometry><capsule radius="0.08" length="0.42000022655391217"/></geometry>
    </collision>
  </link>
  <joint name="joint_a4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0.00043624 0 0.42" rpy="0 0 0"/>
    <axis xyz="0 -1.0 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="176.0" velocity="1.3089969389957472"/>
  </joint>
  <link name="link_4">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>
  </link>
  <joint name="joint_a5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="110.0" velocity="2.2689280275926285"/>
  </joint>
  <!-- Elbow to wrist: 0.4 m. -->
  <link name="link_5">
    <collision>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><capsule radius="0.07" length="0.4"/></geometry>
    </collision>
  </link>
  <joint name="joint_a6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="40.0" velocity="2.356194490192345"/>
  </joint>
  <link name="link_6">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>
  <joint name="joint_a7" type="revolute">
    <parent link="link_6"/>
    <child link="link_7"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-3.0543261909900763" upper="3.0543261909900763" effort="40.0" velocity="2.356194490192345"/>
  </joint>
  <!-- Wrist to flange: 0.126 m. -->
  <link name="link_7">
    <collision>
      <origin xyz="0 0 0.063" rpy="0 0 0"/>
      <geometry><capsule radius="0.05" length="0.126"/></geometry>
    </collision>
  </link>
  <joint name="joint_a7-tool0" type="fixed">
    <parent link="link_7"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.126" rpy="0 0 0"/>
  </joint>
  <!-- Flange frame. -->
  <link name="tool0"/>
  <joint name="base_link-base" type="fixed">
    <parent link="base_link"/>
    <child link="base"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- ROS-Industrial base frame. -->
  <link name="base"/>
</robot>
