<?xml version="1.0"?>
<robot name="ev_mug_train_00">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0594"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_mug_train_00.obj"/></geometry><material name="c"><color rgba="0.2 0.7 0.7 1"/></material></visual>
    <collision><origin xyz="0.023893 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.00500 0.02327 0.08697"/></geometry></collision>
    <collision><origin xyz="0.019325 0.017049 0.000000" rpy="0.000000 0.000000 0.523599"/><geometry><box size="0.00500 0.02327 0.08697"/></geometry></collision>
    <collision><origin xyz="0.006844 0.029530 0.000000" rpy="0.000000 0.000000 1.047198"/><geometry><box size="0.00500 0.02327 0.08697"/></geometry></collision>
    <collision><origin xyz="-0.010205 0.034098 0.000000" rpy="0.000000 0.000000 1.570796"/><geometry><box size="0.00500 0.02327 0.08697"/></geometry></collision>
    <collision><origin xyz="-0.027254 0.029530 0.000000" rpy="0.000000 0.000000 2.094395"/><geometry><box size="0.00500 0.02327 0.08697"/></geometry></collision>
    <collision><origin xyz="-0.039735 0.017049 0.000000" rpy="0.000000 0.000000 2.617994"/><geometry><box size="0.00500 0.02327 0.08697"/></geometry></collision>
    <collision><origin xyz="-0.044303 0.000000 0.000000" rpy="0.000000 0.000000 3.141593"/><geometry><box size="0.00500 0.02327 0.08697"/></geometry></collision>
    <collision><origin xyz="-0.039735 -0.017049 0.000000" rpy="0.000000 0.000000 -2.617994"/><geometry><box size="0.00500 0.02327 0.08697"/></geometry></collision>
    <collision><origin xyz="-0.027254 -0.029530 0.000000" rpy="0.000000 0.000000 -2.094395"/><geometry><box size="0.00500 0.02327 0.08697"/></geometry></collision>
    <collision><origin xyz="-0.010205 -0.034098 0.000000" rpy="0.000000 0.000000 -1.570796"/><geometry><box size="0.00500 0.02327 0.08697"/></geometry></collision>
    <collision><origin xyz="0.006844 -0.029530 0.000000" rpy="0.000000 0.000000 -1.047198"/><geometry><box size="0.00500 0.02327 0.08697"/></geometry></collision>
    <collision><origin xyz="0.019325 -0.017049 0.000000" rpy="0.000000 0.000000 -0.523599"/><geometry><box size="0.00500 0.02327 0.08697"/></geometry></collision>
    <collision><origin xyz="-0.010205 0.000000 -0.040987" rpy="0.000000 0.000000 0.000000"/><geometry><cylinder radius="0.03410" length="0.00500"/></geometry></collision>
    <collision><origin xyz="0.043718 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.00800 0.01200 0.05218"/></geometry></collision>
    <collision><origin xyz="0.033806 0.000000 0.026092" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.01983 0.01200 0.00800"/></geometry></collision>
    <collision><origin xyz="0.033806 0.000000 -0.026092" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.01983 0.01200 0.00800"/></geometry></collision>
  </link>
</robot>
