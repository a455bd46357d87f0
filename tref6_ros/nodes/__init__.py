"""rclpy nodes: thin wrappers over the ROS-free core (the only modules that import ROS).

In a process started as a node (``python -m tref6_ros.nodes.<x>_node``, ``ros2 run``), importing
this package first catches SIGINT and SIGTERM (:mod:`tref6_ros.nodes.stopping`): a Ctrl-C during
the seconds of imports before ``run_node`` exits 0 instead of a KeyboardInterrupt traceback.
"""

from tref6_ros.nodes import stopping

if stopping.started_as_node():
    stopping.catch_stop_signals()
