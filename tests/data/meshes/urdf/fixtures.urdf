<?xml version="1.0"?>
<!-- edmik's mesh fixtures on one chain: links 3 m apart along x (at zero),
     each turned by a revolute joint about z. Read by tests/mesh.rs. -->
<robot name="mesh_fixtures">
  <link name="base"/>
  <link name="cube_dae">
    <collision><geometry><mesh filename="../cube.dae" scale="1 2 0.5"/></geometry></collision>
  </link>
  <link name="tetra_stl">
    <collision><geometry><mesh filename="package://edmik_fixtures/meshes/tetrahedron.stl" scale="0.5 0.5 0.5"/></geometry></collision>
  </link>
  <link name="tetra_binary_stl">
    <collision><geometry><mesh filename="package://meshes/tetrahedron_binary.stl" scale="0.5 0.5 0.5"/></geometry></collision>
  </link>
  <link name="box_obj">
    <collision><geometry><mesh filename="package://meshes/box.obj" scale="0.5 0.25 0.1"/></geometry></collision>
  </link>
  <link name="cube_cm_dae">
    <collision><geometry><mesh filename="../cube_cm.dae"/></geometry></collision>
  </link>
  <link name="box_and_missing">
    <collision><geometry><box size="0.2 0.2 0.2"/></geometry></collision>
    <collision><geometry><mesh filename="package://nowhere/meshes/missing.stl"/></geometry></collision>
  </link>
  <link name="garbage_stl">
    <collision><geometry><mesh filename="../garbage.stl"/></geometry></collision>
  </link>
  <link name="garbage_dae">
    <collision><geometry><mesh filename="../garbage.dae"/></geometry></collision>
  </link>
  <link name="flat_stl">
    <collision><geometry><mesh filename="../flat.stl"/></geometry></collision>
  </link>
  <link name="ply">
    <collision><geometry><mesh filename="../cube.ply"/></geometry></collision>
  </link>
  <link name="tip"/>
  <joint name="j0" type="revolute">
    <parent link="base"/><child link="cube_dae"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j1" type="revolute">
    <parent link="cube_dae"/><child link="tetra_stl"/>
    <origin xyz="3 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="tetra_stl"/><child link="tetra_binary_stl"/>
    <origin xyz="3 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j3" type="revolute">
    <parent link="tetra_binary_stl"/><child link="box_obj"/>
    <origin xyz="3 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="box_obj"/><child link="cube_cm_dae"/>
    <origin xyz="3 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j5" type="revolute">
    <parent link="cube_cm_dae"/><child link="box_and_missing"/>
    <origin xyz="3 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j6" type="revolute">
    <parent link="box_and_missing"/><child link="garbage_stl"/>
    <origin xyz="3 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j7" type="revolute">
    <parent link="garbage_stl"/><child link="garbage_dae"/>
    <origin xyz="3 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j8" type="revolute">
    <parent link="garbage_dae"/><child link="flat_stl"/>
    <origin xyz="3 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j9" type="revolute">
    <parent link="flat_stl"/><child link="ply"/>
    <origin xyz="3 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="ply"/><child link="tip"/><origin xyz="3 0 0"/>
  </joint>
</robot>
