<?xml version="1.0"?>
<robot name="ev_box_train_06">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0486"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_box_train_06.obj"/></geometry><material name="c"><color rgba="0.2 0.7 0.7 1"/></material></visual>
    <collision><origin xyz="0.000000 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.04290 0.05627 0.05032"/></geometry></collision>
  </link>
</robot>
