"""Fixtures of the node tests: one graph client per test module."""

import pytest
from ros_helpers import GraphClient


@pytest.fixture(scope="module")
def graph(request: pytest.FixtureRequest):
    """The module's graph client (a node of its own in the test's private ROS domain)."""
    client = GraphClient(f"{request.module.__name__.removeprefix('test_')}_test")
    yield client
    client.close()
