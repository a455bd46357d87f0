# Defaults of dmp_node (ros2 run tref6_ros dmp_node --ros-args --params-file config/dmp_node.yaml)
dmp_node:
  ros__parameters:
    dry_run: false          # true: plan, validate, publish /tref6/rollout, never send the trajectory
    auto_execute: true      # plan and send on every new /tref6/task_frame (false: only on ~/execute)
    mode: tref6             # tref6 (skill in the new task frame) | baseline (paper's baseline DMP)
    goal_scaling: anchored  # anchored (goal and near-p* part kept in the task frame) | paper (|p* - x0_new| / |p* - x0_demo|, needs the interaction point) | none
    dt: 0.01                # s, sample interval of the generalised Cartesian path (0.002 .. 0.5)
    velocity_fraction: 0.8  # every segment below this fraction of the joint velocity limits (0.01 .. 1)
    max_duration: 120.0     # s, longest trajectory accepted after time parameterisation (1 .. 3600)
    trajectory_topic: /joint_trajectory_controller/joint_trajectory
    skill_file: ""          # YAML file: loaded at start-up if it exists, each learned skill saved there
    base_frame: base_link   # frame of demo path, task frames and interaction point (no tf lookup)
    settle_time: 0.3        # s, learn once the demonstration inputs were unchanged this long
    switch_max_samples: 100 # without a gripper signal: detect_switches on at most this many poses
    max_joint_state_age: 0.5    # s, plan only from a /joint_states received less than this ago (0.01 .. 60)
    fresh_joint_state_wait: 2.0 # s, a pending frame waits this long for a fresh one, then dropped (0 .. 60)
