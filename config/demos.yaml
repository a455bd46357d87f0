# Synthetic kinesthetic demonstrations and the shipped bags (tref6_ros.sim.demos,
# tref6_ros.tools.make_bags). SI units: m, s, rad unless a key says _deg or _hz.
#
# A demonstration is the Gen3's tool_frame (config/robot.yaml) moved by a "human" through the
# task in a scene of tref6_ros.sim.scenes: a rest, a reach (gripper open) to the scene's
# interaction point, the gripper closing, then the task phase. Every segment is a straight
# line or a circular arc timed with a smooth speed profile, and a seeded, low-pass tremor is
# added; the joint states come from tref6_ros.robot.cartesian_to_joint.

rates:
  joint_states_hz: 100.0      # the driver publishes faster (1 kHz controller); kept small
  camera_hz: 2.0              # colour + registered depth + camera_info
  camera_window_s: 1.0        # camera frames only while the arm is still at the start

timing:
  rest_s: 1.0                 # the arm still at the start pose (the start-state snapshot)
  gripper_close_s: 0.6        # robotiq_85_left_knuckle_joint 0.0 -> 0.8, arm still
  gripper_open_s: 0.5         # peg release
  hold_s: 0.3                 # still after the gripper has moved / at the end
  # Segment durations are length / mean speed, never below min_segment_s.
  reach_speed: 0.14           # m/s, start pose -> pre-grasp
  approach_speed: 0.05        # m/s, pre-grasp -> grasp, and the careful moves near contact
  carry_speed: 0.12           # m/s, moving a grasped object through free space
  pull_speed: 0.09            # m/s, handle speed while the door opens
  turn_speed: 0.45            # rad/s, largest mean tool rotation rate
  min_segment_s: 0.6
  # Segments in which a joint would exceed this fraction of its velocity limit are slowed.
  joint_speed_fraction: 0.7
  # Cruise profiles (door pull, peg swing, wiping loops): speed ramps up and down over this
  # fraction of the segment at each end and is constant in between.
  cruise_ramp: 0.2

tremor:
  position_rms: 0.0003        # m per axis, free motion
  rotation_rms_deg: 0.05      # per axis
  cutoff_hz: 2.5              # low-pass: the arm's inertia filters faster physiological tremor
  contact_compliance: 0.1     # fraction of the tremor left across a contact constraint
  # Signal-dependent noise (Harris and Wolpert 1998): the tremor scales with the nominal
  # speed up to these references and vanishes where the motion stops.
  reference_speed: 0.1        # m/s
  reference_turn: 0.5         # rad/s

start:
  # Start joint state of every bag: "observation" = IK of the task's wrist observation pose
  # (tref6_ros.sim.scenes.wrist_observation_pose), or a named pose of tref6_ros.robot.
  fixed: home
  wrist: observation

peg:
  pregrasp_height: 0.10       # above the object's grasp point
  # Lift a little, carry straight to the start of a circle about the rod top (the influence
  # point), swing up and over on it to straight above the rod, pause, lower onto the rod.
  lift_height: 0.03
  swing_radius: 0.16
  swing_start_deg: 120.0      # start of the swing: angle from straight above the rod top
  release_height: 0.015       # tool point above the rod top when the gripper opens
  apex_pause_s: 0.25

door:
  pregrasp_distance: 0.10     # out from the handle along the door's normal
  opening_deg: 75.0           # the pull turns the handle this far about the hinge axis

wiping:
  pregrasp_height: 0.10       # above the brush's grasp point
  lift_height: 0.08           # brush lifted straight up before the carry
  contact_distance: 0.05      # pre-contact point this far off the board along its normal
  # Scrubbing loops on the board: an ellipse about the stain centre, semi-axes across
  # (horizontal, along the board's width) and along the board's slope.
  loop_across: 0.055
  loop_along: 0.02
  loops: 3
  loop_hz: 0.7
  liftoff_distance: 0.04

bags:
  seed: 0
  start_time_s: 1735689600    # 2025-01-01T00:00:00Z: bag clocks are deterministic
  new_scene_duration_s: 2.0   # arm still at its start pose
  jpeg_quality: 90
  # Demonstration bags: each task's demo scene, once per camera listed.
  demo_cameras: [fixed, wrist]
  # New-scene bags per camera and task (variation names of
  # tref6_ros.sim.scenes.list_variations), with the variations the paper's method failed on
  # (hinge at the top, purple rod).
  new_scenes:
    fixed:
      peg: [red_cube-purple_rod, green_ring-yellow_rod]
      door: [hinge_right-left_angled, hinge_top-frontal, hinge_left-left_angled]
      wiping: [blue_stain-tilt_45, black_stain-tilt_90, red_stain-tilt_30]
    wrist:
      peg: [red_cube-purple_rod]
      door: [hinge_top-frontal]
      wiping: [black_stain-tilt_90]

# The Robotiq 2F-85 on /joint_states (kinova-gen3.md): 0.0 open, 0.8 closed.
gripper: {joint: robotiq_85_left_knuckle_joint, open: 0.0, closed: 0.8}
