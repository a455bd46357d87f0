<?xml version="1.0"?>
<!--
  Kinova Gen3 7-DoF arm (with the wrist vision module frames) for tref6_ros.

  Authored from the kinematic facts in the project reference (kinova-gen3.md): link and joint
  names, joint origins, position / velocity / effort limits are Kinova's. Joints 1, 3, 5, 7 are
  continuous; 2, 4, 6 revolute. Every joint axis is the local z axis.

  Not Kinova's: the collision geometry (one cylinder per link along the segment to the next
  joint) and the inertials (uniform cylinders with approximately the published link masses).
  They are rough and meant for visualisation or coarse simulation only; kinematics does not
  depend on them. No meshes.

  Camera frames (wrist vision module), as mounted in Kinova's description:
    end_effector_link -> camera_link          xyz (0, 0.05639, -0.00305) rpy (pi, pi, 0)
    camera_link       -> camera_color_frame   identity
    camera_link       -> camera_depth_frame   xyz (-0.0195, -0.005, 0)
  The kinova_vision driver stamps its images with camera_color_frame / camera_depth_frame. With
  this mounting those frames already follow the optical convention of REP 103: z points along
  the viewing axis (the same direction as end_effector_link z, out of the tool), x to the right
  of the image and y down the image (the gripper side). The REP 103 names
  camera_color_optical_frame and camera_depth_optical_frame are therefore identity aliases of
  the Kinova frames, provided so that code expecting "*_optical_frame" finds them. Do NOT apply
  the body-to-optical rotation rpy (-pi/2, 0, -pi/2) on top of camera_color_frame: that would
  turn the optical axis sideways (along -x of end_effector_link).
-->
<robot name="gen3_7dof">

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.078" rpy="0 0 0"/>
      <mass value="1.697"/>
      <inertia ixx="0.0045" ixy="0" ixz="0" iyy="0.0045" iyz="0" izz="0.00212"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.078" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.156"/></geometry>
    </collision>
  </link>

  <joint name="joint_1" type="continuous">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.15643" rpy="3.141592653589793 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="39" velocity="1.3963"/>
  </joint>

  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 0 -0.064" rpy="0 0 0"/>
      <mass value="1.377"/>
      <inertia ixx="0.00274" ixy="0" ixz="0" iyy="0.00274" iyz="0" izz="0.00172"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.064" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.128"/></geometry>
    </collision>
  </link>

  <joint name="joint_2" type="revolute">
    <parent link="shoulder_link"/>
    <child link="half_arm_1_link"/>
    <origin xyz="0 0.005375 -0.12838" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.24" upper="2.24" effort="39" velocity="1.3963"/>
  </joint>

  <link name="half_arm_1_link">
    <inertial>
      <origin xyz="0 -0.105 0" rpy="0 0 0"/>
      <mass value="1.163"/>
      <inertia ixx="0.00486" ixy="0" ixz="0" iyy="0.00118" iyz="0" izz="0.00486"/>
    </inertial>
    <collision>
      <origin xyz="0 -0.105 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.21"/></geometry>
    </collision>
  </link>

  <joint name="joint_3" type="continuous">
    <parent link="half_arm_1_link"/>
    <child link="half_arm_2_link"/>
    <origin xyz="0 -0.21038 -0.006375" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="39" velocity="1.3963"/>
  </joint>

  <link name="half_arm_2_link">
    <inertial>
      <origin xyz="0 0 -0.105" rpy="0 0 0"/>
      <mass value="1.163"/>
      <inertia ixx="0.00486" ixy="0" ixz="0" iyy="0.00486" iyz="0" izz="0.00118"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.105" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.21"/></geometry>
    </collision>
  </link>

  <joint name="joint_4" type="revolute">
    <parent link="half_arm_2_link"/>
    <child link="forearm_link"/>
    <origin xyz="0 0.006375 -0.21038" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.57" upper="2.57" effort="39" velocity="1.3963"/>
  </joint>

  <link name="forearm_link">
    <inertial>
      <origin xyz="0 -0.104 0" rpy="0 0 0"/>
      <mass value="0.930"/>
      <inertia ixx="0.00372" ixy="0" ixz="0" iyy="0.000744" iyz="0" izz="0.00372"/>
    </inertial>
    <collision>
      <origin xyz="0 -0.104 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="0.208"/></geometry>
    </collision>
  </link>

  <joint name="joint_5" type="continuous">
    <parent link="forearm_link"/>
    <child link="spherical_wrist_1_link"/>
    <origin xyz="0 -0.20843 -0.006375" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="9" velocity="1.2218"/>
  </joint>

  <link name="spherical_wrist_1_link">
    <inertial>
      <origin xyz="0 0 -0.053" rpy="0 0 0"/>
      <mass value="0.678"/>
      <inertia ixx="0.000906" ixy="0" ixz="0" iyy="0.000906" iyz="0" izz="0.000542"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.053" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.106"/></geometry>
    </collision>
  </link>

  <joint name="joint_6" type="revolute">
    <parent link="spherical_wrist_1_link"/>
    <child link="spherical_wrist_2_link"/>
    <origin xyz="0 0.00017505 -0.10593" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09" upper="2.09" effort="9" velocity="1.2218"/>
  </joint>

  <link name="spherical_wrist_2_link">
    <inertial>
      <origin xyz="0 -0.053 0" rpy="0 0 0"/>
      <mass value="0.678"/>
      <inertia ixx="0.000906" ixy="0" ixz="0" iyy="0.000542" iyz="0" izz="0.000906"/>
    </inertial>
    <collision>
      <origin xyz="0 -0.053 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="0.106"/></geometry>
    </collision>
  </link>

  <joint name="joint_7" type="continuous">
    <parent link="spherical_wrist_2_link"/>
    <child link="bracelet_link"/>
    <origin xyz="0 -0.10593 -0.00017505" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="9" velocity="1.2218"/>
  </joint>

  <link name="bracelet_link">
    <inertial>
      <origin xyz="0 0 -0.031" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000413" ixy="0" ixz="0" iyy="0.000413" iyz="0" izz="0.000506"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.031" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.062"/></geometry>
    </collision>
  </link>

  <joint name="end_effector" type="fixed">
    <parent link="bracelet_link"/>
    <child link="end_effector_link"/>
    <origin xyz="0 0 -0.061525" rpy="3.141592653589793 0 0"/>
  </joint>

  <link name="end_effector_link"/>

  <!-- Wrist vision module (see the header comment for the frame conventions). -->
  <joint name="camera_module" type="fixed">
    <parent link="end_effector_link"/>
    <child link="camera_link"/>
    <origin xyz="0 0.05639 -0.00305" rpy="3.141592653589793 3.141592653589793 0"/>
  </joint>

  <link name="camera_link"/>

  <joint name="color_module" type="fixed">
    <parent link="camera_link"/>
    <child link="camera_color_frame"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="camera_color_frame"/>

  <joint name="depth_module" type="fixed">
    <parent link="camera_link"/>
    <child link="camera_depth_frame"/>
    <origin xyz="-0.0195 -0.005 0" rpy="0 0 0"/>
  </joint>

  <link name="camera_depth_frame"/>

  <!-- REP 103 optical-frame names: identity aliases (the Kinova frames are already optical). -->
  <joint name="color_optical" type="fixed">
    <parent link="camera_color_frame"/>
    <child link="camera_color_optical_frame"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="camera_color_optical_frame"/>

  <joint name="depth_optical" type="fixed">
    <parent link="camera_depth_frame"/>
    <child link="camera_depth_optical_frame"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="camera_depth_optical_frame"/>

</robot>
