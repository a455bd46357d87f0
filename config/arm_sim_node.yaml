# Defaults of arm_sim_node, the stand-in Gen3 + joint_trajectory_controller
# (ros2 run tref6_ros arm_sim_node --ros-args --params-file config/arm_sim_node.yaml)
arm_sim_node:
  ros__parameters:
    rate: 100.0                 # Hz, /joint_states and interpolation
    initial_pose: home          # home | retract | zero | custom (then initial_positions)
    initial_positions: [0.0, 0.2618, 3.141592653589793, -2.2689, 0.0, 0.9599, 1.5707963267948966]
    acceptance: all             # all: JTC rules + joint limits reject; controller: JTC rules only
    gripper_position: 0.0       # robotiq_85_left_knuckle_joint (0.0 open, 0.8 closed)
    publish_gripper: true
    joint_states_topic: /joint_states
    trajectory_topic: /joint_trajectory_controller/joint_trajectory
