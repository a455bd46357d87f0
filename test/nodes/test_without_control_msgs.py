"""Where control_msgs is not installed, arm_sim_node and dmp_node use the topic, saying so once.

control_msgs is hidden from the node processes by a package of that name on PYTHONPATH that
refuses to import (the venv's stand-in stays installed for the other tests).
"""

import os

import pytest
from ros_helpers import NodeProcess, wait_until

HIDDEN = "control_msgs hidden by the test"


@pytest.fixture(scope="module")
def hidden_env(tmp_path_factory):
    shim = tmp_path_factory.mktemp("no_control_msgs")
    (shim / "control_msgs").mkdir()
    (shim / "control_msgs" / "__init__.py").write_text(f"raise ImportError({HIDDEN!r})\n")
    return {"PYTHONPATH": os.pathsep.join(p for p in (str(shim), os.environ.get("PYTHONPATH"))
                                          if p)}


def test_arm_sim_node_serves_only_the_topic(graph, hidden_env):
    proc = NodeProcess("arm_sim_node", {"joint_states_topic": "/hidden/joint_states",
                                        "trajectory_topic": "/hidden/joint_trajectory",
                                        "action_name": "/hidden/follow_joint_trajectory"},
                       ros_args=["-r", "__node:=arm_sim_hidden"], env=hidden_env)
    try:
        assert proc.wait_for_output("listening on /hidden/joint_trajectory", timeout=60), \
            proc.output()
        assert wait_until(lambda: graph.node.count_subscribers("/hidden/joint_trajectory") > 0)
        names = [name for name, _ in graph.node.get_topic_names_and_types()]
        assert not any(n.startswith("/hidden/follow_joint_trajectory") for n in names)
        out = proc.output()
        assert out.count("control_msgs is not installed") == 1, out
        assert HIDDEN in out and "serving the trajectory topic only" in out
    finally:
        assert proc.stop() == 0


def test_dmp_node_says_once_that_it_uses_the_topic(hidden_env):
    proc = NodeProcess("dmp_node", {"dry_run": True, "auto_execute": False},
                       ros_args=["-r", "__node:=dmp_hidden"], env=hidden_env)
    try:
        assert proc.wait_for_output("waiting for a demonstration", timeout=60), proc.output()
        out = proc.output()
        assert out.count("control_msgs is not installed") == 1, out
        assert "trajectories go out on /joint_trajectory_controller/joint_trajectory only" in out
    finally:
        assert proc.stop() == 0
