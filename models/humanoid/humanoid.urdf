<?xml version="1.0"?>
<!--
  contactgym humanoid: an HRP-2-sized humanoid written for this project.
  30 actuated revolute joints (legs 6+6, chest 2, neck 2, arms 6+6, grippers 1+1).
  Conventions: x forward, y left, z up; SI units; angles in rad.
  Zero configuration: standing straight, arms hanging, feet flat, sole plane
  0.815 m below the base_link origin; top of the head 1.54 m above the soles.
  base_link is the floating base (the loader adds the free-flyer joint).
  Inertias are those of the collision primitives at uniform density per link.
  Frames (links on fixed joints, no inertial): l_sole, r_sole, l_gripper_pad,
  r_gripper_pad, head_camera; the chest frame is the body link "chest".
  See README.md in this directory for the dimensions and their sources.
-->
<robot name="contactgym_humanoid">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <mass value="9.6"/>
      <inertia ixx="0.0656" ixy="0" ixz="0" iyy="0.04352" iyz="0" izz="0.08608"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><box size="0.2 0.26 0.12"/></geometry>
      <material name="dark"><color rgba="0.25 0.25 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><box size="0.2 0.26 0.12"/></geometry>
    </collision>
  </link>

  <!-- ======================= left leg ======================= -->
  <joint name="l_hip_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="l_hip_yaw_link"/>
    <origin xyz="0 0.09 -0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.523599" upper="0.785398" velocity="4" effort="100"/>
  </joint>
  <link name="l_hip_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0015"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.05"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="l_hip_roll" type="revolute">
    <parent link="l_hip_yaw_link"/>
    <child link="l_hip_roll_link"/>
    <origin xyz="0 0 -0.06" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.349066" upper="0.610865" velocity="4" effort="200"/>
  </joint>
  <link name="l_hip_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0021875" ixy="0" ixz="0" iyy="0.0021875" iyz="0" izz="0.001875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="l_hip_pitch" type="revolute">
    <parent link="l_hip_roll_link"/>
    <child link="l_hip_pitch_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.181662" upper="0.733038" velocity="5" effort="300"/>
  </joint>
  <link name="l_hip_pitch_link">
    <inertial>
      <origin xyz="0 0 -0.14" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.022225" ixy="0" ixz="0" iyy="0.022225" iyz="0" izz="0.00605"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.24"/></geometry>
      <material name="light"><color rgba="0.85 0.85 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.24"/></geometry>
    </collision>
  </link>
  <joint name="l_knee" type="revolute">
    <parent link="l_hip_pitch_link"/>
    <child link="l_knee_link"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.034907" upper="2.617994" velocity="6" effort="300"/>
  </joint>
  <link name="l_knee_link">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="2.6"/>
      <inertia ixx="0.0162716666667" ixy="0" ixz="0" iyy="0.0162716666667" iyz="0" izz="0.00325"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.26"/></geometry>
      <material name="light"><color rgba="0.85 0.85 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.26"/></geometry>
    </collision>
  </link>
  <joint name="l_ankle_pitch" type="revolute">
    <parent link="l_knee_link"/>
    <child link="l_ankle_pitch_link"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.308997" upper="0.733038" velocity="5" effort="200"/>
  </joint>
  <link name="l_ankle_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000370833333333" ixy="0" ixz="0" iyy="0.000370833333333" iyz="0" izz="0.000533333333333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.05"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.05"/></geometry>
    </collision>
  </link>
  <joint name="l_ankle_roll" type="revolute">
    <parent link="l_ankle_pitch_link"/>
    <child link="l_ankle_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.349066" upper="0.610865" velocity="4" effort="120"/>
  </joint>
  <link name="l_ankle_roll_link">
    <inertial>
      <origin xyz="0.0109252971138 0 -0.0804923599321" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.00240617692981" ixy="0" ixz="0.000166198068148" iyy="0.00566687835751" iyz="0" izz="0.00700675688894"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.055" rpy="0 0 0"/>
      <geometry><box size="0.1 0.08 0.04"/></geometry>
      <material name="dark"><color rgba="0.25 0.25 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.055" rpy="0 0 0"/>
      <geometry><box size="0.1 0.08 0.04"/></geometry>
    </collision>
    <visual name="l_sole_box">
      <origin xyz="0.015 0 -0.09" rpy="0 0 0"/>
      <geometry><box size="0.22 0.13 0.03"/></geometry>
      <material name="dark"><color rgba="0.25 0.25 0.3 1"/></material>
    </visual>
    <collision name="l_sole_box">
      <origin xyz="0.015 0 -0.09" rpy="0 0 0"/>
      <geometry><box size="0.22 0.13 0.03"/></geometry>
    </collision>
  </link>
  <joint name="l_sole_joint" type="fixed">
    <parent link="l_ankle_roll_link"/>
    <child link="l_sole"/>
    <origin xyz="0 0 -0.105" rpy="0 0 0"/>
  </joint>
  <link name="l_sole"/>

  <!-- ======================= right leg ======================= -->
  <joint name="r_hip_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="r_hip_yaw_link"/>
    <origin xyz="0 -0.09 -0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.785398" upper="0.523599" velocity="4" effort="100"/>
  </joint>
  <link name="r_hip_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0015"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.05"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="r_hip_roll" type="revolute">
    <parent link="r_hip_yaw_link"/>
    <child link="r_hip_roll_link"/>
    <origin xyz="0 0 -0.06" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.610865" upper="0.349066" velocity="4" effort="200"/>
  </joint>
  <link name="r_hip_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0021875" ixy="0" ixz="0" iyy="0.0021875" iyz="0" izz="0.001875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="r_hip_pitch" type="revolute">
    <parent link="r_hip_roll_link"/>
    <child link="r_hip_pitch_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.181662" upper="0.733038" velocity="5" effort="300"/>
  </joint>
  <link name="r_hip_pitch_link">
    <inertial>
      <origin xyz="0 0 -0.14" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.022225" ixy="0" ixz="0" iyy="0.022225" iyz="0" izz="0.00605"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.24"/></geometry>
      <material name="light"><color rgba="0.85 0.85 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.24"/></geometry>
    </collision>
  </link>
  <joint name="r_knee" type="revolute">
    <parent link="r_hip_pitch_link"/>
    <child link="r_knee_link"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.034907" upper="2.617994" velocity="6" effort="300"/>
  </joint>
  <link name="r_knee_link">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="2.6"/>
      <inertia ixx="0.0162716666667" ixy="0" ixz="0" iyy="0.0162716666667" iyz="0" izz="0.00325"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.26"/></geometry>
      <material name="light"><color rgba="0.85 0.85 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.26"/></geometry>
    </collision>
  </link>
  <joint name="r_ankle_pitch" type="revolute">
    <parent link="r_knee_link"/>
    <child link="r_ankle_pitch_link"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.308997" upper="0.733038" velocity="5" effort="200"/>
  </joint>
  <link name="r_ankle_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000370833333333" ixy="0" ixz="0" iyy="0.000370833333333" iyz="0" izz="0.000533333333333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.05"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.05"/></geometry>
    </collision>
  </link>
  <joint name="r_ankle_roll" type="revolute">
    <parent link="r_ankle_pitch_link"/>
    <child link="r_ankle_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.610865" upper="0.349066" velocity="4" effort="120"/>
  </joint>
  <link name="r_ankle_roll_link">
    <inertial>
      <origin xyz="0.0109252971138 0 -0.0804923599321" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.00240617692981" ixy="0" ixz="0.000166198068148" iyy="0.00566687835751" iyz="0" izz="0.00700675688894"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.055" rpy="0 0 0"/>
      <geometry><box size="0.1 0.08 0.04"/></geometry>
      <material name="dark"><color rgba="0.25 0.25 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.055" rpy="0 0 0"/>
      <geometry><box size="0.1 0.08 0.04"/></geometry>
    </collision>
    <visual name="r_sole_box">
      <origin xyz="0.015 0 -0.09" rpy="0 0 0"/>
      <geometry><box size="0.22 0.13 0.03"/></geometry>
      <material name="dark"><color rgba="0.25 0.25 0.3 1"/></material>
    </visual>
    <collision name="r_sole_box">
      <origin xyz="0.015 0 -0.09" rpy="0 0 0"/>
      <geometry><box size="0.22 0.13 0.03"/></geometry>
    </collision>
  </link>
  <joint name="r_sole_joint" type="fixed">
    <parent link="r_ankle_roll_link"/>
    <child link="r_sole"/>
    <origin xyz="0 0 -0.105" rpy="0 0 0"/>
  </joint>
  <link name="r_sole"/>

  <!-- ======================= trunk ======================= -->
  <joint name="chest_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="chest_yaw_link"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.785398" upper="0.785398" velocity="4" effort="200"/>
  </joint>
  <link name="chest_yaw_link">
    <inertial>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.001675" ixy="0" ixz="0" iyy="0.001675" iyz="0" izz="0.0032"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.03"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="chest_pitch" type="revolute">
    <parent link="chest_yaw_link"/>
    <child link="chest"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.087266" upper="1.047198" velocity="4" effort="250"/>
  </joint>
  <link name="chest">
    <inertial>
      <origin xyz="-0.0332222487183 0 0.184433051151" rpy="0 0 0"/>
      <mass value="11.5"/>
      <inertia ixx="0.192122140653" ixy="0" ixz="0.00773764315197" iyy="0.222357965784" iyz="0" izz="0.211718266211"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0 0.18" rpy="0 0 0"/>
      <geometry><box size="0.24 0.32 0.34"/></geometry>
      <material name="light"><color rgba="0.85 0.85 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.01 0 0.18" rpy="0 0 0"/>
      <geometry><box size="0.24 0.32 0.34"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.185 0 0.2" rpy="0 0 0"/>
      <geometry><box size="0.11 0.26 0.26"/></geometry>
      <material name="light"><color rgba="0.85 0.85 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="-0.185 0 0.2" rpy="0 0 0"/>
      <geometry><box size="0.11 0.26 0.26"/></geometry>
    </collision>
  </link>

  <!-- ======================= neck and head ======================= -->
  <joint name="head_yaw" type="revolute">
    <parent link="chest"/>
    <child link="head_yaw_link"/>
    <origin xyz="0 0 0.37" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.785398" upper="0.785398" velocity="6" effort="20"/>
  </joint>
  <link name="head_yaw_link">
    <inertial>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000205833333333" ixy="0" ixz="0" iyy="0.000205833333333" iyz="0" izz="0.000245"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="head_pitch" type="revolute">
    <parent link="head_yaw_link"/>
    <child link="head"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.523599" upper="0.785398" velocity="6" effort="20"/>
  </joint>
  <link name="head">
    <inertial>
      <origin xyz="0.01 0 0.09" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.00685333333333" ixy="0" ixz="0" iyy="0.00817333333333" iyz="0" izz="0.00732"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0 0.09" rpy="0 0 0"/>
      <geometry><box size="0.18 0.15 0.17"/></geometry>
      <material name="dark"><color rgba="0.25 0.25 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.01 0 0.09" rpy="0 0 0"/>
      <geometry><box size="0.18 0.15 0.17"/></geometry>
    </collision>
  </link>
  <joint name="head_camera_joint" type="fixed">
    <parent link="head"/>
    <child link="head_camera"/>
    <origin xyz="0.1 0 0.08" rpy="-1.57079632679 0 -1.57079632679"/>
  </joint>
  <link name="head_camera"/>

  <!-- ======================= left arm ======================= -->
  <joint name="l_shoulder_pitch" type="revolute">
    <parent link="chest"/>
    <child link="l_shoulder_pitch_link"/>
    <origin xyz="0 0.25 0.31" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.141593" upper="1.047198" velocity="4" effort="120"/>
  </joint>
  <link name="l_shoulder_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0013125" ixy="0" ixz="0" iyy="0.0013125" iyz="0" izz="0.001125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="l_shoulder_roll" type="revolute">
    <parent link="l_shoulder_pitch_link"/>
    <child link="l_shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.174533" upper="1.658063" velocity="4" effort="120"/>
  </joint>
  <link name="l_shoulder_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 1.57079632679 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.001205625" ixy="0" ixz="0" iyy="0.001205625" iyz="0" izz="0.00091125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.57079632679 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.57079632679 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="l_shoulder_yaw" type="revolute">
    <parent link="l_shoulder_roll_link"/>
    <child link="l_shoulder_yaw_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.570796" upper="1.570796" velocity="5" effort="80"/>
  </joint>
  <link name="l_shoulder_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.00466333333333" ixy="0" ixz="0" iyy="0.00466333333333" iyz="0" izz="0.00162"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.17"/></geometry>
      <material name="light"><color rgba="0.85 0.85 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.17"/></geometry>
    </collision>
  </link>
  <joint name="l_elbow" type="revolute">
    <parent link="l_shoulder_yaw_link"/>
    <child link="l_elbow_link"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.356194" upper="0.034907" velocity="5" effort="80"/>
  </joint>
  <link name="l_elbow_link">
    <inertial>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <mass value="1.1"/>
      <inertia ixx="0.00341" ixy="0" ixz="0" iyy="0.00341" iyz="0" izz="0.00088"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.18"/></geometry>
      <material name="light"><color rgba="0.85 0.85 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.18"/></geometry>
    </collision>
  </link>
  <joint name="l_wrist_yaw" type="revolute">
    <parent link="l_elbow_link"/>
    <child link="l_wrist_yaw_link"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.570796" upper="1.570796" velocity="6" effort="30"/>
  </joint>
  <link name="l_wrist_yaw_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0001525" ixy="0" ixz="0" iyy="0.0001525" iyz="0" izz="0.000245"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.03"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="l_wrist_pitch" type="revolute">
    <parent link="l_wrist_yaw_link"/>
    <child link="l_wrist_pitch_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.570796" upper="1.047198" velocity="6" effort="30"/>
  </joint>
  <link name="l_wrist_pitch_link">
    <inertial>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00075" ixy="0" ixz="0" iyy="0.000866666666667" iyz="0" izz="0.000416666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <geometry><box size="0.08 0.06 0.12"/></geometry>
      <material name="dark"><color rgba="0.25 0.25 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <geometry><box size="0.08 0.06 0.12"/></geometry>
    </collision>
  </link>
  <joint name="l_gripper" type="revolute">
    <parent link="l_wrist_pitch_link"/>
    <child link="l_gripper_link"/>
    <origin xyz="0.048 0 -0.04" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.000000" upper="1.047198" velocity="3" effort="10"/>
  </joint>
  <link name="l_gripper_link">
    <inertial>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0001325" ixy="0" ixz="0" iyy="0.00010305" iyz="0" izz="3.305e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><box size="0.012 0.05 0.09"/></geometry>
      <material name="dark"><color rgba="0.25 0.25 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><box size="0.012 0.05 0.09"/></geometry>
    </collision>
  </link>
  <joint name="l_gripper_pad_joint" type="fixed">
    <parent link="l_wrist_pitch_link"/>
    <child link="l_gripper_pad"/>
    <origin xyz="0 0 -0.14" rpy="3.14159265359 0 0"/>
  </joint>
  <link name="l_gripper_pad"/>

  <!-- ======================= right arm ======================= -->
  <joint name="r_shoulder_pitch" type="revolute">
    <parent link="chest"/>
    <child link="r_shoulder_pitch_link"/>
    <origin xyz="0 -0.25 0.31" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.141593" upper="1.047198" velocity="4" effort="120"/>
  </joint>
  <link name="r_shoulder_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0013125" ixy="0" ixz="0" iyy="0.0013125" iyz="0" izz="0.001125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="r_shoulder_roll" type="revolute">
    <parent link="r_shoulder_pitch_link"/>
    <child link="r_shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.658063" upper="0.174533" velocity="4" effort="120"/>
  </joint>
  <link name="r_shoulder_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 1.57079632679 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.001205625" ixy="0" ixz="0" iyy="0.001205625" iyz="0" izz="0.00091125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.57079632679 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.57079632679 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="r_shoulder_yaw" type="revolute">
    <parent link="r_shoulder_roll_link"/>
    <child link="r_shoulder_yaw_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.570796" upper="1.570796" velocity="5" effort="80"/>
  </joint>
  <link name="r_shoulder_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.00466333333333" ixy="0" ixz="0" iyy="0.00466333333333" iyz="0" izz="0.00162"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.17"/></geometry>
      <material name="light"><color rgba="0.85 0.85 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.17"/></geometry>
    </collision>
  </link>
  <joint name="r_elbow" type="revolute">
    <parent link="r_shoulder_yaw_link"/>
    <child link="r_elbow_link"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.356194" upper="0.034907" velocity="5" effort="80"/>
  </joint>
  <link name="r_elbow_link">
    <inertial>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <mass value="1.1"/>
      <inertia ixx="0.00341" ixy="0" ixz="0" iyy="0.00341" iyz="0" izz="0.00088"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.18"/></geometry>
      <material name="light"><color rgba="0.85 0.85 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.13" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.18"/></geometry>
    </collision>
  </link>
  <joint name="r_wrist_yaw" type="revolute">
    <parent link="r_elbow_link"/>
    <child link="r_wrist_yaw_link"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.570796" upper="1.570796" velocity="6" effort="30"/>
  </joint>
  <link name="r_wrist_yaw_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0001525" ixy="0" ixz="0" iyy="0.0001525" iyz="0" izz="0.000245"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.03"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="r_wrist_pitch" type="revolute">
    <parent link="r_wrist_yaw_link"/>
    <child link="r_wrist_pitch_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.570796" upper="1.047198" velocity="6" effort="30"/>
  </joint>
  <link name="r_wrist_pitch_link">
    <inertial>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00075" ixy="0" ixz="0" iyy="0.000866666666667" iyz="0" izz="0.000416666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <geometry><box size="0.08 0.06 0.12"/></geometry>
      <material name="dark"><color rgba="0.25 0.25 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <geometry><box size="0.08 0.06 0.12"/></geometry>
    </collision>
  </link>
  <joint name="r_gripper" type="revolute">
    <parent link="r_wrist_pitch_link"/>
    <child link="r_gripper_link"/>
    <origin xyz="0.048 0 -0.04" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.000000" upper="1.047198" velocity="3" effort="10"/>
  </joint>
  <link name="r_gripper_link">
    <inertial>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0001325" ixy="0" ixz="0" iyy="0.00010305" iyz="0" izz="3.305e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><box size="0.012 0.05 0.09"/></geometry>
      <material name="dark"><color rgba="0.25 0.25 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -0.045" rpy="0 0 0"/>
      <geometry><box size="0.012 0.05 0.09"/></geometry>
    </collision>
  </link>
  <joint name="r_gripper_pad_joint" type="fixed">
    <parent link="r_wrist_pitch_link"/>
    <child link="r_gripper_pad"/>
    <origin xyz="0 0 -0.14" rpy="3.14159265359 0 0"/>
  </joint>
  <link name="r_gripper_pad"/>
</robot>
