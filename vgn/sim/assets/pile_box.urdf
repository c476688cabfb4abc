<?xml version="1.0"?>
<!-- The open box that piles are dropped into: four walls, outer bounds [0, 0.26] m in x and y, 0.13 m high. -->
<robot name="vgn_pile_box">
  <link name="base_link">
    <inertial><mass value="0.0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="0.0020 0.1300 0.0650"/><geometry><box size="0.0040 0.2600 0.1300"/></geometry><material name="box"><color rgba="0.6 0.6 0.7 0.3"/></material></visual>
    <collision><origin xyz="0.0020 0.1300 0.0650"/><geometry><box size="0.0040 0.2600 0.1300"/></geometry></collision>
    <visual><origin xyz="0.2580 0.1300 0.0650"/><geometry><box size="0.0040 0.2600 0.1300"/></geometry><material name="box"><color rgba="0.6 0.6 0.7 0.3"/></material></visual>
    <collision><origin xyz="0.2580 0.1300 0.0650"/><geometry><box size="0.0040 0.2600 0.1300"/></geometry></collision>
    <visual><origin xyz="0.1300 0.0020 0.0650"/><geometry><box size="0.2600 0.0040 0.1300"/></geometry><material name="box"><color rgba="0.6 0.6 0.7 0.3"/></material></visual>
    <collision><origin xyz="0.1300 0.0020 0.0650"/><geometry><box size="0.2600 0.0040 0.1300"/></geometry></collision>
    <visual><origin xyz="0.1300 0.2580 0.0650"/><geometry><box size="0.2600 0.0040 0.1300"/></geometry><material name="box"><color rgba="0.6 0.6 0.7 0.3"/></material></visual>
    <collision><origin xyz="0.1300 0.2580 0.0650"/><geometry><box size="0.2600 0.0040 0.1300"/></geometry></collision>
  </link>
</robot>
