<?xml version="1.0"?>
<robot name="ev_mug_train_05">
  <link name="base_link">
    <contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>
      <contact_cfm value="0.0"/><contact_erp value="1.0"/></contact>
    <inertial><mass value="0.0533"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><mesh filename="ev_mug_train_05.obj"/></geometry><material name="c"><color rgba="0.3 0.75 0.35 1"/></material></visual>
    <collision><origin xyz="0.024188 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.00500 0.02411 0.07264"/></geometry></collision>
    <collision><origin xyz="0.019412 0.017826 0.000000" rpy="0.000000 0.000000 0.523599"/><geometry><box size="0.00500 0.02411 0.07264"/></geometry></collision>
    <collision><origin xyz="0.006362 0.030875 0.000000" rpy="0.000000 0.000000 1.047198"/><geometry><box size="0.00500 0.02411 0.07264"/></geometry></collision>
    <collision><origin xyz="-0.011463 0.035651 0.000000" rpy="0.000000 0.000000 1.570796"/><geometry><box size="0.00500 0.02411 0.07264"/></geometry></collision>
    <collision><origin xyz="-0.029289 0.030875 0.000000" rpy="0.000000 0.000000 2.094395"/><geometry><box size="0.00500 0.02411 0.07264"/></geometry></collision>
    <collision><origin xyz="-0.042338 0.017826 0.000000" rpy="0.000000 0.000000 2.617994"/><geometry><box size="0.00500 0.02411 0.07264"/></geometry></collision>
    <collision><origin xyz="-0.047114 0.000000 0.000000" rpy="0.000000 0.000000 3.141593"/><geometry><box size="0.00500 0.02411 0.07264"/></geometry></collision>
    <collision><origin xyz="-0.042338 -0.017826 0.000000" rpy="0.000000 0.000000 -2.617994"/><geometry><box size="0.00500 0.02411 0.07264"/></geometry></collision>
    <collision><origin xyz="-0.029289 -0.030875 0.000000" rpy="0.000000 0.000000 -2.094395"/><geometry><box size="0.00500 0.02411 0.07264"/></geometry></collision>
    <collision><origin xyz="-0.011463 -0.035651 0.000000" rpy="0.000000 0.000000 -1.570796"/><geometry><box size="0.00500 0.02411 0.07264"/></geometry></collision>
    <collision><origin xyz="0.006362 -0.030875 0.000000" rpy="0.000000 0.000000 -1.047198"/><geometry><box size="0.00500 0.02411 0.07264"/></geometry></collision>
    <collision><origin xyz="0.019412 -0.017826 0.000000" rpy="0.000000 0.000000 -0.523599"/><geometry><box size="0.00500 0.02411 0.07264"/></geometry></collision>
    <collision><origin xyz="-0.011463 0.000000 -0.033820" rpy="0.000000 0.000000 0.000000"/><geometry><cylinder radius="0.03565" length="0.00500"/></geometry></collision>
    <collision><origin xyz="0.046529 0.000000 0.000000" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.00800 0.01200 0.04358"/></geometry></collision>
    <collision><origin xyz="0.035359 0.000000 0.021792" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.02234 0.01200 0.00800"/></geometry></collision>
    <collision><origin xyz="0.035359 0.000000 -0.021792" rpy="0.000000 0.000000 0.000000"/><geometry><box size="0.02234 0.01200 0.00800"/></geometry></collision>
  </link>
</robot>
