"""Conversions between ROS messages and the tref6_ros core's numpy types.

The only bridge between ROS messages and the core. Every function works on rclpy message
objects and on the objects rosbags decodes (duck-typed on field names), so one code path serves
live topics and recorded bags. Functions that build messages take ``types``: the rclpy factory
by default, ``types.rosbags_factory()`` for writing bags.

Modules: ``types`` (message factories), ``time`` (Time/Duration), ``header``, ``image``
(Image <-> numpy, depth in metres), ``compressed`` (CompressedImage, compressedDepth),
``camera_info`` (CameraInfo <-> PinholeCamera), ``path`` (Path, PoseStamped, PointStamped,
Pose), ``joint_state`` (JointState mapped by joint name, gripper closure), ``trajectory``
(validated plan -> JointTrajectory), ``frames`` (TaskFrame <-> PoseStamped / TransformStamped),
``markers`` (RViz frame axes), ``skill_io`` (demonstration, gripper signal, features, rollout),
``rgbd`` (colour + depth + CameraInfo checked together), ``diagnostics`` (a node's status
report <-> DiagnosticStatus / DiagnosticArray).
"""
