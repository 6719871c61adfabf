<?xml version="1.0"?>
<!-- AFX 7-DOF arm with a parallel-jaw gripper: iiwa-like kinematics (shoulder 0.36 m,
     upper arm 0.42 m, forearm 0.40 m), primitive geometry, solid-primitive inertias.
     Joint limits, velocity and effort limits follow a 14 kg-class collaborative arm.
     The tool frame `gripper_tcp` sits between the finger pads; its +z is the approach axis,
     its y axis the closing axis. Fingers: 0 (closed) .. 0.055 m each, 40 N force limit. -->
<robot name="afx_arm" xmlns:drake="http://drake.mit.edu">
  <link name="arm_base_link">
    <inertial>
      <origin xyz="0 0 0.079"/>
      <mass value="3.0"/>
      <inertia ixx="0.0137016" ixy="0" ixz="0" iyy="0.0137016" iyz="0" izz="0.015"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.07875" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.15750"/></geometry>
      <material><color rgba="0.2 0.2 0.22 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.07875" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.15750"/></geometry>
    </collision>
  </link>
  <link name="arm_link_1">
    <inertial>
      <origin xyz="0 0 0.10125"/>
      <mass value="4.0"/>
      <inertia ixx="0.0185688" ixy="0" ixz="0" iyy="0.0185688" iyz="0" izz="0.0098"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.10125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.16250"/></geometry>
      <material><color rgba="0.93 0.45 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.10125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.16250"/></geometry>
    </collision>
  </link>
  <joint name="arm_joint_1" type="revolute">
    <parent link="arm_base_link"/>
    <child link="arm_link_1"/>
    <origin xyz="0 0 0.1575"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96706" upper="2.96706" velocity="1.48" effort="320"/>
    <dynamics damping="0.5"/>
  </joint>
  <link name="arm_link_2">
    <inertial>
      <origin xyz="0 0 0.10225"/>
      <mass value="4.0"/>
      <inertia ixx="0.0188401" ixy="0" ixz="0" iyy="0.0188401" iyz="0" izz="0.0098"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.10225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.16450"/></geometry>
      <material><color rgba="0.75 0.76 0.78 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.10225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.16450"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07350"/></geometry>
      <material><color rgba="0.75 0.76 0.78 1"/></material>
    </visual>
  </link>
  <joint name="arm_joint_2" type="revolute">
    <parent link="arm_link_1"/>
    <child link="arm_link_2"/>
    <origin xyz="0 0 0.2025"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.09440" upper="2.09440" velocity="1.48" effort="320"/>
    <dynamics damping="0.5"/>
  </joint>
  <link name="arm_link_3">
    <inertial>
      <origin xyz="0 0 0.10775"/>
      <mass value="3.0"/>
      <inertia ixx="0.0143101" ixy="0" ixz="0" iyy="0.0143101" iyz="0" izz="0.0054"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.10775" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.17550"/></geometry>
      <material><color rgba="0.93 0.45 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.10775" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.17550"/></geometry>
    </collision>
  </link>
  <joint name="arm_joint_3" type="revolute">
    <parent link="arm_link_2"/>
    <child link="arm_link_3"/>
    <origin xyz="0 0 0.2045"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96706" upper="2.96706" velocity="1.74" effort="176"/>
    <dynamics damping="0.5"/>
  </joint>
  <link name="arm_link_4">
    <inertial>
      <origin xyz="0 0 0.09225"/>
      <mass value="2.7"/>
      <inertia ixx="0.0100891" ixy="0" ixz="0" iyy="0.0100891" iyz="0" izz="0.00486"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.09225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.14450"/></geometry>
      <material><color rgba="0.75 0.76 0.78 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.09225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.14450"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06300"/></geometry>
      <material><color rgba="0.75 0.76 0.78 1"/></material>
    </visual>
  </link>
  <joint name="arm_joint_4" type="revolute">
    <parent link="arm_link_3"/>
    <child link="arm_link_4"/>
    <origin xyz="0 0 0.2155"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.09440" upper="2.09440" velocity="1.3" effort="176"/>
    <dynamics damping="0.5"/>
  </joint>
  <link name="arm_link_5">
    <inertial>
      <origin xyz="0 0 0.10775"/>
      <mass value="1.7"/>
      <inertia ixx="0.00786466" ixy="0" ixz="0" iyy="0.00786466" iyz="0" izz="0.00257125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.10775" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.17550"/></geometry>
      <material><color rgba="0.93 0.45 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.10775" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.17550"/></geometry>
    </collision>
  </link>
  <joint name="arm_joint_5" type="revolute">
    <parent link="arm_link_4"/>
    <child link="arm_link_5"/>
    <origin xyz="0 0 0.1845"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96706" upper="2.96706" velocity="2.27" effort="110"/>
    <dynamics damping="0.5"/>
  </joint>
  <link name="arm_link_6">
    <inertial>
      <origin xyz="0 0 0.04050"/>
      <mass value="1.8"/>
      <inertia ixx="0.00210915" ixy="0" ixz="0" iyy="0.00210915" iyz="0" izz="0.00225"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.04050" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.08100"/></geometry>
      <material><color rgba="0.75 0.76 0.78 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.04050" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.08100"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05250"/></geometry>
      <material><color rgba="0.75 0.76 0.78 1"/></material>
    </visual>
  </link>
  <joint name="arm_joint_6" type="revolute">
    <parent link="arm_link_5"/>
    <child link="arm_link_6"/>
    <origin xyz="0 0 0.2155"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.09440" upper="2.09440" velocity="2.36" effort="40"/>
    <dynamics damping="0.5"/>
  </joint>
  <link name="arm_link_7">
    <inertial>
      <origin xyz="0 0 0.02250"/>
      <mass value="0.4"/>
      <inertia ixx="0.00027" ixy="0" ixz="0" iyy="0.00027" iyz="0" izz="0.000405"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02250" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.04500"/></geometry>
      <material><color rgba="0.93 0.45 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.02250" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.04500"/></geometry>
    </collision>
  </link>
  <joint name="arm_joint_7" type="revolute">
    <parent link="arm_link_6"/>
    <child link="arm_link_7"/>
    <origin xyz="0 0 0.081"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05433" upper="3.05433" velocity="2.36" effort="40"/>
    <dynamics damping="0.5"/>
  </joint>
  <link name="gripper_palm">
    <inertial>
      <origin xyz="0 0 0.02"/>
      <mass value="0.6"/>
      <inertia ixx="0.00136" ixy="0" ixz="0" iyy="0.00026" iyz="0" izz="0.00146"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.06 0.16 0.04"/></geometry>
      <material><color rgba="0.2 0.2 0.22 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.06 0.16 0.04"/></geometry>
    </collision>
  </link>
  <joint name="gripper_mount" type="fixed">
    <parent link="arm_link_7"/>
    <child link="gripper_palm"/>
    <origin xyz="0 0 0.045"/>
  </joint>
  <link name="finger_left">
    <inertial>
      <origin xyz="0 0.0085 0.035"/>
      <mass value="0.05"/>
      <inertia ixx="2.13542e-05" ixy="0" ixz="0" iyy="2.20833e-05" iyz="0" izz="2.60417e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0.0085 0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.015 0.07"/></geometry>
      <material><color rgba="0.75 0.76 0.78 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0.0085 0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.015 0.07"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
        <drake:compliant_hydroelastic/>
        <drake:hydroelastic_modulus value="1.0e7"/>
        <drake:hunt_crossley_dissipation value="5.0"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="finger_left_joint" type="prismatic">
    <parent link="gripper_palm"/>
    <child link="finger_left"/>
    <origin xyz="0 0 0.04"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.055" velocity="0.2" effort="40"/>
    <dynamics damping="2"/>
  </joint>
  <link name="finger_right">
    <inertial>
      <origin xyz="0 -0.0085 0.035"/>
      <mass value="0.05"/>
      <inertia ixx="2.13542e-05" ixy="0" ixz="0" iyy="2.20833e-05" iyz="0" izz="2.60417e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.0085 0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.015 0.07"/></geometry>
      <material><color rgba="0.75 0.76 0.78 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 -0.0085 0.035" rpy="0 0 0"/>
      <geometry><box size="0.02 0.015 0.07"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
        <drake:compliant_hydroelastic/>
        <drake:hydroelastic_modulus value="1.0e7"/>
        <drake:hunt_crossley_dissipation value="5.0"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="finger_right_joint" type="prismatic">
    <parent link="gripper_palm"/>
    <child link="finger_right"/>
    <origin xyz="0 0 0.04"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.055" velocity="0.2" effort="40"/>
    <dynamics damping="2"/>
  </joint>
  <link name="gripper_tcp"/>
  <joint name="gripper_tcp_joint" type="fixed">
    <parent link="gripper_palm"/>
    <child link="gripper_tcp"/>
    <origin xyz="0 0 0.09"/>
  </joint>
  <transmission name="arm_joint_1_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="arm_joint_1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="arm_joint_1_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="arm_joint_2_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="arm_joint_2"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="arm_joint_2_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="arm_joint_3_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="arm_joint_3"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="arm_joint_3_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="arm_joint_4_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="arm_joint_4"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="arm_joint_4_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="arm_joint_5_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="arm_joint_5"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="arm_joint_5_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="arm_joint_6_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="arm_joint_6"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="arm_joint_6_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="arm_joint_7_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="arm_joint_7"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="arm_joint_7_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="finger_left_joint_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="finger_left_joint"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="finger_left_joint_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <transmission name="finger_right_joint_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="finger_right_joint"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="finger_right_joint_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
</robot>
