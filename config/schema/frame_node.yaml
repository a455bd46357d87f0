# frame_node's parameters (task frames as RViz markers, TransformStamped and /tf_static).
# The one source of each parameter's name, type, default, range, description and
# read-only flag, in generate_parameter_library's format (validators: tref6_ros.parameters).
# `frame_node --print-params` prints a params file of the defaults.
frame_node:
  frame_topics:
    type: string_array
    default_value: [/tref6/task_frame, /tref6/demo_frame]
    description: geometry_msgs/PoseStamped topics of the task frames (one per frame)
    read_only: true
    validation:
      topic_list: []
  child_frames:
    type: string_array
    default_value: [tref6_task_frame, tref6_demo_frame]
    description: tf child frame name of each entry of frame_topics (same length)
    read_only: true
    validation:
      frame_name_list: []
  markers_topic:
    type: string
    default_value: /tref6/frame_markers
    description: topic of the RViz MarkerArray
    read_only: true
  transforms_topic:
    type: string
    default_value: /tref6/frame_transforms
    description: topic of the geometry_msgs/TransformStamped of each frame
    read_only: true
  publish_tf_static:
    type: bool
    default_value: true
    description: also broadcast the frames on /tf_static (needs tf2_ros, i.e. a ROS 2 install)
    read_only: true
  default_frame:
    type: string
    default_value: base_link
    description: parent frame used when a pose's header has none
  axis_length:
    type: double
    default_value: 0.1
    description: length of the axis arrows (m)
    validation:
      bounds<>: [0.001, 10.0]
  axis_diameter:
    type: double
    default_value: 0.008
    description: shaft diameter of the axis arrows (m)
    validation:
      bounds<>: [0.0001, 1.0]
  text_height:
    type: double
    default_value: 0.025
    description: height of the frame labels (m)
    validation:
      bounds<>: [0.001, 1.0]
