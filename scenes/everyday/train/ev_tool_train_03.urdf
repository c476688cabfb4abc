<?xml version="1.0"?>
<robot name="ev_tool_train_03">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0487"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_tool_train_03.obj"/></geometry><material name="c"><color rgba="0.85 0.3 0.25 1"/></material></visual>
    <collision><origin xyz="0.000000 -0.014804 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.01939 0.15058 0.01551"/></geometry></collision>
    <collision><origin xyz="0.000000 0.072790 0.000000" rpy="0.000000 0.000000 1.570796"/><geometry><box size="0.03461 0.06903 0.03200"/></geometry></collision>
  </link>
</robot>
