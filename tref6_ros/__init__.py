"""TReF-6 for the Kinova Gen3: the ROS-free core library, and the rclpy nodes in ``.nodes``.

Everything outside ``tref6_ros.nodes`` is importable and testable without ROS.
"""

__version__ = "0.1.0"
