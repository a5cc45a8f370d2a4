<?xml version="1.0"?>
<!-- e-puck-like differential-drive robot for backends/pybullet3d.py, built from primitives.
     Rendered by backends.pybullet3d.robot_urdf(spec) with str.format (fields from RobotSpec).
     Units: config units (lengths), kg, rad. Front is +x, up is +z; the base frame sits on the wheel axle.
     Joint 0 = right wheel (y = -b/2), joint 1 = left wheel (y = +b/2), both about +y, so a positive
     speed rolls the robot forward. Link 2 holds the two casters (own link: own friction 0 and collision
     group). The IR devices (sector headings 0/90/180/270 deg on the body radius) and the LED ring are
     visual shapes of the body link, not links of their own: every link of a Featherstone multibody costs
     solver time each step. Body visual shape 0 is the body, 1 the LED ring (its colour follows
     set_led_colors through changeVisualShape(shapeIndex=1)), 2-5 the IR devices. -->
<robot name="epuck_like">
  <material name="body"><color rgba="0.85 0.85 0.80 1"/></material>
  <material name="wheel"><color rgba="0.15 0.15 0.15 1"/></material>
  <material name="device"><color rgba="0.10 0.10 0.10 1"/></material>
  <material name="led"><color rgba="0.30 0.30 0.30 1"/></material>

  <link name="body">
    <inertial>
      <origin xyz="0 0 -0.047"/>
      <mass value="0.26997"/>
      <inertia ixx="0.00223400175" ixy="0" ixz="0" iyy="0.00223400175" iyz="0" izz="0.003455616"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.008"/>
      <geometry><cylinder radius="0.16" length="0.15"/></geometry>
      <material name="body"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.093"/>
      <geometry><cylinder radius="0.12" length="0.02"/></geometry>
      <material name="led"/>
    </visual>
    <visual>
      <origin xyz="0.16 0 0.008" rpy="0 0 0"/>
      <geometry><box size="0.02 0.04 0.025"/></geometry>
      <material name="device"/>
    </visual>
    <visual>
      <origin xyz="9.797174393e-18 0.16 0.008" rpy="0 0 1.570796327"/>
      <geometry><box size="0.02 0.04 0.025"/></geometry>
      <material name="device"/>
    </visual>
    <visual>
      <origin xyz="-0.16 1.959434879e-17 0.008" rpy="0 0 3.141592654"/>
      <geometry><box size="0.02 0.04 0.025"/></geometry>
      <material name="device"/>
    </visual>
    <visual>
      <origin xyz="-2.939152318e-17 -0.16 0.008" rpy="0 0 4.71238898"/>
      <geometry><box size="0.02 0.04 0.025"/></geometry>
      <material name="device"/>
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
