# infer_node's parameters (influence-point inference on a demonstration path).
# The one source of each parameter's name, type, default, range, description and
# read-only flag, in generate_parameter_library's format (validators: tref6_ros.parameters).
# `infer_node --print-params` prints a params file of the defaults.
infer_node:
  method:
    type: string
    default_value: tref6
    description: influence-point estimator (tref6_ros.influence)
    validation:
      one_of<>: [[paper, random_init, triangulation, cosine, quadratic, tref6]]
  parameterization:
    type: string
    default_value: arc_length
    description: >-
      differentiate over recorded time, or over arc length (human demonstrations: the shape is
      reliable, the timing is not)
    validation:
      one_of<>: [[time, arc_length]]
  seed:
    type: int
    default_value: 0
    description: random seed of the estimator
    validation:
      bounds<>: [0, 2147483647]
  bag_path:
    type: string
    default_value: ''
    description: >-
      rosbag2 bag to read the demonstration path from ('' = none; setting it at run time loads
      the bag and infers)
  path_topic:
    type: string
    default_value: /tref6/demo/path
    description: topic of the demonstration nav_msgs/Path, live and inside bag_path
    read_only: true
  output_topic:
    type: string
    default_value: /tref6/influence_point
    description: topic of the inferred point
    read_only: true
  default_frame:
    type: string
    default_value: base_link
    description: frame used when the path's header has none
  gripper_topic:
    type: string
    default_value: /tref6/demo/gripper
    description: topic of the gripper closure per path pose (std_msgs/Float64MultiArray, optional)
    read_only: true
  task_phase_only:
    type: bool
    default_value: true
    description: >-
      fit only the poses while the gripper is closed (the task phase), when a gripper signal of
      the path's length is there
  settle_time:
    type: double
    default_value: 0.3
    description: infer once path and gripper signal were unchanged this long (s)
    validation:
      bounds<>: [0.0, 10.0]
  max_uncertainty:
    type: double
    default_value: 0.0
    description: >-
      refuse (ERROR status, no point published) an estimate whose point uncertainty (m,
      sqrt trace of its covariance) exceeds this; 0 = never refuse, publish it flagged with a
      WARN status when it exceeds the core's threshold (config/influence.yaml max_uncertainty)
    validation:
      bounds<>: [0.0, 10.0]
