"""The whole-system runner (``tref6-demo``): every node a separate ROS 2 process.

:mod:`~tref6_ros.system.demo` (the run and the CLI), :mod:`~tref6_ros.system.options`,
:mod:`~tref6_ros.system.stages`, :mod:`~tref6_ros.system.report`,
:mod:`~tref6_ros.system.processes`, :mod:`~tref6_ros.system.observer`,
:mod:`~tref6_ros.system.figure`. Part of the ROS shell, not the core; importing these modules
loads no ROS library (rclpy comes in when a run starts).
"""
