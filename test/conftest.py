"""Test-wide settings: ROS graph isolation for every test run."""

import os
import random

# One ROS domain per test run, discovery kept on loopback, so parallel runs never see each other.
os.environ.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(1, 100)))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("MPLBACKEND", "Agg")
