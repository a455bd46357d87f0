"""Test-wide settings: ROS graph isolation for every test run."""

import os

from tref6_ros.system.processes import claim_domain_id

# One ROS domain per test run (one no other run on this machine holds), discovery kept on
# loopback, so parallel runs never see each other.
if "ROS_DOMAIN_ID" not in os.environ:
    os.environ["ROS_DOMAIN_ID"] = str(claim_domain_id())
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("MPLBACKEND", "Agg")
