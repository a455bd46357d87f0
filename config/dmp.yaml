# Defaults of tref6_ros.dmp and tref6_ros.skill (SI units). Read by tref6_ros.dmp.params;
# every function that takes one of these as an argument uses this file's value for None.
dmp:
  # Normalised Gaussian basis functions per dimension of the forcing term.
  n_basis: 50
  # Transformation system tau*dz = alpha_z*(beta_z*(g - y) - z) + f, tau*dy = z.
  alpha_z: 25.0
  # alpha_z / 4: critically damped.
  beta_z: 6.25
  # Canonical phase tau*ds = -alpha_s*s reaches this value at t = tau: alpha_s = -ln(0.01) = 4.61.
  final_phase: 0.01
  # Width rule: a basis function has this value at the centre of its neighbour,
  # h_i = -ln(basis_overlap) / (c_i - c_(i+1))^2 (centres spaced uniformly in time).
  basis_overlap: 0.5
  # Ridge term of the least-squares fit, relative to the mean diagonal of Phi^T Phi.
  regularization: 1.0e-10
skill:
  # Deployment rule for the task phase: "anchored" (this project's rule) keeps the part of the
  # task worked near the influence point p* exactly as demonstrated in the task frame and
  # carries the object there from the new task start with the demonstrated transfer, its
  # start moved onto the new one; "paper" scales the relative motion by
  # |p* - x0_new| / |p* - x0_demo| (Appendix "DMP Roll Out Definition"); "none" is the plain
  # relative DMP without that scaling.
  goal_scaling: anchored
  # "anchored": the part near p* begins where the demonstrated tool, having come within this
  # fraction of its task-start distance from p*, next comes to rest (peg: the swing over the
  # rod; wiping: pressing the brush onto the board; door: the handle never comes closer to
  # the hinge, so the whole pull is the transfer and ends at the demonstrated goal).
  anchor_fraction: 0.5
  # "At rest": tool speed below this fraction of the task phase's peak speed.
  rest_speed_fraction: 0.05
  # Gripper signal (0 open, 1 closed) above which the gripper counts as closed.
  gripper_closed_threshold: 0.5
  # Sample interval of generalised trajectories (s).
  rollout_dt: 0.01
  # Reach without a demonstrated reach phase: minimum-jerk at this speed (m/s) ...
  reach_speed: 0.1
  # ... and never shorter than this (s).
  reach_min_duration: 1.0
