# arm_sim_node's parameters (stand-in Gen3 behind a joint_trajectory_controller).
# The one source of each parameter's name, type, default, range, description and
# read-only flag, in generate_parameter_library's format (validators: tref6_ros.parameters).
# `arm_sim_node --print-params` prints a params file of the defaults.
arm_sim_node:
  rate:
    type: double
    default_value: 100.0
    description: rate of /joint_states and of the interpolation (Hz)
    read_only: true
    validation:
      bounds<>: [1.0, 1000.0]
  initial_pose:
    type: string
    default_value: home
    description: 'start-up joint state: a named Kinova pose, or ''custom'' for initial_positions'
    read_only: true
    validation:
      one_of<>: [[home, retract, zero, custom]]
  initial_positions:
    type: double_array
    default_value: [0.0, 0.2618, 3.141592653589793, -2.2689, 0.0, 0.9599, 1.5707963267948966]
    description: joint_1..joint_7 at start-up (rad) when initial_pose is 'custom'
    read_only: true
    validation:
      joint_positions: []
  acceptance:
    type: string
    default_value: all
    description: >-
      which rules reject a trajectory: 'all' (the JTC's plus the package's joint limits) or
      'controller' (only the JTC's own, as the real arm; the others are logged as warnings)
    validation:
      one_of<>: [[all, controller]]
  gripper_position:
    type: double
    default_value: 0.0
    description: Robotiq 2F-85 joint position on /joint_states (0.0 open, 0.8 closed)
    validation:
      bounds<>: [0.0, 0.8]
  publish_gripper:
    type: bool
    default_value: true
    description: include robotiq_85_left_knuckle_joint in /joint_states
    read_only: true
  joint_states_topic:
    type: string
    default_value: /joint_states
    description: topic of sensor_msgs/JointState
    read_only: true
  trajectory_topic:
    type: string
    default_value: /joint_trajectory_controller/joint_trajectory
    description: topic of trajectory_msgs/JointTrajectory commands
    read_only: true
  action_name:
    type: string
    default_value: /joint_trajectory_controller/follow_joint_trajectory
    description: >-
      control_msgs/action/FollowJointTrajectory server, with the JTC's semantics (served only
      when control_msgs is installed)
    read_only: true
    validation:
      absolute_topic: []
  action_monitor_rate:
    type: double
    default_value: 20.0
    description: rate of the FollowJointTrajectory and gripper feedback and goal checks (Hz)
    read_only: true
    validation:
      bounds<>: [1.0, 1000.0]
  gripper_action_name:
    type: string
    default_value: /robotiq_gripper_controller/gripper_cmd
    description: gripper action server (served when publish_gripper and control_msgs is installed)
    read_only: true
    validation:
      absolute_topic: []
  gripper_action_type:
    type: string
    default_value: parallel
    description: >-
      'parallel': control_msgs/action/ParallelGripperCommand (the current Gen3 driver);
      'gripper_command': control_msgs/action/GripperCommand (older set-ups, MoveIt configs)
    read_only: true
    validation:
      one_of<>: [[parallel, gripper_command]]
  gripper_speed:
    type: double
    default_value: 1.0
    description: knuckle speed of the stand-in gripper (rad/s; 0.8 rad is fully closed)
    read_only: true
    validation:
      bounds<>: [0.01, 10.0]
