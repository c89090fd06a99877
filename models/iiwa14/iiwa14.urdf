<?xml version="1.0"?>
<!-- An iiwa14-class arm, written for drake_handover from the published
     facts of the KUKA LBR iiwa 14 R820: kinematics, limits and masses as in
     issue 3; centres of mass and inertias as published in Drake's
     iiwa14_primitive_collision.urdf.  No meshes: every visual and collision
     shape is a primitive (cylinders, spheres, a box pad), so the model loads
     offline.

     Frames (all on iiwa_link_7):
       flange       the tool flange, 0.045 m beyond joint 7 (1.306 m above
                    the base at q = 0);
       pad_contact  the centre of the pad's outer surface, +z the outward pad
                    normal (pointing away from the arm).
     The pad is a compliant-hydroelastic box, 0.1 x 0.1 x 0.02 m; its
     proximity properties here are defaults that drake_handover.world
     replaces from the scenario (world.pad_*). -->
<robot xmlns:drake="http://drake.mit.edu" name="iiwa14">
  <material name="Grey"><color rgba="0.4 0.4 0.4 1.0"/></material>
  <material name="Orange"><color rgba="1.0 0.4235 0.0392 1.0"/></material>
  <material name="PadBlack"><color rgba="0.1 0.1 0.1 1.0"/></material>
  <link name="iiwa_link_0">
    <inertial>
      <origin rpy="0 0 0" xyz="-0.1 0 0.07"/>
      <mass value="5.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.03"/>
    </inertial>
    <visual name="visual">
      <origin rpy="0 0 0" xyz="-0.015 0 0.07"/>
      <geometry><cylinder length="0.17" radius="0.139"/></geometry>
      <material name="Grey"/>
    </visual>
    <collision name="collision">
      <origin rpy="0 0 0" xyz="-0.015 0 0.07"/>
      <geometry><cylinder length="0.17" radius="0.139"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_1" type="revolute">
    <parent link="iiwa_link_0"/>
    <child link="iiwa_link_1"/>
    <origin rpy="0 0 0" xyz="0 0 0.1575"/>
    <axis xyz="0 0 1"/>
    <limit effort="320" lower="-2.96705972839" upper="2.96705972839" velocity="1.4835298641951802"/>
    <dynamics damping="0.5"/>
  </joint>
  <link name="iiwa_link_1">
    <inertial>
      <origin rpy="0 0 0" xyz="0 -0.03 0.12"/>
      <mass value="5.76"/>
      <inertia ixx="0.033" ixy="0" ixz="0" iyy="0.0333" iyz="0" izz="0.0123"/>
    </inertial>
    <visual name="visual">
      <origin rpy="0 0 0" xyz="0 -0.014 0.14"/>
      <geometry><cylinder length="0.29" radius="0.101"/></geometry>
      <material name="Orange"/>
    </visual>
    <collision name="collision">
      <origin rpy="0 0 0" xyz="0 -0.014 0.14"/>
      <geometry><cylinder length="0.29" radius="0.101"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_2" type="revolute">
    <parent link="iiwa_link_1"/>
    <child link="iiwa_link_2"/>
    <origin rpy="1.570796326794897 0 3.141592653589793" xyz="0 0 0.2025"/>
    <axis xyz="0 0 1"/>
    <limit effort="320" lower="-2.09439510239" upper="2.09439510239" velocity="1.4835298641951802"/>
    <dynamics damping="0.5"/>
  </joint>
  <link name="iiwa_link_2">
    <inertial>
      <origin rpy="0 0 0" xyz="0.0003 0.059 0.042"/>
      <mass value="6.35"/>
      <inertia ixx="0.0305" ixy="0" ixz="0" iyy="0.0304" iyz="0" izz="0.011"/>
    </inertial>
    <visual name="visual">
      <origin rpy="1.570796326794897 0 0" xyz="0 0.056 0.035"/>
      <geometry><cylinder length="0.29" radius="0.101"/></geometry>
      <material name="Orange"/>
    </visual>
    <collision name="collision">
      <origin rpy="1.570796326794897 0 0" xyz="0 0.056 0.035"/>
      <geometry><cylinder length="0.29" radius="0.101"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_3" type="revolute">
    <parent link="iiwa_link_2"/>
    <child link="iiwa_link_3"/>
    <origin rpy="1.570796326794897 0 3.141592653589793" xyz="0 0.2045 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="176" lower="-2.96705972839" upper="2.96705972839" velocity="1.7453292519943295"/>
    <dynamics damping="0.5"/>
  </joint>
  <link name="iiwa_link_3">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0.03 0.13"/>
      <mass value="3.5"/>
      <inertia ixx="0.025" ixy="0" ixz="0" iyy="0.0238" iyz="0" izz="0.0076"/>
    </inertial>
    <visual name="visual">
      <origin rpy="0 0 0" xyz="0 0.025 0.137"/>
      <geometry><cylinder length="0.29" radius="0.092"/></geometry>
      <material name="Grey"/>
    </visual>
    <collision name="collision">
      <origin rpy="0 0 0" xyz="0 0.025 0.137"/>
      <geometry><cylinder length="0.29" radius="0.092"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_4" type="revolute">
    <parent link="iiwa_link_3"/>
    <child link="iiwa_link_4"/>
    <origin rpy="1.570796326794897 0 0" xyz="0 0 0.2155"/>
    <axis xyz="0 0 1"/>
    <limit effort="176" lower="-2.09439510239" upper="2.09439510239" velocity="1.3089969389957472"/>
    <dynamics damping="0.5"/>
  </joint>
  <link name="iiwa_link_4">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0.067 0.034"/>
      <mass value="3.5"/>
      <inertia ixx="0.017" ixy="0" ixz="0" iyy="0.0164" iyz="0" izz="0.006"/>
    </inertial>
    <visual name="visual">
      <origin rpy="1.570796326794897 0 0" xyz="0 0.056 0.025"/>
      <geometry><cylinder length="0.25" radius="0.092"/></geometry>
      <material name="Orange"/>
    </visual>
    <collision name="collision">
      <origin rpy="1.570796326794897 0 0" xyz="0 0.056 0.025"/>
      <geometry><cylinder length="0.25" radius="0.092"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_5" type="revolute">
    <parent link="iiwa_link_4"/>
    <child link="iiwa_link_5"/>
    <origin rpy="-1.570796326794897 3.141592653589793 0" xyz="0 0.1845 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="110" lower="-2.96705972839" upper="2.96705972839" velocity="2.2689280275926285"/>
    <dynamics damping="0.5"/>
  </joint>
  <link name="iiwa_link_5">
    <inertial>
      <origin rpy="0 0 0" xyz="0.0001 0.021 0.076"/>
      <mass value="3.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.0087" iyz="0" izz="0.00449"/>
    </inertial>
    <visual name="visual">
      <origin rpy="-0.3 0 0" xyz="0 0.03 0.13"/>
      <geometry><cylinder length="0.29" radius="0.07"/></geometry>
      <material name="Grey"/>
    </visual>
    <collision name="collision">
      <origin rpy="-0.3 0 0" xyz="0 0.03 0.13"/>
      <geometry><cylinder length="0.29" radius="0.07"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_6" type="revolute">
    <parent link="iiwa_link_5"/>
    <child link="iiwa_link_6"/>
    <origin rpy="1.570796326794897 0 0" xyz="0 0 0.2155"/>
    <axis xyz="0 0 1"/>
    <limit effort="40" lower="-2.09439510239" upper="2.09439510239" velocity="2.356194490192345"/>
    <dynamics damping="0.5"/>
  </joint>
  <link name="iiwa_link_6">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0.0006 0.0004"/>
      <mass value="1.8"/>
      <inertia ixx="0.0049" ixy="0" ixz="0" iyy="0.0047" iyz="0" izz="0.0036"/>
    </inertial>
    <visual name="visual">
      <origin rpy="0 0 0" xyz="0 0.01 0"/>
      <geometry><sphere radius="0.075"/></geometry>
      <material name="Orange"/>
    </visual>
    <collision name="collision">
      <origin rpy="0 0 0" xyz="0 0.01 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_7" type="revolute">
    <parent link="iiwa_link_6"/>
    <child link="iiwa_link_7"/>
    <origin rpy="-1.570796326794897 3.141592653589793 0" xyz="0 0.081 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="40" lower="-3.05432619099" upper="3.05432619099" velocity="2.356194490192345"/>
    <dynamics damping="0.5"/>
  </joint>
  <link name="iiwa_link_7">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0.02"/>
      <mass value="1.2"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual name="visual">
      <origin rpy="0 0 0" xyz="0 0 0.0225"/>
      <geometry><cylinder length="0.045" radius="0.05"/></geometry>
      <material name="Grey"/>
    </visual>
    <collision name="collision">
      <origin rpy="0 0 0" xyz="0 0 0.0225"/>
      <geometry><cylinder length="0.045" radius="0.05"/></geometry>
    </collision>
    <visual name="pad_visual">
      <origin rpy="0 0 0" xyz="0 0 0.055"/>
      <geometry><box size="0.1 0.1 0.02"/></geometry>
      <material name="PadBlack"/>
    </visual>
    <collision name="pad">
      <origin rpy="0 0 0" xyz="0 0 0.055"/>
      <geometry><box size="0.1 0.1 0.02"/></geometry>
      <drake:proximity_properties>
        <drake:compliant_hydroelastic/>
        <drake:hydroelastic_modulus value="5.0e6"/>
        <drake:hunt_crossley_dissipation value="5.0"/>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <frame name="flange" link="iiwa_link_7" xyz="0 0 0.045" rpy="0 0 0"/>
  <frame name="pad_contact" link="iiwa_link_7" xyz="0 0 0.065" rpy="0 0 0"/>
  <transmission name="iiwa_tran_1">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_1">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="iiwa_joint_1">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="iiwa_tran_2">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_2">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="iiwa_joint_2">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="iiwa_tran_3">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_3">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="iiwa_joint_3">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="iiwa_tran_4">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_4">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="iiwa_joint_4">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="iiwa_tran_5">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_5">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="iiwa_joint_5">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="iiwa_tran_6">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_6">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="iiwa_joint_6">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="iiwa_tran_7">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_7">
      <hardwareInterface>EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="iiwa_joint_7">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <!-- Self-collision within one arm is filtered (the primitive shapes of
       neighbouring links overlap); arm-arm, arm-table and arm-box contact
       stay on. -->
  <drake:collision_filter_group name="arm_links">
    <drake:member link="iiwa_link_0"/>
    <drake:member link="iiwa_link_1"/>
    <drake:member link="iiwa_link_2"/>
    <drake:member link="iiwa_link_3"/>
    <drake:member link="iiwa_link_4"/>
    <drake:member link="iiwa_link_5"/>
    <drake:member link="iiwa_link_6"/>
    <drake:member link="iiwa_link_7"/>
    <drake:ignored_collision_filter_group name="arm_links"/>
  </drake:collision_filter_group>
</robot>
