"""Perception: camera models and grounding of the influence point in RGB-D images."""
