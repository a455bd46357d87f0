# mujoco_sim_node's parameters (the Gen3, its gripper and cameras in MuJoCo, behind a JTC).
# The one source of each parameter's name, type, default, range, description and
# read-only flag, in generate_parameter_library's format (validators: tref6_ros.parameters).
# `mujoco_sim_node --print-params` prints a params file of the defaults.
mujoco_sim_node:
  rate:
    type: double
    default_value: 100.0
    description: rate of /joint_states and of the physics' catching up with the clock (Hz)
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
    description: >-
      Robotiq 2F-85 knuckle at start-up, and a command when set (0.0 open, 0.8 closed); the
      reported knuckle is the fingers' measured travel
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
    description: knuckle speed of the fingers' command ramp (rad/s; 0.8 rad is fully closed)
    read_only: true
    validation:
      bounds<>: [0.01, 10.0]
  encoder_noise:
    type: double
    default_value: 0.0001
    description: >-
      standard deviation of the joint positions on /joint_states, the knuckle's too (rad;
      velocities get ten times it in rad/s): the encoders' noise
    read_only: true
    validation:
      bounds<>: [0.0, 0.01]
  timestep:
    type: double
    default_value: 0.002
    description: MuJoCo's physics step (s)
    read_only: true
    validation:
      bounds<>: [0.0005, 0.01]
  scene_file:
    type: string
    default_value: ''
    description: >-
      an MJCF file added to the world (its default, asset, worldbody, contact, equality,
      tendon, actuator and sensor sections; '' = none); a file that does not load stops the
      node naming it and MuJoCo's message
    read_only: true
  task:
    type: string
    default_value: ''
    description: >-
      the task whose objects are in the world (tref6_ros.sim.physics.tasks.make_task: the
      cabinet door, the peg objects and rods, the board and brush; '' = none), reported on
      the evaluation topics (e.g. the door's hinge angle on /tref6/sim/object_states)
    read_only: true
    validation:
      one_of<>: [['', door, peg, wiping]]
  variation:
    type: string
    default_value: demo
    description: >-
      the task's variation, as tref6_ros.sim.scenes.list_variations names them, or 'demo'
      (its demonstration scene); one the task does not have stops the node naming the valid
      ones
    read_only: true
  seed:
    type: int
    default_value: 0
    description: seed of the task objects' placement jitter, as make_scene's
    read_only: true
    validation:
      bounds<>: [0, 1000000]
  render:
    type: bool
    default_value: true
    description: render the cameras (false, or a lost GL context, leaves the arm running)
    read_only: true
  camera_rate:
    type: double
    default_value: 5.0
    description: rate of each camera's RGB-D frames (Hz)
    read_only: true
    validation:
      bounds<>: [0.1, 60.0]
  depth_noise:
    type: bool
    default_value: true
    description: >-
      add config/scenes.yaml's active-stereo depth noise and colour noise to the rendered
      images (false: exact renders)
    read_only: true
  wrist_camera_ns:
    type: string
    default_value: /camera
    description: >-
      namespace of the wrist camera's color/image_raw, color/camera_info, depth/image_raw
      (16UC1 mm, registered to colour) and depth/camera_info, as kinova_vision names them
      ('' = no wrist camera)
    read_only: true
    validation:
      absolute_topic_or_empty: []
  fixed_camera_ns:
    type: string
    default_value: /fixed_camera
    description: namespace of the fixed camera's topics, as the wrist camera's ('' = none)
    read_only: true
    validation:
      absolute_topic_or_empty: []
  fixed_camera_name:
    type: string
    default_value: ''
    description: the fixed camera's pose and intrinsics in config/cameras.yaml ('' = its default)
    read_only: true
  evaluation_rate:
    type: double
    default_value: 10.0
    description: >-
      rate of the evaluation topics under /tref6/sim (object joints, poses, forces, contacts)
      (Hz)
    read_only: true
    validation:
      bounds<>: [0.1, 500.0]
  publish_clock:
    type: bool
    default_value: false
    description: >-
      run the physics as the clock: step as fast as it can up to real time and publish
      /clock (run every node, this one too, with use_sim_time:=true); false: the physics
      follows the wall clock and drops time when it cannot keep up (status says so)
    read_only: true
