# Defaults of tref6_ros.robot: the Gen3 model, its IK and the controller time parameterisation.
# Every public function of tref6_ros.robot reads its defaults from here; keyword arguments
# override them call by call.

# URDF of the arm, relative to this config directory (or an absolute path).
urdf: gen3_7dof.urdf

# Tool point relative to end_effector_link (the "tool_frame" of the model). Identity means the
# tool point is end_effector_link itself (Kinova's tool_frame without a gripper). Set it to
# the TCP of the mounted tool, e.g. the grasp point between the fingers of a gripper.
tool_offset:
  xyz: [0.0, 0.0, 0.0]          # m
  quat_xyzw: [0.0, 0.0, 0.0, 1.0]

ik:
  position_tolerance: 1.0e-5    # m, a solution is accepted below this position error ...
  orientation_tolerance: 1.0e-4 # rad, ... and below this orientation error
  max_iterations: 100           # damped least-squares iterations per attempt
  damping: 1.0e-6               # base damping; the solver adds the squared error to it
  max_step: 0.5                 # rad, largest joint change per iteration
  restarts: 8                   # random restarts of Gen3.ik when the seed does not converge
  random_seed: 0                # restarts are reproducible
  # Null-space step towards the middle of the joint ranges (joints with limits) on the first
  # iteration of each solve, never larger than the task step: along a warm-started path the
  # elbow's self-motion keeps joint_2 and joint_6 off their limits. 0 switches it off.
  posture_gain: 0.5

cartesian:
  first_restarts: 8             # random restarts for the first waypoint only
  max_joint_step: 0.5           # rad, consecutive waypoints moving a joint more are flagged

timing:
  velocity_fraction: 0.8        # every segment below this fraction of the velocity limits
  acceleration_limit: 2.0       # rad/s^2, every joint (the driver's URDF gives none)
  max_duration: 300.0           # s, longest trajectory the stretching may produce
  min_segment: 0.002            # s, shortest time between two points (controller runs 1 kHz)
  smoothing_window: 0.05        # s, half-width of the neighbourhood stretched together

# Collision model (tref6_ros.robot.collision): one volume per link, fitted to the segment from
# the link's joint to the next joint (Kinova's link lengths, read from the URDF), with these
# radii (m; the Gen3's large actuators are about 9 cm across, the small ones about 8 cm).
# base_link and bracelet_link are flat-ended cylinders (the base stands on the table, the
# bracelet ends at the tool flange), the others capsules.
collision:
  radii:
    base_link: 0.05
    shoulder_link: 0.05
    half_arm_1_link: 0.045
    half_arm_2_link: 0.045
    forearm_link: 0.04
    spherical_wrist_1_link: 0.04
    spherical_wrist_2_link: 0.04
    bracelet_link: 0.045
  # The tool: a cylinder of this radius from end_effector_link to tool_frame (the gripper's
  # body up to the tool point); none while the tool offset is shorter than 1 mm.
  tool_radius: 0.045
  self_clearance: 0.01     # m, two links of the arm closer than this are refused
  sweep_margin: 0.01       # m, the plan is checked at points this far apart in link motion
  self_filter: 0.03        # m, scene points this near the arm at the plan's start are the arm
  table_band: 0.01         # m, scene points less than this above the table top are the table
