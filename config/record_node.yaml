# Defaults of record_node (ros2 run tref6_ros record_node --ros-args --params-file config/record_node.yaml)
# Topics are remapped with -r, e.g. -r /camera/color/image_raw:=/wrist/color/image_raw
record_node:
  ros__parameters:
    output_dir: out/demos        # bags are written to <output_dir>/<bag_prefix>_<timestamp>
    bag_prefix: demo
    record_camera: true          # colour/depth raw + compressed and both camera_info
    base_frame: base_link        # frame of the end-effector path
    ee_frame: end_effector_link  # model frame whose path is recorded (forward kinematics)
    path_topic: /tref6/demo/path
    gripper_topic: /tref6/demo/gripper
    snapshot_prefix: /tref6/demo/snapshot
    autostart: false             # start recording at start-up instead of on ~/start
