# record_node's parameters (kinesthetic demonstration recorder).
# The one source of each parameter's name, type, default, range, description and
# read-only flag, in generate_parameter_library's format (validators: tref6_ros.parameters).
# `record_node --print-params` prints a params file of the defaults.
record_node:
  output_dir:
    type: string
    default_value: ~/.ros/tref6/demos
    description: >-
      directory for the recorded bags (created if missing); '~' is expanded when a recording
      starts, a relative path is taken from the node's working directory
  bag_prefix:
    type: string
    default_value: demo
    description: bag name prefix; a timestamp is appended
    validation:
      file_name: []
  record_camera:
    type: bool
    default_value: true
    description: subscribe and record the camera topics
    read_only: true
  base_frame:
    type: string
    default_value: base_link
    description: frame of the end-effector path
  ee_frame:
    type: string
    default_value: end_effector_link
    description: robot model frame whose path is recorded
  path_topic:
    type: string
    default_value: /tref6/demo/path
    description: topic of the demonstration path (bag and live)
    read_only: true
  gripper_topic:
    type: string
    default_value: /tref6/demo/gripper
    description: topic of the gripper closure per path pose (0 open .. 1 closed), published on stop
    read_only: true
  snapshot_prefix:
    type: string
    default_value: /tref6/demo/snapshot
    description: namespace of the start-state snapshot
    read_only: true
  autostart:
    type: bool
    default_value: false
    description: start recording at start-up (else on ~/start)
  auto_record:
    type: bool
    default_value: false
    description: >-
      record one demonstration by itself: start on the first joint state, stop when
      auto_stop_topic reports the state 'done' (replay_node's end of playback) or after
      auto_stop_idle s without a joint state; later ones on ~/start
    read_only: true
  auto_stop_topic:
    type: string
    default_value: /replay_node/status
    description: >-
      with auto_record: a std_msgs/String JSON status topic whose state 'done' ends the
      recording ('' = only the idle timeout)
    read_only: true
  auto_stop_idle:
    type: double
    default_value: 3.0
    description: >-
      with auto_record: stop once no joint state arrived for this long (s; 0 = only on
      auto_stop_topic's 'done')
    validation:
      bounds<>: [0.0, 3600.0]
  auto_stop_settle:
    type: double
    default_value: 0.5
    description: >-
      with auto_record: after the 'done' status, stop once no joint state arrived for this
      long (s), so that the replay's last messages are in
    validation:
      bounds<>: [0.0, 60.0]
