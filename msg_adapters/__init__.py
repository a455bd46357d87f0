"""Conversions between ROS messages and the tref6_ros core's numpy types.

The only bridge between ROS messages and the core. Every function works on rclpy message
objects and on the objects rosbags decodes (duck-typed on field names), so one code path serves
live topics and recorded bags.
"""
