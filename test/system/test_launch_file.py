"""launch/tref6.launch.py: compiles, declares the modes' arguments, starts what plan_launch says.

`launch` and `launch_ros` are not installed here, so the file cannot be run by ros2 launch.
Beyond compiling it, the tests execute generate_launch_description() and its OpaqueFunction
against recording stand-ins of the Jazzy launch API: each stand-in module exposes only the
names that exist in Jazzy's launch / launch_ros (a misspelt or non-Jazzy import fails), and
records the arguments every action is built with, so the nodes and their parameters can be
compared with tref6_ros.launch_modes.plan_launch (tested itself in test/core). The share
directory is a temporary one holding the params files setup.py generates (all but one, whose
absence must be announced) and one bag, found there by name.
"""

import ast
import importlib.util
import os
import py_compile
import shutil
import sys
import types
from types import SimpleNamespace

import pytest
from ros_helpers import REPO

from tref6_ros.launch_modes import ARGUMENTS, PIPELINE_NODES, LaunchRefused, plan_launch
from tref6_ros.parameters import write_params_files

LAUNCH_FILE = REPO / "launch" / "tref6.launch.py"
PIPELINE = {"record_node", "infer_node", "ground_node", "frame_node", "dmp_node"}
OPTIONAL = {"replay_node", "arm_sim_node", "mujoco_sim_node"}
SHARED_BAG = "demo_in_share"
"""A demonstration bag only the stand-in share directory holds (bags/<SHARED_BAG>)."""
UNINSTALLED = "frame_node"
"""The node whose params file the stand-in share directory lacks."""
# Public names of the Jazzy packages (launch 3.4, launch_ros 0.26) the file may import.
JAZZY_API = {
    "launch": ["LaunchDescription", "LaunchContext", "Substitution", "Action"],
    "launch.actions": [
        "DeclareLaunchArgument",
        "LogInfo",
        "GroupAction",
        "ExecuteProcess",
        "IncludeLaunchDescription",
        "OpaqueFunction",
        "SetEnvironmentVariable",
        "SetLaunchConfiguration",
        "TimerAction",
    ],
    "launch.conditions": ["IfCondition", "UnlessCondition"],
    "launch.substitutions": [
        "LaunchConfiguration",
        "EqualsSubstitution",
        "NotEqualsSubstitution",
        "PathJoinSubstitution",
        "PythonExpression",
        "TextSubstitution",
        "EnvironmentVariable",
    ],
    "launch_ros": ["actions", "parameter_descriptions", "substitutions"],
    "launch_ros.actions": ["Node", "PushRosNamespace", "SetParameter", "SetRemap"],
    "launch_ros.parameter_descriptions": ["ParameterValue", "ParameterFile"],
    "launch_ros.substitutions": ["FindPackageShare"],
}


class Recorded:
    """A stand-in launch entity that records how it was built."""

    created: list["Recorded"] = []

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs
        Recorded.created.append(self)

    def __repr__(self):
        return f"{type(self).__name__}{self.args}{self.kwargs}"


def module_constant(path, name):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == name for t in node.targets
        ):
            return ast.literal_eval(node.value)
    raise AssertionError(f"{path.name} has no module-level {name}")


def setup_py_nodes() -> set[str]:
    return set(module_constant(REPO / "setup.py", "NODES"))


def node_module(name):
    return REPO / "tref6_ros" / "nodes" / f"{name}.py"


@pytest.fixture
def share_dir(tmp_path):
    """A share directory: the params file of every node but UNINSTALLED, and one bag."""
    write_params_files(sorted((PIPELINE | OPTIONAL) - {UNINSTALLED}), tmp_path / "config")
    shutil.copytree(REPO / "bags" / "door_demo_fixed", tmp_path / "bags" / SHARED_BAG)
    shutil.copy(REPO / "config" / "fastdds_profile.xml", tmp_path / "config")
    return tmp_path


@pytest.fixture
def description(monkeypatch, share_dir):
    """generate_launch_description() run against the recording stand-ins."""
    classes = {}
    for module_name, names in JAZZY_API.items():
        module = types.ModuleType(module_name)
        module.__path__ = []  # a package, so submodules import
        for name in names:
            if module_name == "launch_ros":
                continue
            classes[name] = type(name, (Recorded,), {})
            setattr(module, name, classes[name])
        monkeypatch.setitem(sys.modules, module_name, module)
    for module_name in JAZZY_API:
        parent, _, child = module_name.rpartition(".")
        if parent:
            setattr(sys.modules[parent], child, sys.modules[module_name])
    import ament_index_python.packages as ament

    def share(package):
        assert package == "tref6_ros"
        return str(share_dir)

    monkeypatch.setattr(ament, "get_package_share_directory", share)
    monkeypatch.delenv("FASTRTPS_DEFAULT_PROFILES_FILE", raising=False)
    Recorded.created = []
    spec = importlib.util.spec_from_file_location("tref6_launch_under_test", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    ld = module.generate_launch_description()
    assert isinstance(ld, classes["LaunchDescription"])
    return ld.args[0], Recorded.created


def run_opaque(description, **arguments):
    """The actions the launch's OpaqueFunction returns for ``arguments`` (as ros2 launch does)."""
    entities, _ = description
    (opaque,) = of_type(entities, "OpaqueFunction")
    Recorded.created = []
    context = SimpleNamespace(launch_configurations={k: str(v) for k, v in arguments.items()})
    return opaque.kwargs["function"](context)


def of_type(entities, name):
    return [e for e in entities if type(e).__name__ == name]


def test_launch_file_compiles(tmp_path):
    py_compile.compile(str(LAUNCH_FILE), cfile=str(tmp_path / "launch.pyc"), doraise=True)


def test_launch_file_names_the_package_and_the_pipeline():
    assert module_constant(LAUNCH_FILE, "PACKAGE") == "tref6_ros"
    assert set(PIPELINE_NODES) == PIPELINE


@pytest.mark.parametrize("name", sorted(PIPELINE | OPTIONAL))
def test_every_launched_executable_is_installed_by_setup_py(name):
    if not node_module(name).is_file():
        pytest.skip(f"tref6_ros/nodes/{name}.py is not written yet")
    assert name in setup_py_nodes(), f"setup.py NODES lacks {name}: ros2 launch would fail"
    tree = ast.parse(node_module(name).read_text())
    assert any(isinstance(n, ast.FunctionDef) and n.name == "main" for n in tree.body)
    schema = REPO / "config" / "schema" / f"{name}.yaml"
    assert schema.is_file(), f"config/schema/{name}.yaml is missing"


def test_arguments_are_declared_with_their_defaults_and_nothing_else_starts(description):
    entities, _ = description
    declared = {d.args[0]: d.kwargs for d in of_type(entities, "DeclareLaunchArgument")}
    assert set(declared) == set(ARGUMENTS)
    for name, (default, text) in ARGUMENTS.items():
        assert declared[name]["default_value"] == default
        assert declared[name]["description"] == text
    assert declared["mode"]["default_value"] == "live"
    assert not of_type(entities, "Node"), "nodes start only from the OpaqueFunction"


MODES = {
    "demo": {"mode": "demo", "bag": SHARED_BAG},
    "scene": {"mode": "scene", "bag": "door_hinge_right-left_angled_fixed"},
    "scene_mujoco": {"mode": "scene", "bag": "door_hinge_right-left_angled_fixed",
                     "world": "mujoco"},
    "live": {"mode": "live"},
}


@pytest.mark.parametrize("mode", sorted(MODES))
def test_each_mode_starts_the_planned_nodes_with_config_then_overrides(description, share_dir,
                                                                        mode):
    from tref6_ros.launch_modes import bag_dirs_for

    actions = run_opaque(description, **MODES[mode])
    plan = plan_launch({**{k: d for k, (d, _) in ARGUMENTS.items()}, **MODES[mode]},
                       bag_dirs_for(share_dir))
    nodes = of_type(actions, "Node")
    assert [n.kwargs["name"] for n in nodes] == [s.name for s in plan.nodes]
    for node, spec in zip(nodes, plan.nodes, strict=True):
        assert node.kwargs["package"] == "tref6_ros"
        assert node.kwargs["executable"] == spec.executable
        params = node.kwargs["parameters"]
        assert params[-1] == spec.parameters
        config = os.path.join(str(share_dir), "config", f"{spec.executable}.yaml")
        assert params[:-1] == ([] if spec.executable == UNINSTALLED else [config])
        assert node.kwargs["remappings"] == list(spec.remappings)
        assert spec.executable in setup_py_nodes()
    notes = " ".join(a.kwargs["msg"] for a in of_type(actions, "LogInfo"))
    assert all(note in notes for note in plan.notes)
    started = {n.kwargs["executable"] for n in nodes}
    assert (f"config/{UNINSTALLED}.yaml" in notes) == (UNINSTALLED in started)


def test_the_nodes_get_the_package_fast_dds_profile_unless_one_is_set(description, share_dir,
                                                                     monkeypatch):
    actions = run_opaque(description, **MODES["scene"])
    (profile,) = of_type(actions, "SetEnvironmentVariable")
    assert profile.args == ("FASTRTPS_DEFAULT_PROFILES_FILE",
                            str(share_dir / "config" / "fastdds_profile.xml"))
    first_node = actions.index(of_type(actions, "Node")[0])
    assert actions.index(profile) < first_node
    monkeypatch.setenv("FASTRTPS_DEFAULT_PROFILES_FILE", "/my/profile.xml")
    assert not of_type(run_opaque(description, **MODES["scene"]), "SetEnvironmentVariable")


def test_demo_mode_plays_the_bag_found_in_the_share_directory(description, share_dir):
    actions = run_opaque(description, **MODES["demo"])
    (replay,) = [n for n in of_type(actions, "Node") if n.kwargs["name"] == "replay_node"]
    assert replay.kwargs["parameters"][-1]["bag_path"] == str(share_dir / "bags" / SHARED_BAG)
    names = {n.kwargs["name"] for n in of_type(actions, "Node")}
    assert names == PIPELINE | {"replay_node"}


@pytest.mark.parametrize(("arguments", "reason"), [
    ({"mode": "demo", "bag": SHARED_BAG, "sim_arm": "true"}, "two publishers"),
    ({"mode": "demo", "bag": "door_demo"}, "unknown bag"),
    ({"mode": "live", "bag": SHARED_BAG}, "real driver"),
    ({"mode": "scene", "bag": SHARED_BAG, "bgas": "x"}, "unknown launch argument"),
])
def test_refused_arguments_start_no_node(description, arguments, reason):
    with pytest.raises(LaunchRefused, match=reason):
        run_opaque(description, **arguments)
    assert not [c for c in Recorded.created if type(c).__name__ == "Node"]
