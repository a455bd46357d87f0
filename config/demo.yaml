# Defaults of tref6-demo (tref6_ros.system.demo), the whole system on the shipped bags.
# The nodes themselves take their defaults from config/schema/<node>.yaml; the runner overrides only
# what the run needs (bag paths, output folders, the camera mounting, the arm's start state).

bags_dir: ""                # "" = bags/ of the source checkout (or ./bags)

# New-scene bag per camera and task (bags/README.md lists them); the demonstration bag is
# always <task>_demo_<camera>. door: hinge right, cabinet turned left; peg: the green ring onto
# the yellow rod (another object and rod colour than the demonstration's); wiping: a red
# stain on a board tilted to 30 degrees (the demo: blue, 45). The wrist camera's scenes are
# the variations the paper's method failed on (hinge at the top, purple rod) and the upright
# board.
scenes:
  fixed:
    door: door_hinge_right-left_angled_fixed
    peg: peg_green_ring-yellow_rod_fixed
    wiping: wiping_red_stain-tilt_30_fixed
  wrist:
    door: door_hinge_top-frontal_wrist
    peg: peg_red_cube-purple_rod_wrist
    wiping: wiping_black_stain-tilt_90_wrist

demo_rate: 1.0              # replay speed of the demonstration bag (1 = real time)
timeout: 480.0              # s, the whole run
settle: 0.5                 # s after the demo replay ends before record_node's ~/stop
replay_start_delay: 2.0     # s from ~/play to the first message: replay_node creates its
                            # publishers on ~/play, and every subscriber (not only the first,
                            # which is all wait_for_subscribers waits for) must match first
discovery_margin: 3.5       # s from the arm's first joint state to the new scene, so that
                            # every pair of nodes matched (Fast DDS re-announces every 3 s)

# Longest wait of each stage (s), cut to what is left of `timeout`. record and execute add
# the bag's (resp. the trajectory's) own duration.
stage_timeouts:
  start: 90.0               # every node up (imports, DDS discovery)
  record: 30.0
  infer: 90.0
  ground_demo: 90.0
  learn: 90.0
  arm: 60.0
  ground_scene: 60.0
  plan: 120.0
  execute: 30.0
