"""Discrete movement primitives: position, unit-quaternion orientation, and 6-DoF pose DMPs.

Transformation system (Ijspeert et al. 2013), in goal-relative form ``e``::

    tau * dz/dt = alpha_z * (beta_z * (0 - e) - z) + f(s),   tau * de/dt = z,
    tau * ds/dt = -alpha_s * s,   f(s) = s * sum_i psi_i(s) w_i / sum_i psi_i(s)

with ``e = y - g`` for positions and ``e = 2 log(g * conj(q))`` for orientations (Ude et al.
2014). Defaults (``config/dmp.yaml``): ``alpha_z = 25``, ``beta_z = alpha_z / 4`` (critical
damping), ``alpha_s = -ln 0.01`` (the phase falls to 0.01 at ``t = tau``), 50 Gaussians per
dimension with centres uniform in time and each one worth 0.5 at its neighbour's centre.
Weights are a ridge-regularised least-squares fit of the forcing target; rollouts are exact
for a piecewise-linear forcing term (:mod:`tref6_ros.dmp.transformation`).
"""

from tref6_ros.dmp.linear import LinearDMP, check_times, rollout_grid
from tref6_ros.dmp.orientation import OrientationDMP
from tref6_ros.dmp.params import DMPParams, SkillParams, dmp_params, load_params, skill_params
from tref6_ros.dmp.pose import PoseDMP
from tref6_ros.dmp.position import PositionDMP

__all__ = [
    "DMPParams",
    "LinearDMP",
    "OrientationDMP",
    "PoseDMP",
    "PositionDMP",
    "SkillParams",
    "check_times",
    "dmp_params",
    "load_params",
    "rollout_grid",
    "skill_params",
]
