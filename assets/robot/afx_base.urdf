<?xml version="1.0"?>
<!-- AFX holonomic mobile base: planar x, y, yaw joints from the world (no wheels are
     simulated; the base floats 2 cm above the floor), a mast carrying a tilting head with
     the head camera, and the frame `arm_mount` where the arm is welded. Positive head tilt
     looks down. The camera link follows the body convention x forward, z up; the station
     adds the optical-frame rotation. -->
<robot name="afx_base" xmlns:drake="http://drake.mit.edu">
  <link name="base_x_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.00166667" ixy="0" ixz="0" iyy="0.00166667" iyz="0" izz="0.00166667"/>
    </inertial>
  </link>
  <link name="base_y_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.00166667" ixy="0" ixz="0" iyy="0.00166667" iyz="0" izz="0.00166667"/>
    </inertial>
  </link>
  <joint name="base_x" type="prismatic">
    <parent link="world"/>
    <child link="base_x_link"/>
    <axis xyz="1 0 0"/>
    <limit lower="-20" upper="20" velocity="0.6" effort="600"/>
  </joint>
  <joint name="base_y" type="prismatic">
    <parent link="base_x_link"/>
    <child link="base_y_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-20" upper="20" velocity="0.6" effort="600"/>
  </joint>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.185"/>
      <mass value="45.0"/>
      <inertia ixx="1.34588" ixy="0" ixz="0" iyy="1.75838" iyz="0" izz="2.2875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.185" rpy="0 0 0"/>
      <geometry><box size="0.6 0.5 0.33"/></geometry>
      <material><color rgba="0.2 0.2 0.22 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.185" rpy="0 0 0"/>
      <geometry><box size="0.6 0.5 0.33"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.22 0 0.85" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 1.0"/></geometry>
      <material><color rgba="0.75 0.76 0.78 1"/></material>
    </visual>
    <collision>
      <origin xyz="-0.22 0 0.85" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 1.0"/></geometry>
    </collision>
  </link>
  <!-- continuous: a base turns as often as it likes; the executor's yaw is not wrapped, and
       five full looks round (8 x 45 degrees each) used to reach a +-10 pi limit -->
  <joint name="base_yaw" type="continuous">
    <parent link="base_y_link"/>
    <child link="base_link"/>
    <axis xyz="0 0 1"/>
    <limit velocity="1.0" effort="200"/>
  </joint>
  <link name="head_link">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.00290667" ixy="0" ixz="0" iyy="0.000906667" iyz="0" izz="0.00333333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.2 0.06"/></geometry>
      <material><color rgba="0.93 0.45 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.2 0.06"/></geometry>
    </collision>
  </link>
  <joint name="head_tilt" type="revolute">
    <parent link="base_link"/>
    <child link="head_link"/>
    <origin xyz="-0.17 0 1.39"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5236" upper="1.3090" velocity="1.5" effort="20"/>
    <dynamics damping="0.2"/>
  </joint>
  <link name="head_camera_link"/>
  <joint name="head_camera_joint" type="fixed">
    <parent link="head_link"/>
    <child link="head_camera_link"/>
    <origin xyz="0.055 0 0"/>
  </joint>
  <link name="arm_mount"/>
  <joint name="arm_mount_joint" type="fixed">
    <parent link="base_link"/>
    <child link="arm_mount"/>
    <origin xyz="0.16 -0.14 0.35"/>
  </joint>
  <transmission name="base_x_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="base_x"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="base_x_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="base_y_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="base_y"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="base_y_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="base_yaw_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="base_yaw"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="base_yaw_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="head_tilt_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="head_tilt"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="head_tilt_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
</robot>
