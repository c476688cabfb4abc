<?xml version="1.0"?>
<robot name="ev_mug_test_01">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0673"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_mug_test_01.obj"/></geometry><material name="c"><color rgba="0.3 0.75 0.35 1"/></material></visual>
    <collision><origin xyz="0.024882 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.00500 0.02368 0.09854"/></geometry></collision>
    <collision><origin xyz="0.020212 0.017430 0.000000" rpy="0.000000 0.000000 0.523599"/><geometry><box size="0.00500 0.02368 0.09854"/></geometry></collision>
    <collision><origin xyz="0.007453 0.030189 0.000000" rpy="0.000000 0.000000 1.047198"/><geometry><box size="0.00500 0.02368 0.09854"/></geometry></collision>
    <collision><origin xyz="-0.009977 0.034860 0.000000" rpy="0.000000 0.000000 1.570796"/><geometry><box size="0.00500 0.02368 0.09854"/></geometry></collision>
    <collision><origin xyz="-0.027407 0.030189 0.000000" rpy="0.000000 0.000000 2.094395"/><geometry><box size="0.00500 0.02368 0.09854"/></geometry></collision>
    <collision><origin xyz="-0.040166 0.017430 0.000000" rpy="0.000000 0.000000 2.617994"/><geometry><box size="0.00500 0.02368 0.09854"/></geometry></collision>
    <collision><origin xyz="-0.044837 0.000000 0.000000" rpy="0.000000 0.000000 3.141593"/><geometry><box size="0.00500 0.02368 0.09854"/></geometry></collision>
    <collision><origin xyz="-0.040166 -0.017430 0.000000" rpy="0.000000 0.000000 -2.617994"/><geometry><box size="0.00500 0.02368 0.09854"/></geometry></collision>
    <collision><origin xyz="-0.027407 -0.030189 0.000000" rpy="0.000000 0.000000 -2.094395"/><geometry><box size="0.00500 0.02368 0.09854"/></geometry></collision>
    <collision><origin xyz="-0.009977 -0.034860 0.000000" rpy="0.000000 0.000000 -1.570796"/><geometry><box size="0.00500 0.02368 0.09854"/></geometry></collision>
    <collision><origin xyz="0.007453 -0.030189 0.000000" rpy="0.000000 0.000000 -1.047198"/><geometry><box size="0.00500 0.02368 0.09854"/></geometry></collision>
    <collision><origin xyz="0.020212 -0.017430 0.000000" rpy="0.000000 0.000000 -0.523599"/><geometry><box size="0.00500 0.02368 0.09854"/></geometry></collision>
    <collision><origin xyz="-0.009977 0.000000 -0.046771" rpy="0.000000 0.000000 0.000000"/><geometry><cylinder radius="0.03486" length="0.00500"/></geometry></collision>
    <collision><origin xyz="0.044252 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.00800 0.01200 0.05912"/></geometry></collision>
    <collision><origin xyz="0.034567 0.000000 0.029562" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.01937 0.01200 0.00800"/></geometry></collision>
    <collision><origin xyz="0.034567 0.000000 -0.029562" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.01937 0.01200 0.00800"/></geometry></collision>
  </link>
</robot>
