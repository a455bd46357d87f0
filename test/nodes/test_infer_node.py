"""infer_node as a process over real DDS: inference, latching, service, parameters, bad input."""


import numpy as np
import pytest
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Path
from ros_helpers import NodeProcess, node_help, params_file, status_of
from std_msgs.msg import Float64MultiArray, String

from msg_adapters.path import arrays_to_path, point_stamped_to_array
from msg_adapters.types import rosbags_factory
from tref6_ros.bags import BagWriter
from tref6_ros.nodes.node_support import LATCHED_QOS, STATUS_QOS
from tref6_ros.sim.pointmass import simulate
from tref6_ros.sim.recordings import door_arc, record

T0_NS = 1_700_000_000_000_000_000


def stamps(times: np.ndarray) -> np.ndarray:
    """Epoch stamps in integer ns (float epoch seconds would lose sub-microsecond precision)."""
    return T0_NS + np.round(np.asarray(times) * 1e9).astype(np.int64)


def demo_path(seed: int, frame: str = "base_link") -> tuple[Path, np.ndarray]:
    """A noise-free point-mass demonstration (the paper's simulation) and its true point."""
    run = simulate(seed, 0.0)
    return arrays_to_path(run.positions, stamps_ns=stamps(run.times), frame_id=frame), run.point


@pytest.fixture(scope="module")
def node():
    """Defaults from infer_node's params file; time parameterisation for the timed simulation."""
    proc = NodeProcess(
        "infer_node",
        {"parameterization": "time"},
        ros_args=["--params-file", params_file("infer_node")],
    )
    yield proc
    proc.stop()


@pytest.fixture(scope="module")
def io(graph, node):
    """Path publisher, point and status inboxes, shared by the tests in order."""
    pub = graph.publisher("/tref6/demo/path", Path, LATCHED_QOS)
    points = graph.subscribe("/tref6/influence_point", PointStamped, LATCHED_QOS)
    status = graph.subscribe("/infer_node/status", String, STATUS_QOS)
    assert graph.wait_for_subscriber(pub), node.output()
    return pub, points, status


def wait_status(status, predicate, start=0):
    return status.wait_for(lambda m: predicate(status_of(m)), start=start)


def test_help_needs_no_ros_graph():
    out = node_help("infer_node")
    assert "/tref6/influence_point" in out and "~/infer" in out


def test_params_file_defaults_and_override(graph, node, io):
    values = graph.get_parameters(
        "/infer_node", ["method", "seed", "parameterization", "path_topic", "bag_path"]
    )
    assert values == {
        "method": "tref6",
        "seed": 0,
        "parameterization": "time",
        "path_topic": "/tref6/demo/path",
        "bag_path": "",
    }


def test_point_arrives_near_the_true_point(graph, node, io):
    pub, points, status = io
    msg, truth = demo_path(seed=1)
    pub.publish(msg)
    got = points.wait_for()
    assert got is not None, node.output()
    _, point, frame = point_stamped_to_array(got)
    assert frame == "base_link"
    assert np.linalg.norm(point - truth) < 1e-3
    ok = wait_status(status, lambda s: s["state"] == "ok")
    assert ok is not None, node.output()
    report = status_of(ok)
    assert report["method"] == "tref6" and report["n_samples"] > 50
    np.testing.assert_allclose(report["point"], point)


def test_late_joining_subscriber_gets_the_point(graph, io):
    _, points, _ = io
    assert points.wait_for() is not None
    late = graph.subscribe("/tref6/influence_point", PointStamped, LATCHED_QOS)
    got = late.wait_for()
    assert got is not None
    np.testing.assert_allclose(
        point_stamped_to_array(got)[1], point_stamped_to_array(points.snapshot()[-1])[1]
    )


def test_bad_parameter_values_are_refused_with_a_reason(graph, io):
    (result,) = graph.set_parameters("/infer_node", {"method": "magic"})
    assert not result.successful
    assert "method='magic' refused: must be one of" in result.reason and "tref6" in result.reason
    (result,) = graph.set_parameters("/infer_node", {"seed": -3})
    assert not result.successful and "out of range" in result.reason
    (result,) = graph.set_parameters("/infer_node", {"parameterization": 2.0})
    assert not result.successful and "type" in result.reason.lower()
    (result,) = graph.set_parameters("/infer_node", {"path_topic": "/elsewhere"})
    assert not result.successful and "read-only" in result.reason
    values = graph.get_parameters("/infer_node", ["method", "seed", "parameterization"])
    assert values == {"method": "tref6", "seed": 0, "parameterization": "time"}


def test_infer_service_reruns_with_the_current_parameters(graph, node, io):
    _, points, _ = io
    before = len(points.snapshot())
    (result,) = graph.set_parameters("/infer_node", {"method": "triangulation"})
    assert result.successful, result.reason
    response = graph.trigger("/infer_node/infer")
    assert response is not None, node.output()
    assert response.success, response.message
    assert "triangulation" in response.message
    assert points.wait_count(before + 1)
    _, truth = demo_path(seed=1)
    assert np.linalg.norm(point_stamped_to_array(points.snapshot()[-1])[1] - truth) < 0.05
    (result,) = graph.set_parameters("/infer_node", {"method": "tref6"})
    assert result.successful


@pytest.mark.parametrize("case", ["empty", "one point", "nan"])
def test_bad_paths_are_reported_and_the_node_keeps_running(graph, node, io, case):
    pub, points, status = io
    msg, _ = demo_path(seed=2)
    if case == "empty":
        msg.poses = []
        expected = "0 pose(s)"
    elif case == "one point":
        msg.poses = msg.poses[:1]
        expected = "1 pose(s)"
    else:
        msg.poses[40].pose.position.x = float("nan")
        expected = "path pose 40 of 100 has a non-finite position"
    start = len(status.snapshot())
    n_points = len(points.snapshot())
    pub.publish(msg)
    err = wait_status(status, lambda s: s["state"] == "error", start=start)
    assert err is not None, node.output()
    assert expected in status_of(err)["message"]
    assert node.alive()
    assert len(points.snapshot()) == n_points  # nothing published for bad input
    good, truth = demo_path(seed=3 + len(case))
    pub.publish(good)
    assert points.wait_count(n_points + 1), node.output()
    assert np.linalg.norm(point_stamped_to_array(points.snapshot()[-1])[1] - truth) < 1e-3


def test_path_from_a_bag_parameter(graph, node, io, tmp_path):
    _, points, status = io
    run = simulate(11, 0.0)
    bag = tmp_path / "demo_bag"
    with BagWriter(bag) as w:
        w.write(
            "/tref6/demo/path",
            T0_NS,
            arrays_to_path(
                run.positions,
                stamps_ns=stamps(run.times),
                frame_id="world",
                types=rosbags_factory(),
            ),
        )
    start = len(status.snapshot())
    (result,) = graph.set_parameters("/infer_node", {"bag_path": str(tmp_path / "missing")})
    assert result.successful
    err = wait_status(status, lambda s: s["state"] == "error", start=start)
    assert err is not None and "does not exist" in status_of(err)["message"]
    n_points = len(points.snapshot())
    (result,) = graph.set_parameters("/infer_node", {"bag_path": str(bag)})
    assert result.successful
    got = points.wait_for(lambda m: m.header.frame_id == "world", start=n_points)
    assert got is not None, node.output()
    assert np.linalg.norm(point_stamped_to_array(got)[1] - run.point) < 1e-3


def test_invalid_start_up_parameter_stops_with_a_reason():
    proc = NodeProcess("infer_node", {"method": "magic"}, ros_args=["-r", "__node:=infer_bad"])
    try:
        proc.proc.wait(60)
    finally:
        proc.stop()
    out = proc.output()
    assert proc.proc.returncode == 2, out
    assert "must be one of" in out and "Traceback" not in out


def test_only_the_task_phase_is_fitted_when_a_gripper_signal_comes(graph, node, io):
    """A two-point run: the gripper closes at the switch, so the fit gets the second point."""
    pub, points, status = io
    run = simulate(21, 0.0, switch_fractions=(0.5,))
    switch = run.switches[0]
    gripper = np.zeros(len(run.positions))
    gripper[switch + 1 :] = 1.0  # closes after the switch sample (its force is the first's)
    grip_pub = graph.publisher("/tref6/demo/gripper", Float64MultiArray, LATCHED_QOS)
    assert graph.wait_for_subscriber(grip_pub), node.output()
    n_points = len(points.snapshot())
    start = len(status.snapshot())
    grip_pub.publish(Float64MultiArray(data=gripper.tolist()))
    pub.publish(arrays_to_path(run.positions, stamps_ns=stamps(run.times), frame_id="base_link"))
    assert points.wait_count(n_points + 1), node.output()
    point = point_stamped_to_array(points.snapshot()[-1])[1]
    assert np.linalg.norm(point - run.points[1]) < 1e-3
    ok = wait_status(status, lambda s: s["state"] == "ok", start=start)
    assert ok is not None and status_of(ok)["phase"].startswith("task phase, poses 51..")
    # Switched off: the whole path is fitted and the estimate lands elsewhere.
    (result,) = graph.set_parameters("/infer_node", {"task_phase_only": False})
    assert result.successful, result.reason
    response = graph.trigger("/infer_node/infer")
    assert response is not None and response.success and "whole path" in response.message
    whole = point_stamped_to_array(points.snapshot()[-1])[1]
    assert np.linalg.norm(whole - run.points[1]) > 0.1


def test_a_flagged_estimate_is_published_with_a_warning_or_refused(graph, node, io):
    """A 30 Hz arc under 1 cm of noise: the point's uncertainty exceeds 2 cm."""
    pub, points, status = io
    rng = np.random.default_rng(0)
    motion = door_arc(rng, "vertical", radius=(0.2, 0.2), opening_deg=(45, 45))
    rec = record(motion, rng, rate=30.0, noise=1e-2, rest_before=0.3, rest_after=0.3,
                 duplicates=0.0)
    assert rec.times.size != 100  # not the length of a gripper signal latched earlier
    (result,) = graph.set_parameters("/infer_node", {"parameterization": "arc_length"})
    assert result.successful, result.reason
    n_points = len(points.snapshot())
    start = len(status.snapshot())
    pub.publish(arrays_to_path(rec.positions, stamps_ns=stamps(rec.times), frame_id="base_link"))
    assert points.wait_count(n_points + 1), node.output()
    warn = wait_status(status, lambda s: s.get("flagged") is True, start=start)
    assert warn is not None, node.output()
    report = status_of(warn)
    assert report["level"] == "warn" and "FLAGGED" in report["message"]
    assert report["uncertainty"] > 0.02 and 5e-3 < report["noise_level"] < 2e-2
    assert report["scale"] > 0.005 and 10 < report["samples_kept"] <= rec.times.size
    # with max_uncertainty set, the same estimate is refused: ERROR, nothing published
    (result,) = graph.set_parameters("/infer_node", {"max_uncertainty": 0.02})
    assert result.successful, result.reason
    n_points = len(points.snapshot())
    start = len(status.snapshot())
    response = graph.trigger("/infer_node/infer")
    assert response is not None and not response.success
    assert "exceeds max_uncertainty" in response.message
    err = wait_status(status, lambda s: s["state"] == "error", start=start)
    assert err is not None and "refused, not published" in status_of(err)["message"]
    assert len(points.snapshot()) == n_points
    (result,) = graph.set_parameters("/infer_node", {"max_uncertainty": -1.0})
    assert not result.successful and "out of range" in result.reason
    results = graph.set_parameters(
        "/infer_node", {"max_uncertainty": 0.0, "parameterization": "time"}
    )
    assert all(r.successful for r in results) and node.alive()


def test_ctrl_c_shuts_down_cleanly(node, io):
    assert node.alive()
    assert node.stop() == 0
    assert "Traceback" not in node.output()
