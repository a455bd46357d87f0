"""Simulators: the paper's point-mass protocol and synthetic RGB-D scenes."""
