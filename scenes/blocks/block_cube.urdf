<?xml version="1.0"?>
<robot name="block_cube">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.02"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><box size="0.03 0.03 0.03"/></geometry><material name="c"><color rgba="0.85 0.3 0.25 1"/></material></visual>
    <collision><geometry><box size="0.03 0.03 0.03"/></geometry></collision>
  </link>
</robot>
