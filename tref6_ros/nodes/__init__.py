"""rclpy nodes: thin wrappers over the ROS-free core (the only modules that import ROS)."""
