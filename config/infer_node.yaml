# Defaults of infer_node (ros2 run tref6_ros infer_node --ros-args --params-file config/infer_node.yaml)
infer_node:
  ros__parameters:
    method: tref6                 # tref6 | paper | random_init | triangulation | cosine | quadratic
    parameterization: arc_length  # time | arc_length (human demonstrations: arc_length)
    seed: 0
    bag_path: ""                  # a rosbag2 bag holding path_topic; "" = listen on the topic
    path_topic: /tref6/demo/path
    output_topic: /tref6/influence_point
    default_frame: base_link
    gripper_topic: /tref6/demo/gripper
    task_phase_only: true         # fit only the poses while the gripper is closed
    settle_time: 0.3              # s, wait for path and gripper signal to be both there
