# Success criteria of the three tasks (tref6_ros.pipeline.success): the executed motion of
# tref6-demo and every row of the task benchmark (tref6-bench tasks) are judged by these,
# against the new scene's ground truth. SI units.
criteria:
  door_max_deviation_m: 0.02     # handle path within this of the true arc about the hinge
  door_min_opening_deg: 60.0     # and the door opened at least this far
  peg_axis_m: 0.01               # release point within this of the rod's axis
  peg_height_m: [0.0, 0.03]      # and this far above the rod's top
  peg_approach_deg: 30.0         # the last 3 cm of the approach within this of straight down
  wiping_plane_m: 0.005          # the brush's felt within this of the board's plane
  wiping_fraction: 0.9           # for at least this fraction of the stroke
