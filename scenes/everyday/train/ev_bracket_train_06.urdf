<?xml version="1.0"?>
<robot name="ev_bracket_train_06">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0265"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_bracket_train_06.obj"/></geometry><material name="c"><color rgba="0.9 0.7 0.2 1"/></material></visual>
    <collision><origin xyz="0.000000 -0.028265 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.06350 0.01926 0.02860"/></geometry></collision>
    <collision><origin xyz="-0.022121 0.009630 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.01926 0.05653 0.02860"/></geometry></collision>
  </link>
</robot>
