<?xml version="1.0"?>
<robot name="block_cylinder">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.025"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><cylinder radius="0.015" length="0.06"/></geometry><material name="c"><color rgba="0.3 0.75 0.35 1"/></material></visual>
    <collision><geometry><cylinder radius="0.015" length="0.06"/></geometry></collision>
  </link>
</robot>
