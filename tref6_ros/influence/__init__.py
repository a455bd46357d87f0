"""Influence-point inference (TReF-6 stage 1): from one trajectory to the point it is drawn to.

``infer_influence_point`` runs one method on one path; ``infer_segments`` fits one point per
segment between known switches; ``detect_switches`` finds the switches itself. Methods:
``tref6`` (the directional maximum-likelihood estimator, default), ``paper`` (Algorithm 1
as published), ``random_init``, ``triangulation``, ``cosine``, ``quadratic``.
"""

from tref6_ros.influence.estimate import InfluenceEstimate
from tref6_ros.influence.inference import infer_influence_point
from tref6_ros.influence.methods import METHODS
from tref6_ros.influence.switches import detect_switches, infer_segments

__all__ = [
    "METHODS",
    "InfluenceEstimate",
    "detect_switches",
    "infer_influence_point",
    "infer_segments",
]
