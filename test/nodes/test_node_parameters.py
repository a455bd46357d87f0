"""Each node's parameters come from its schema: declarations, refusals, updates, params file.

The nodes are built in this process (rclpy, no executor, no other process): what they declare
is compared with the schema file as YAML reads it, not with the loader's own parse, so a
loader that dropped a range or a description would fail here.
"""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest
import rclpy
import yaml
from rcl_interfaces.msg import ParameterType
from rclpy.exceptions import InvalidParameterValueException
from rclpy.parameter import Parameter, parameter_dict_from_yaml_file
from ros_helpers import REPO

from tref6_ros.parameters import defaults

NODES = {
    "infer_node": "InferNode",
    "ground_node": "GroundNode",
    "dmp_node": "DmpNode",
    "frame_node": "FrameNode",
    "record_node": "RecordNode",
    "replay_node": "ReplayNode",
    "arm_sim_node": "ArmSimNode",
    "mujoco_sim_node": "MujocoSimNode",
}
ROS_OWN = {"use_sim_time", "start_type_description_service"}
"""Parameters rclpy declares on every node."""
TYPES = {
    "bool": ParameterType.PARAMETER_BOOL,
    "int": ParameterType.PARAMETER_INTEGER,
    "double": ParameterType.PARAMETER_DOUBLE,
    "string": ParameterType.PARAMETER_STRING,
    "string_array": ParameterType.PARAMETER_STRING_ARRAY,
    "double_array": ParameterType.PARAMETER_DOUBLE_ARRAY,
}


@pytest.fixture(scope="module")
def ros():
    started = not rclpy.ok()
    if started:
        rclpy.init()
    yield
    if started:
        rclpy.try_shutdown()


def build(name: str, **options):
    cls = getattr(importlib.import_module(f"tref6_ros.nodes.{name}"), NODES[name])
    return cls(**options)


@pytest.fixture
def live(ros, request):
    """The node named by the test's parameter, destroyed afterwards."""
    node = build(request.param)
    yield node
    node.destroy_node()


def raw_schema(name: str) -> dict:
    return yaml.safe_load((REPO / "config" / "schema" / f"{name}.yaml").read_text())[name]


@pytest.mark.parametrize("live", sorted(NODES), indirect=True)
def test_declared_parameters_are_the_schema(live):
    name = live.get_name()
    schema = raw_schema(name)
    declared = set(live.list_parameters([], 0).names) - ROS_OWN
    assert declared == set(schema)
    names = list(schema)
    for desc, pname in zip(live.describe_parameters(names), names, strict=True):
        entry = schema[pname]
        validation = entry.get("validation") or {}
        assert desc.type == TYPES[entry["type"]], pname
        assert desc.description == entry["description"], pname
        assert desc.read_only == bool(entry.get("read_only", False)), pname
        choices = validation.get("one_of<>", [[]])[0]
        assert desc.additional_constraints == (f"one of {', '.join(choices)}" if choices else "")
        ranges = [(r.from_value, r.to_value) for r in
                  [*desc.integer_range, *desc.floating_point_range]]
        assert ranges == ([tuple(validation["bounds<>"])] if "bounds<>" in validation else [])
        for value in (live.get_parameter(pname).value, live.params[pname]):
            as_list = entry["type"].endswith("_array")
            assert (list(value) if as_list else value) == entry["default_value"], pname


@pytest.mark.parametrize(
    ("live", "pname", "value", "reason"),
    [
        ("infer_node", "method", "nope", "method='nope' refused: must be one of paper, "
         "random_init, triangulation, cosine, quadratic, tref6"),
        ("record_node", "bag_prefix", "a/b",
         "bag_prefix='a/b' refused: must be a non-empty name without '/'"),
        ("arm_sim_node", "acceptance", "some", "acceptance='some' refused: must be one of all, "
         "controller"),
        ("ground_node", "segmenter", "sam", "segmenter='sam' refused: must be one of offline, "
         "grounded_sam"),
    ],
    indirect=["live"],
)
def test_a_bad_value_is_refused_with_its_reason(live, pname, value, reason):
    before = live.params[pname]
    (result,) = live.set_parameters([Parameter(pname, value=value)])
    assert not result.successful
    assert result.reason == reason
    assert live.get_parameter(pname).value == before and live.params[pname] == before


@pytest.mark.parametrize("live", ["frame_node"], indirect=True)
def test_an_out_of_range_value_is_refused_by_the_declared_range(live):
    (result,) = live.set_parameters([Parameter("axis_length", value=20.0)])
    assert not result.successful and "axis_length" in result.reason
    assert live.params["axis_length"] == 0.1


@pytest.mark.parametrize(
    ("name", "pname", "value", "reason"),
    [
        ("dmp_node", "trajectory_topic", "joint_trajectory",
         "trajectory_topic='joint_trajectory' refused: must be an absolute topic name"),
        ("dmp_node", "base_frame", "/base_link",
         "base_frame='/base_link' refused: must be a tf frame name"),
        ("ground_node", "snapshot_prefix", "/",
         "snapshot_prefix='/' refused: must be an absolute topic name"),
    ],
)
def test_a_bad_start_up_value_stops_the_node_with_its_reason(ros, name, pname, value, reason):
    with pytest.raises(InvalidParameterValueException, match=reason.replace("'", ".")):
        build(name, parameter_overrides=[Parameter(pname, value=value)])


@pytest.mark.parametrize("live", ["arm_sim_node"], indirect=True)
def test_a_change_reaches_the_parameter_dict_and_the_node_hook(live):
    results = live.set_parameters([Parameter("acceptance", value="controller"),
                                   Parameter("gripper_position", value=0.4)])
    assert all(r.successful for r in results)
    assert live.params["acceptance"] == "controller" and live.params["gripper_position"] == 0.4
    assert live._arm.acceptance == "controller"  # arm_sim_node's own reaction


@pytest.mark.parametrize("name", sorted(NODES))
def test_print_params_is_a_params_file_of_the_schema_defaults(name, tmp_path):
    printed = subprocess.run(
        [sys.executable, "-m", f"tref6_ros.nodes.{name}", "--print-params"],
        capture_output=True, text=True, timeout=120, cwd=REPO,
    )
    assert printed.returncode == 0, printed.stderr
    path = tmp_path / f"{name}.yaml"
    path.write_text(printed.stdout)
    schema = raw_schema(name)
    assert yaml.safe_load(printed.stdout) == {
        name: {"ros__parameters": {k: v["default_value"] for k, v in schema.items()}}
    }
    # rcl's own reading of the file gives every parameter its declared type.
    values = parameter_dict_from_yaml_file(str(path))
    assert {k: v.value.type for k, v in values.items()} == {k: TYPES[v["type"]] for k, v in
                                                     schema.items()}


def test_a_node_started_from_an_edited_params_file_uses_its_values(ros, tmp_path):
    text = subprocess.run(
        [sys.executable, "-m", "tref6_ros.nodes.dmp_node", "--print-params"],
        capture_output=True, text=True, timeout=120, cwd=REPO, check=True,
    ).stdout
    path = tmp_path / "dmp_node.yaml"
    path.write_text(text.replace("    dt: 0.01\n", "    dt: 0.02\n")
                    .replace("goal_scaling: anchored", "goal_scaling: paper"))
    context = rclpy.Context()
    rclpy.init(context=context, args=["--ros-args", "--params-file", str(path)])
    try:
        node = build("dmp_node", context=context)
        assert node.params["dt"] == 0.02 and node.params["goal_scaling"] == "paper"
        assert node.params["max_duration"] == defaults("dmp_node")["max_duration"] == 120.0
        node.destroy_node()
    finally:
        context.try_shutdown()
