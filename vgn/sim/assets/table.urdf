<?xml version="1.0"?>
<!-- The table: a 1.2 m square slab whose top face is the link frame's z = 0. -->
<robot name="vgn_table">
  <link name="base_link">
    <contact><lateral_friction value="0.5"/></contact>
    <inertial><mass value="0.0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="0 0 -0.006"/><geometry><box size="1.2 1.2 0.012"/></geometry>
      <material name="table"><color rgba="0.85 0.85 0.85 1"/></material></visual>
    <collision><origin xyz="0 0 -0.006"/><geometry><box size="1.2 1.2 0.012"/></geometry></collision>
  </link>
</robot>
