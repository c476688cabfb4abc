<?xml version="1.0"?>
<robot name="ev_bottle_train_05">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0802"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_bottle_train_05.obj"/></geometry><material name="c"><color rgba="0.95 0.5 0.15 1"/></material></visual>
    <collision><origin xyz="0.000000 0.000000 -0.019580" rpy="0.000000 0.000000 0.000000"/><geometry><cylinder radius="0.02502" length="0.09681"/></geometry></collision>
    <collision><origin xyz="0.000000 0.000000 0.048406" rpy="0.000000 0.000000 0.000000"/><geometry><cylinder radius="0.00961" length="0.03916"/></geometry></collision>
  </link>
</robot>
