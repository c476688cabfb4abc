<?xml version="1.0"?>
<robot name="ev_tool_train_04">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0407"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_tool_train_04.obj"/></geometry><material name="c"><color rgba="0.25 0.55 0.85 1"/></material></visual>
    <collision><origin xyz="0.000000 -0.016994 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.02018 0.12759 0.01614"/></geometry></collision>
    <collision><origin xyz="0.000000 0.061296 0.000000" rpy="0.000000 0.000000 1.570796"/><geometry><box size="0.03899 0.06688 0.02306"/></geometry></collision>
  </link>
</robot>
