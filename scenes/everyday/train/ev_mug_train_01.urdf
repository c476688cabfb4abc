<?xml version="1.0"?>
<robot name="ev_mug_train_01">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0524"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_mug_train_01.obj"/></geometry><material name="c"><color rgba="0.5 0.5 0.5 1"/></material></visual>
    <collision><origin xyz="0.022611 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.00500 0.02342 0.07404"/></geometry></collision>
    <collision><origin xyz="0.018007 0.017182 0.000000" rpy="0.000000 0.000000 0.523599"/><geometry><box size="0.00500 0.02342 0.07404"/></geometry></collision>
    <collision><origin xyz="0.005429 0.029760 0.000000" rpy="0.000000 0.000000 1.047198"/><geometry><box size="0.00500 0.02342 0.07404"/></geometry></collision>
    <collision><origin xyz="-0.011753 0.034364 0.000000" rpy="0.000000 0.000000 1.570796"/><geometry><box size="0.00500 0.02342 0.07404"/></geometry></collision>
    <collision><origin xyz="-0.028934 0.029760 0.000000" rpy="0.000000 0.000000 2.094395"/><geometry><box size="0.00500 0.02342 0.07404"/></geometry></collision>
    <collision><origin xyz="-0.041512 0.017182 0.000000" rpy="0.000000 0.000000 2.617994"/><geometry><box size="0.00500 0.02342 0.07404"/></geometry></collision>
    <collision><origin xyz="-0.046116 0.000000 0.000000" rpy="0.000000 0.000000 3.141593"/><geometry><box size="0.00500 0.02342 0.07404"/></geometry></collision>
    <collision><origin xyz="-0.041512 -0.017182 0.000000" rpy="0.000000 0.000000 -2.617994"/><geometry><box size="0.00500 0.02342 0.07404"/></geometry></collision>
    <collision><origin xyz="-0.028934 -0.029760 0.000000" rpy="0.000000 0.000000 -2.094395"/><geometry><box size="0.00500 0.02342 0.07404"/></geometry></collision>
    <collision><origin xyz="-0.011753 -0.034364 0.000000" rpy="0.000000 0.000000 -1.570796"/><geometry><box size="0.00500 0.02342 0.07404"/></geometry></collision>
    <collision><origin xyz="0.005429 -0.029760 0.000000" rpy="0.000000 0.000000 -1.047198"/><geometry><box size="0.00500 0.02342 0.07404"/></geometry></collision>
    <collision><origin xyz="0.018007 -0.017182 0.000000" rpy="0.000000 0.000000 -0.523599"/><geometry><box size="0.00500 0.02342 0.07404"/></geometry></collision>
    <collision><origin xyz="-0.011753 0.000000 -0.034522" rpy="0.000000 0.000000 0.000000"/><geometry><cylinder radius="0.03436" length="0.00500"/></geometry></collision>
    <collision><origin xyz="0.045531 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.00800 0.01200 0.04443"/></geometry></collision>
    <collision><origin xyz="0.034071 0.000000 0.022213" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.02292 0.01200 0.00800"/></geometry></collision>
    <collision><origin xyz="0.034071 0.000000 -0.022213" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.02292 0.01200 0.00800"/></geometry></collision>
  </link>
</robot>
