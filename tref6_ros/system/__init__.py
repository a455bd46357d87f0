"""The whole-system runner (``tref6-demo``): every node a separate ROS 2 process.

:mod:`~tref6_ros.system.demo` (stages and the CLI), :mod:`~tref6_ros.system.processes`,
:mod:`~tref6_ros.system.observer`, :mod:`~tref6_ros.system.figure`. Part of the ROS shell, not
the core; importing the package loads no ROS library.
"""
