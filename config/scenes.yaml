# Synthetic RGB-D scenes of the paper's three real-world tasks (tref6_ros.sim.scenes).
#
# Frames and units: base_link of the Gen3 at the origin, x forward, y left, z up, metres.
# The arm is mounted on the table top: the table surface is z = 0. Angles in degrees here.
# Colours are albedos (linear RGB in [0, 1]).
# Variation names: peg "<object>-<colour>_rod", door "hinge_<side>-<orientation>",
# wiping "<colour>_stain-tilt_<deg>", and "demo" for each task's demonstration scene.

render:
  light_direction: [-0.6, 0.3, 0.8]   # towards the light, base_link
  ambient: 0.4
  diffuse: 0.6

# Depth-noise model (tref6_ros.sim.scenes.noise.DepthNoise): active stereo, 1 mm steps.
noise:
  sigma0: 0.0005           # m, noise floor
  k_range2: 0.002          # m per m^2: sigma = 2.5 mm at 1 m, 0.8 mm at 0.4 m
  k_angle: 0.05            # incidence-angle growth factor
  grazing_start_deg: 75.0  # dropouts start at this incidence angle ...
  grazing_full_deg: 88.0   # ... and are certain from this one
  edge_jump: 0.02          # m, a depth step this large marks an edge
  edge_width: 1            # px of occlusion shadow behind an edge
  edge_dropout: 0.5        # probability of losing a shadow pixel
  speckle_dropout: 0.002   # random missing pixels
  flying_pixels: 0.0       # probability of a mixed-depth reading at a depth edge
  quantisation: 0.001      # m
  min_range: 0.15          # m
  max_range: 6.0           # m
  rgb_sigma: 2.0           # grey levels of colour noise

environment:
  table: {center: [0.6, 0.0], size: [2.6, 5.0], thickness: 0.03, albedo: [0.72, 0.60, 0.45]}
  wall: {x: 1.9, height: 1.5, thickness: 0.05, albedo: [0.78, 0.78, 0.76]}

# Observation poses of the wrist camera (colour optical frame) per task, as a look-at; the
# arm's end_effector_link pose follows from the Kinova mounting (Scene.T_base_ee). Each is
# reachable by the Gen3 (IK from the home pose; checked in test/test_scenes.py).
wrist_views:
  peg: {eye: [0.12, -0.02, 0.72], target: [0.50, -0.04, 0.10]}
  door: {eye: [-0.06, 0.0, 0.70], target: [0.58, 0.0, 0.16]}
  wiping: {eye: [0.12, -0.04, 0.66], target: [0.50, -0.08, 0.10]}

peg:
  task_label: drop the object onto the rod
  rod: {radius: 0.007, base_radius: 0.035, base_height: 0.012, base_albedo: [0.30, 0.30, 0.32]}
  # Five rods: place (x, y) and top height above the table. Red is the demonstration's rod.
  rods:
    red: {xy: [0.55, 0.10], height: 0.20, albedo: [0.80, 0.07, 0.07]}
    blue: {xy: [0.60, -0.06], height: 0.24, albedo: [0.08, 0.22, 0.82]}
    yellow: {xy: [0.50, 0.20], height: 0.15, albedo: [0.92, 0.80, 0.06]}
    purple: {xy: [0.65, 0.18], height: 0.22, albedo: [0.48, 0.10, 0.66]}
    green: {xy: [0.46, 0.00], height: 0.18, albedo: [0.08, 0.60, 0.16]}
  # The grasped objects, each with a hole that lets it drop over a rod.
  objects:
    red_cube: {shape: cube, size: 0.04, xy: [0.36, -0.24], albedo: [0.82, 0.10, 0.08]}
    blue_cap: {shape: cap, radius: 0.022, height: 0.025, xy: [0.42, -0.26], albedo: [0.10, 0.25, 0.85]}
    green_ring: {shape: ring, radius: 0.025, tube: 0.007, xy: [0.34, -0.18], albedo: [0.10, 0.66, 0.20]}
  demo: {object: red_cube, rod: red, object_xy: [0.40, -0.20], rod_xy: [0.55, 0.10]}

door:
  task_label: open the cabinet door
  cabinet: {width: 0.36, height: 0.36, depth: 0.30, bottom_z: 0.0, albedo: [0.86, 0.86, 0.83]}
  door: {margin: 0.015, thickness: 0.02, proud: 0.001, albedo: [0.62, 0.76, 0.60]}
  # Blue tape over the hinge seam, as the authors marked theirs; the hinge axis runs along
  # its centre line on its surface.
  seam: {width: 0.016, thickness: 0.0005, albedo: [0.10, 0.28, 0.85]}
  # A small metal bar handle near the edge opposite the hinge, parallel to it.
  handle: {length: 0.08, bar: 0.012, standoff: 0.03, post: 0.008, inset: 0.045, albedo: [0.60, 0.61, 0.64]}
  # Cabinet yaw about +z (counter-clockwise seen from above); frontal faces the base (-x).
  # left_angled is turned left (front normal towards -y), right_angled turned right.
  orientations: {frontal: 0.0, left_angled: 30.0, right_angled: -30.0}
  # Front-face centre (x, y) per orientation and hinge side, or (x, y, bottom_z) for a cabinet
  # raised on a plinth. The door opens 75 deg towards the arm: its handle ends ~0.28 m nearer
  # the base, so the cabinets stand 0.66-0.70 m out (nearer, the elbow folds onto joint_4's
  # limit). A bottom-hinged door ends face down with the gripper under it pointing up: those
  # cabinets stand on a 12 cm plinth (on the table, the wrist would pass below the table top
  # and joint_2 reach its limit), and the frontal one sits off the arm's centre line (straight
  # ahead, the wrist folds onto joint_6's limit). Checked by test/test_reach.py.
  placements:
    frontal: {right: [0.68, 0.02], left: [0.68, -0.02], bottom: [0.66, 0.10, 0.12], top: [0.68, 0.0]}
    left_angled: {right: [0.66, 0.12], left: [0.70, 0.10], bottom: [0.66, 0.12, 0.12], top: [0.67, 0.12]}
    right_angled: {right: [0.70, -0.10], left: [0.66, -0.12], bottom: [0.66, -0.12, 0.12], top: [0.67, -0.12]}
  demo: {hinge: right, orientation: frontal, xy: [0.60, 0.05]}

wiping:
  task_label: wipe the stain off the whiteboard
  # Tilt is the board's angle to the table (90 = upright), leaning away from the arm.
  board: {width: 0.40, length: 0.30, thickness: 0.012, albedo: [0.94, 0.94, 0.93]}
  # Stain: a marker blot on the writing surface, at a fraction of the board's length.
  stain: {radius: 0.028, thickness: 0.0005, along: 0.5, across: 0.0}
  stains:
    blue: {albedo: [0.10, 0.20, 0.80], description: blue marker stain}
    black: {albedo: [0.07, 0.07, 0.08], description: black marker stain}
    red: {albedo: [0.80, 0.08, 0.08], description: red marker stain}
  # Bottom front edge centre (x, y) of the board per tilt.
  tilts:
    30: {xy: [0.46, 0.02]}
    45: {xy: [0.50, 0.00]}
    90: {xy: [0.62, 0.00]}
  brush: {size: [0.12, 0.05, 0.03], felt: 0.008, xy: [0.36, -0.24], yaw: 0.0,
          albedo: [0.95, 0.95, 0.95], felt_albedo: [0.22, 0.22, 0.25]}
  demo: {stain: blue, tilt: 45, board_xy: [0.52, 0.04], brush_xy: [0.38, -0.22]}
