<?xml version="1.0"?>
<robot name="ev_bracket_train_00">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0200"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_bracket_train_00.obj"/></geometry><material name="c"><color rgba="0.6 0.35 0.75 1"/></material></visual>
    <collision><origin xyz="0.000000 -0.027239 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.06923 0.01307 0.02647"/></geometry></collision>
    <collision><origin xyz="-0.028078 0.006536 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.01307 0.05448 0.02647"/></geometry></collision>
  </link>
</robot>
