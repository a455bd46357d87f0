# Defaults of frame_node (ros2 run tref6_ros frame_node --ros-args --params-file config/frame_node.yaml)
frame_node:
  ros__parameters:
    # One geometry_msgs/PoseStamped topic per task frame, and the tf child frame it becomes
    # (same length, same order). The pose's header.frame_id is the parent (base_link).
    frame_topics: ["/tref6/task_frame", "/tref6/demo_frame"]
    child_frames: ["tref6_task_frame", "tref6_demo_frame"]
    markers_topic: /tref6/frame_markers        # visualization_msgs/MarkerArray for RViz
    transforms_topic: /tref6/frame_transforms  # geometry_msgs/TransformStamped per frame
    publish_tf_static: true   # also /tf_static where tf2_ros is installed (a ROS 2 install)
    default_frame: base_link  # parent when a pose's header.frame_id is empty
    axis_length: 0.1          # m, arrows along the frame's x (red), y (green), z (blue)
    axis_diameter: 0.008      # m, arrow shaft diameter
    text_height: 0.025        # m, label height
