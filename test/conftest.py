"""Test-wide settings: ROS graph isolation for every test run, and one marker per test group.

The groups are the folders: ``test/core`` (the library, no ROS graph, seconds), ``test/nodes``
(one node or ROS interface at a time) and ``test/system`` (several processes, the package
build, the launch file). Each test gets the marker of its folder, so ``pytest -m core`` runs
the fast group wherever the tests are collected from.
"""

import os
from pathlib import Path

import pytest

from tref6_ros.sim.physics.gl import gl_backend
from tref6_ros.system.processes import claim_domain_id

GROUPS = {
    "core": "the library without a ROS graph (seconds)",
    "nodes": "one node or ROS interface at a time, over a private ROS graph",
    "system": "several processes, the package build and the launch file",
}
HERE = Path(__file__).resolve().parent

# One ROS domain per test run (one no other run on this machine holds), discovery kept on
# loopback, so parallel runs never see each other.
if "ROS_DOMAIN_ID" not in os.environ:
    os.environ["ROS_DOMAIN_ID"] = str(claim_domain_id())
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("MPLBACKEND", "Agg")
gl_backend()  # before any test module imports MuJoCo, which reads MUJOCO_GL on import


def pytest_configure(config: pytest.Config) -> None:
    for name, description in GROUPS.items():
        config.addinivalue_line("markers", f"{name}: {description}")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        group = Path(item.fspath).resolve().relative_to(HERE).parts[0]
        if group not in GROUPS:
            raise pytest.UsageError(f"{item.nodeid}: tests live in test/{'|'.join(GROUPS)}/")
        item.add_marker(getattr(pytest.mark, group))
