# Physical properties of the task objects in the MuJoCo world (tref6_ros.sim.physics.tasks)
# and the physics judges' thresholds (tref6_ros.sim.physics.judges). The objects' geometry is
# not here: it is config/scenes.yaml's, shared with the open3d scenes. SI units, angles in
# degrees, friction as MuJoCo's (sliding, torsional, rolling).

door:
  mass: 1.0                     # kg, the door panel with its handle (MDF, 33 x 33 x 2 cm)
  hinge:
    range_deg: 100.0            # the door swings from closed (0) to 100 deg
    damping: 0.2                # N m s / rad
    frictionloss: 0.3           # N m: about 1 N at the handle, a cabinet hinge's stiction
    armature: 0.002             # kg m^2
  # A flap stay carries the weight of a top- or bottom-hinged door (gravcomp), so the door
  # stays where it is left rather than falling shut or open.
  stay: true
  handle_friction: [1.0, 0.01, 0.0001]

peg:
  friction: [0.8, 0.005, 0.0001]
  rod_friction: [0.3, 0.005, 0.0001]   # painted steel: the object slides down it
  # Stiff contacts (MuJoCo solref: time constant s, damping ratio; the time constant at
  # least twice the world's 2 ms step): a light object dropped from the rod's top meets the
  # 12 mm base at 2 m/s, which the default 20 ms contact would let it sink through.
  solref: [0.004, 1.0]
  # Mass of each object and the half-width (cube: half the side of its square hole; cap: its
  # bore's radius) of the through hole that lets it drop over a rod; the ring's hole is the
  # torus's own (radius - tube).
  objects:
    red_cube: {mass: 0.030, hole: 0.011}
    blue_cap: {mass: 0.015, hole: 0.011}
    green_ring: {mass: 0.010}
  segments: 12                  # boxes (cap) or capsules (ring) around the hole

wiping:
  brush_mass: 0.08              # kg, the block
  # The felt pad is a body of its own on a slide joint along the brush's axis: a spring of
  # this stiffness (N/m) and damping (N s/m), so 20 N compress the 8 mm felt 4 mm; it gives
  # way by at most `felt_travel` (m). (MuJoCo's soft contacts scale with the held mass: a
  # spring is the same whether the brush lies free or the arm holds it.)
  felt_mass: 0.01               # kg
  felt_armature: 0.01           # kg: keeps the spring's period well above the 2 ms step
  felt_stiffness: 5000.0
  felt_damping: 20.0
  felt_travel: 0.006
  felt_friction: [0.5, 0.005, 0.0001]
  board_friction: [0.4, 0.005, 0.0001]

judges:
  door: {min_angle_deg: 60.0}
  # The object's centre within the rod's radius plus this much of its axis, below its top,
  # moving slower than rest_speed over the last rest_window seconds.
  peg: {tolerance: 0.012, rest_speed: 0.01, rest_window: 0.2}
  wiping:
    force_range: [1.0, 20.0]    # N, the felt's normal force on the board
    force_fraction: 0.9         # of the stroke's duration inside force_range
    swept_fraction: 0.8         # of the stain's area under the felt at some time
    contact_gap: 0.003          # m: a felt point this near the board touches it
    raster: 0.001               # m, the stain's raster cell
  # A grasp slips when the held object loses its holder for longer than this before release.
  slip_time: 0.1
  collision_force: 0.5          # N: lighter touches of the fixed parts are not collisions

# The randomised family (tref6_ros.sim.physics.tasks.family): uniform ranges (metres,
# degrees) of what it draws. The tuning and held-out splits draw from `ranges` with other
# seeds; held-out-wide from `ranges` with `wide`'s entries instead.
family:
  ranges:
    cabinet_size_m: [0.30, 0.42]      # the cabinet's width and height
    door_yaw_deg: [-35.0, 35.0]
    door_x_m: [0.64, 0.72]            # the cabinet's front centre
    door_y_m: [-0.12, 0.12]
    plinth_m: [0.10, 0.14]            # a bottom-hinged cabinet stands on a plinth
    handle_length_m: [0.06, 0.10]
    object_scale: [0.85, 1.15]        # of the peg object's sizes (its hole keeps its size)
    object_x_m: [0.32, 0.44]
    object_y_m: [-0.28, -0.14]
    rod_x_m: [0.46, 0.65]
    rod_y_m: [-0.08, 0.20]
    rod_height_m: [0.14, 0.25]
    rod_radius_m: [0.005, 0.008]
    tilt_deg: [30.0, 90.0]
    board_x_jitter_m: [-0.02, 0.02]   # about the paper's place for the drawn tilt
    board_y_m: [-0.08, 0.08]
    stain_radius_m: [0.020, 0.035]
    stain_along: [0.35, 0.65]         # fraction of the board's length
    stain_across_m: [-0.06, 0.06]
  wide:
    cabinet_size_m: [0.26, 0.46]
    door_yaw_deg: [-40.0, 40.0]
    door_x_m: [0.62, 0.74]
    door_y_m: [-0.15, 0.15]
    handle_length_m: [0.05, 0.12]
    object_scale: [0.8, 1.2]
    rod_height_m: [0.12, 0.27]
    rod_radius_m: [0.004, 0.0085]
    tilt_deg: [25.0, 90.0]
    board_y_m: [-0.10, 0.10]
    stain_radius_m: [0.016, 0.04]
    stain_along: [0.3, 0.7]
    stain_across_m: [-0.08, 0.08]
