# Test-only stand-in for control_msgs (ros2_control, Jazzy 5.8.0): the interfaces a Kinova Gen3
# driver uses, written from their field lists so that the type hashes match Jazzy's. A real ROS 2
# install uses the real control_msgs; this package is never installed with tref6_ros.
cmake_minimum_required(VERSION 3.16)
project(control_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/GripperCommand.msg"
  "msg/JointComponentTolerance.msg"
  "msg/JointTolerance.msg"
  "msg/JointTrajectoryControllerState.msg"
  "action/FollowJointTrajectory.action"
  "action/GripperCommand.action"
  "action/ParallelGripperCommand.action"
  DEPENDENCIES builtin_interfaces std_msgs sensor_msgs trajectory_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
