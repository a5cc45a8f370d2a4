<?xml version="1.0"?>
<!-- e-puck-like differential-drive robot for backends/pybullet3d.py, built from primitives.
     Rendered by backends.pybullet3d.robot_urdf(spec) with str.format (fields from RobotSpec).
     Units: config units (lengths), kg, rad. Front is +x, up is +z; the base frame sits on the wheel axle.
     Joint 0 = right wheel (y = -b/2), joint 1 = left wheel (y = +b/2), both about +y, so a positive
     speed rolls the robot forward. Links 2-5 are the IR devices at sector headings 0/90/180/270 deg on the
     body radius, link 6 is the LED ring (its colour follows set_led_colors), link 7 holds the casters. -->
<robot name="epuck_like">
  <material name="body"><color rgba="0.85 0.85 0.80 1"/></material>
  <material name="wheel"><color rgba="0.15 0.15 0.15 1"/></material>
  <material name="device"><color rgba="0.10 0.10 0.10 1"/></material>
  <material name="led"><color rgba="0.30 0.30 0.30 1"/></material>

  <link name="body">
    <inertial>
      <origin xyz="0 0 -0.047"/>
      <mass value="0.26982"/>
      <inertia ixx="0.0022327605" ixy="0" ixz="0" iyy="0.0022327605" iyz="0" izz="0.003453696"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.008"/>
      <geometry><cylinder radius="0.16" length="0.15"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.008"/>
      <geometry><cylinder radius="0.16" length="0.15"/></geometry>
    </collision>
  </link>

  <link name="right_wheel">
    <inertial>
      <mass value="0.015"/>
      <inertia ixx="2.273375e-05" ixy="0" ixz="0" iyy="4.44675e-05" iyz="0" izz="2.273375e-05"/>
    </inertial>
    <visual>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.077" length="0.02"/></geometry>
      <material name="wheel"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.077"/></geometry>
    </collision>
  </link>
  <joint name="right_wheel_joint" type="continuous">
    <parent link="body"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.12 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="left_wheel">
    <inertial>
      <mass value="0.015"/>
      <inertia ixx="2.273375e-05" ixy="0" ixz="0" iyy="4.44675e-05" iyz="0" izz="2.273375e-05"/>
    </inertial>
    <visual>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.077" length="0.02"/></geometry>
      <material name="wheel"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.077"/></geometry>
    </collision>
  </link>
  <joint name="left_wheel_joint" type="continuous">
    <parent link="body"/>
    <child link="left_wheel"/>
    <origin xyz="0 0.12 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="ir_0">
    <inertial>
      <mass value="3e-05"/>
      <inertia ixx="3e-09" ixy="0" ixz="0" iyy="3e-09" iyz="0" izz="3e-09"/>
    </inertial>
    <visual>
      <geometry><box size="0.02 0.04 0.025"/></geometry>
      <material name="device"/>
    </visual>
  </link>
  <joint name="ir_0_joint" type="fixed">
    <parent link="body"/>
    <child link="ir_0"/>
    <origin xyz="0.16 0 0.008" rpy="0 0 0"/>
  </joint>
  <link name="ir_1">
    <inertial>
      <mass value="3e-05"/>
      <inertia ixx="3e-09" ixy="0" ixz="0" iyy="3e-09" iyz="0" izz="3e-09"/>
    </inertial>
    <visual>
      <geometry><box size="0.02 0.04 0.025"/></geometry>
      <material name="device"/>
    </visual>
  </link>
  <joint name="ir_1_joint" type="fixed">
    <parent link="body"/>
    <child link="ir_1"/>
    <origin xyz="9.797174393e-18 0.16 0.008" rpy="0 0 1.570796327"/>
  </joint>
  <link name="ir_2">
    <inertial>
      <mass value="3e-05"/>
      <inertia ixx="3e-09" ixy="0" ixz="0" iyy="3e-09" iyz="0" izz="3e-09"/>
    </inertial>
    <visual>
      <geometry><box size="0.02 0.04 0.025"/></geometry>
      <material name="device"/>
    </visual>
  </link>
  <joint name="ir_2_joint" type="fixed">
    <parent link="body"/>
    <child link="ir_2"/>
    <origin xyz="-0.16 1.959434879e-17 0.008" rpy="0 0 3.141592654"/>
  </joint>
  <link name="ir_3">
    <inertial>
      <mass value="3e-05"/>
      <inertia ixx="3e-09" ixy="0" ixz="0" iyy="3e-09" iyz="0" izz="3e-09"/>
    </inertial>
    <visual>
      <geometry><box size="0.02 0.04 0.025"/></geometry>
      <material name="device"/>
    </visual>
  </link>
  <joint name="ir_3_joint" type="fixed">
    <parent link="body"/>
    <child link="ir_3"/>
    <origin xyz="-2.939152318e-17 -0.16 0.008" rpy="0 0 4.71238898"/>
  </joint>

  <link name="led_ring">
    <inertial>
      <mass value="3e-05"/>
      <inertia ixx="3e-09" ixy="0" ixz="0" iyy="3e-09" iyz="0" izz="3e-09"/>
    </inertial>
    <visual>
      <geometry><cylinder radius="0.12" length="0.02"/></geometry>
      <material name="led"/>
    </visual>
  </link>
  <joint name="led_ring_joint" type="fixed">
    <parent link="body"/>
    <child link="led_ring"/>
    <origin xyz="0 0 0.093"/>
  </joint>

  <link name="casters">
    <inertial>
      <mass value="3e-05"/>
      <inertia ixx="3e-09" ixy="0" ixz="0" iyy="3e-09" iyz="0" izz="3e-09"/>
    </inertial>
    <visual>
      <origin xyz="0.115 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="wheel"/>
    </visual>
    <visual>
      <origin xyz="-0.115 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="wheel"/>
    </visual>
    <collision>
      <origin xyz="0.115 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.115 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
  <joint name="casters_joint" type="fixed">
    <parent link="body"/>
    <child link="casters"/>
    <origin xyz="0 0 -0.05"/>
  </joint>
</robot>
