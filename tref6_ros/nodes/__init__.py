"""rclpy nodes: thin wrappers over the ROS-free core (the only modules of tref6_ros that import ROS)."""
