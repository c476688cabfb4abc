<?xml version="1.0"?>
<robot name="ev_mug_test_00">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0737"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_mug_test_00.obj"/></geometry><material name="c"><color rgba="0.9 0.7 0.2 1"/></material></visual>
    <collision><origin xyz="0.027126 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.00500 0.02637 0.09438"/></geometry></collision>
    <collision><origin xyz="0.021784 0.019937 0.000000" rpy="0.000000 0.000000 0.523599"/><geometry><box size="0.00500 0.02637 0.09438"/></geometry></collision>
    <collision><origin xyz="0.007190 0.034531 0.000000" rpy="0.000000 0.000000 1.047198"/><geometry><box size="0.00500 0.02637 0.09438"/></geometry></collision>
    <collision><origin xyz="-0.012747 0.039873 0.000000" rpy="0.000000 0.000000 1.570796"/><geometry><box size="0.00500 0.02637 0.09438"/></geometry></collision>
    <collision><origin xyz="-0.032684 0.034531 0.000000" rpy="0.000000 0.000000 2.094395"/><geometry><box size="0.00500 0.02637 0.09438"/></geometry></collision>
    <collision><origin xyz="-0.047278 0.019937 0.000000" rpy="0.000000 0.000000 2.617994"/><geometry><box size="0.00500 0.02637 0.09438"/></geometry></collision>
    <collision><origin xyz="-0.052620 0.000000 0.000000" rpy="0.000000 0.000000 3.141593"/><geometry><box size="0.00500 0.02637 0.09438"/></geometry></collision>
    <collision><origin xyz="-0.047278 -0.019937 0.000000" rpy="0.000000 0.000000 -2.617994"/><geometry><box size="0.00500 0.02637 0.09438"/></geometry></collision>
    <collision><origin xyz="-0.032684 -0.034531 0.000000" rpy="0.000000 0.000000 -2.094395"/><geometry><box size="0.00500 0.02637 0.09438"/></geometry></collision>
    <collision><origin xyz="-0.012747 -0.039873 0.000000" rpy="0.000000 0.000000 -1.570796"/><geometry><box size="0.00500 0.02637 0.09438"/></geometry></collision>
    <collision><origin xyz="0.007190 -0.034531 0.000000" rpy="0.000000 0.000000 -1.047198"/><geometry><box size="0.00500 0.02637 0.09438"/></geometry></collision>
    <collision><origin xyz="0.021784 -0.019937 0.000000" rpy="0.000000 0.000000 -0.523599"/><geometry><box size="0.00500 0.02637 0.09438"/></geometry></collision>
    <collision><origin xyz="-0.012747 0.000000 -0.044690" rpy="0.000000 0.000000 0.000000"/><geometry><cylinder radius="0.03987" length="0.00500"/></geometry></collision>
    <collision><origin xyz="0.052035 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.00800 0.01200 0.05663"/></geometry></collision>
    <collision><origin xyz="0.039581 0.000000 0.028314" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.02491 0.01200 0.00800"/></geometry></collision>
    <collision><origin xyz="0.039581 0.000000 -0.028314" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.02491 0.01200 0.00800"/></geometry></collision>
  </link>
</robot>
