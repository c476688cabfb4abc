<?xml version="1.0"?>
<robot name="ev_bracket_train_04">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0449"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_bracket_train_04.obj"/></geometry><material name="c"><color rgba="0.85 0.3 0.25 1"/></material></visual>
    <collision><origin xyz="0.000000 -0.037438 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.09722 0.01852 0.03522"/></geometry></collision>
    <collision><origin xyz="-0.039347 0.009261 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.01852 0.07488 0.03522"/></geometry></collision>
  </link>
</robot>
