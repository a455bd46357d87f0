# dmp_node's parameters (skill learning and validated motion to the arm).
# The one source of each parameter's name, type, default, range, description and
# read-only flag, in generate_parameter_library's format (validators: tref6_ros.parameters).
# `dmp_node --print-params` prints a params file of the defaults.
dmp_node:
  dry_run:
    type: bool
    default_value: false
    description: plan, validate and publish the rollout Path, but never send the JointTrajectory
  auto_execute:
    type: bool
    default_value: true
    description: 'plan and send on every new task frame (false: only on ~/execute)'
  mode:
    type: string
    default_value: tref6
    description: >-
      tref6: the skill in the new task frame; baseline: the paper's baseline DMP (the
      demonstration shifted to the new task start, never rotated)
    validation:
      one_of<>: [[tref6, baseline]]
  goal_scaling:
    type: string
    default_value: anchored
    description: >-
      anchored: the task motion's goal and its last part stay where they were in the task frame;
      paper: scale the task motion by |p* - x0_new| / |p* - x0_demo|; none: plain relative DMP
    validation:
      one_of<>: [[anchored, paper, none]]
  dt:
    type: double
    default_value: 0.01
    description: sample interval of the generalised Cartesian path (s)
    validation:
      bounds<>: [0.002, 0.5]
  velocity_fraction:
    type: double
    default_value: 0.8
    description: every segment stays below this fraction of the joint velocity limits
    validation:
      bounds<>: [0.01, 1.0]
  max_duration:
    type: double
    default_value: 120.0
    description: longest acceptable trajectory after time parameterisation (s); longer is refused
    validation:
      bounds<>: [1.0, 3600.0]
  trajectory_topic:
    type: string
    default_value: /joint_trajectory_controller/joint_trajectory
    description: trajectory_msgs/JointTrajectory topic of the arm's controller
    read_only: true
    validation:
      absolute_topic: []
  skill_file:
    type: string
    default_value: ''
    description: >-
      YAML file: a skill there is loaded at start-up, each learned skill is saved there ('' = no
      persistence)
    read_only: true
  base_frame:
    type: string
    default_value: base_link
    description: >-
      frame of the arm's base; demo path, frames and interaction point must be in it (no tf
      lookup)
    read_only: true
    validation:
      tf_frame_name: []
  settle_time:
    type: double
    default_value: 0.3
    description: >-
      learn once the demonstration inputs were unchanged this long (s), so a path and its
      gripper signal are learned together
    validation:
      bounds<>: [0.0, 10.0]
  switch_max_samples:
    type: int
    default_value: 100
    description: >-
      without a gripper signal, the path is downsampled to at most this many poses for
      detect_switches
    validation:
      bounds<>: [20, 2000]
  max_joint_state_age:
    type: double
    default_value: 0.5
    description: >-
      plan only from a /joint_states message received less than this long ago (s): an older one
      may not be where the arm is
    validation:
      bounds<>: [0.01, 60.0]
  fresh_joint_state_wait:
    type: double
    default_value: 2.0
    description: >-
      a pending task frame waits this long (s) for a fresh /joint_states, then it is dropped
      with an error
    validation:
      bounds<>: [0.0, 60.0]
  max_frame_age:
    type: double
    default_value: 30.0
    description: >-
      execute a task frame only if its stamp (its grounding) is at most this old (s); an older
      scene may have changed
    validation:
      bounds<>: [0.5, 86400.0]
  max_planning_time:
    type: double
    default_value: 5.0
    description: >-
      planning (generalisation, reachability, IK, timing) is cancelled after this long (s) and
      the frame refused; ~/execute answers within it (plus about a second)
    validation:
      bounds<>: [0.5, 600.0]
  action_name:
    type: string
    default_value: /joint_trajectory_controller/follow_joint_trajectory
    description: >-
      control_msgs/action/FollowJointTrajectory server of the arm's controller; motions go there
      when it exists (else on trajectory_topic, said once); '' = the topic only
    read_only: true
    validation:
      absolute_topic_or_empty: []
  gripper_action_name:
    type: string
    default_value: /robotiq_gripper_controller/gripper_cmd
    description: gripper action server commanded at the motion's gripper events
    read_only: true
    validation:
      absolute_topic: []
  gripper_action_type:
    type: string
    default_value: auto
    description: >-
      auto: the server's type, read from the graph; parallel: control_msgs/action/
      ParallelGripperCommand (the current Gen3 driver); gripper_command: control_msgs/action/
      GripperCommand (older set-ups, MoveIt configs)
    read_only: true
    validation:
      one_of<>: [[auto, parallel, gripper_command]]
  server_wait:
    type: double
    default_value: 1.0
    description: >-
      how long each motion waits for the action servers to appear (s) before it falls back to
      the topic (or reports the gripper missing)
    validation:
      bounds<>: [0.0, 30.0]
  goal_response_timeout:
    type: double
    default_value: 5.0
    description: >-
      how long (s) the controller or the gripper may take to accept or reject a goal; without an
      answer the motion is abandoned (an error on status, the JTC's stop on the topic, nothing
      more sent, a late acceptance cancelled)
    validation:
      bounds<>: [0.1, 60.0]
  collision_check:
    type: bool
    default_value: true
    description: >-
      refuse a plan that brings a link within clearance of the table or of the scene's points
      (/tref6/scene_points of the same grounding), or two links within self_clearance
      (robot.yaml); the validator's collision rule
  clearance:
    type: double
    default_value: 0.02
    description: >-
      smallest distance (m) a plan may keep from the table and the scene's points (chosen on
      the tuning seeds of tref6-bench safety)
    validation:
      bounds<>: [0.0, 0.2]
  table_height:
    type: double
    default_value: 0.0
    description: height (m) of the table top in base_link, a plane no link may come within clearance of
    validation:
      bounds<>: [-2.0, 2.0]
  contact_radius:
    type: double
    default_value: 0.12
    description: >-
      scene points within this distance (m) of the tool point are the task object while the tool
      is in contact (task phase, and the approach within this distance of its start): not obstacles
      (chosen with clearance on the tuning seeds of tref6-bench safety)
    validation:
      bounds<>: [0.0, 0.3]
