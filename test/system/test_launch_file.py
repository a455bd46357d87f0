"""launch/tref6.launch.py: compiles, names the package's executables, builds a sane description.

`launch` and `launch_ros` are not installed here, so the file cannot be run by ros2 launch.
Beyond compiling it, the tests execute generate_launch_description() against recording
stand-ins of the Jazzy launch API: each stand-in module exposes only the names that exist in
Jazzy's launch / launch_ros (a misspelt or non-Jazzy import fails), and records the arguments
every action is built with, so the nodes, parameters and conditions can be checked. The share
directory is a temporary one holding the params files setup.py generates (all but one, whose
absence must be announced).
"""

import ast
import importlib.util
import os
import py_compile
import sys
import types

import pytest
from ros_helpers import REPO

from tref6_ros.parameters import write_params_files

LAUNCH_FILE = REPO / "launch" / "tref6.launch.py"
PIPELINE = {"record_node", "infer_node", "ground_node", "frame_node", "dmp_node"}
OPTIONAL = {"replay_node", "arm_sim_node"}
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
    """A share directory with the generated params file of every node but UNINSTALLED."""
    write_params_files(sorted((PIPELINE | OPTIONAL) - {UNINSTALLED}), tmp_path / "config")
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
    Recorded.created = []
    spec = importlib.util.spec_from_file_location("tref6_launch_under_test", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    ld = module.generate_launch_description()
    assert isinstance(ld, classes["LaunchDescription"])
    return ld.args[0], Recorded.created


def of_type(entities, name):
    return [e for e in entities if type(e).__name__ == name]


def test_launch_file_compiles(tmp_path):
    py_compile.compile(str(LAUNCH_FILE), cfile=str(tmp_path / "launch.pyc"), doraise=True)


def test_launch_file_names_the_issue_executables():
    assert set(module_constant(LAUNCH_FILE, "PIPELINE_NODES")) == PIPELINE
    assert set(module_constant(LAUNCH_FILE, "OPTIONAL_NODES")) == OPTIONAL
    assert module_constant(LAUNCH_FILE, "PACKAGE") == "tref6_ros"


@pytest.mark.parametrize("name", sorted(PIPELINE | OPTIONAL))
def test_every_launched_executable_is_installed_by_setup_py(name):
    if not node_module(name).is_file():
        pytest.skip(f"tref6_ros/nodes/{name}.py is not written yet")
    assert name in setup_py_nodes(), f"setup.py NODES lacks {name}: ros2 launch would fail"
    tree = ast.parse(node_module(name).read_text())
    assert any(isinstance(n, ast.FunctionDef) and n.name == "main" for n in tree.body)
    schema = REPO / "config" / "schema" / f"{name}.yaml"
    assert schema.is_file(), f"config/schema/{name}.yaml is missing"


def test_description_starts_each_executable_once_with_its_config(description, share_dir):
    entities, _ = description
    nodes = of_type(entities, "Node")
    executables = [n.kwargs["executable"] for n in nodes]
    assert sorted(executables) == sorted(PIPELINE | OPTIONAL)
    for node in nodes:
        name = node.kwargs["executable"]
        assert node.kwargs["package"] == "tref6_ros" and node.kwargs["name"] == name
        params = node.kwargs["parameters"]
        config = os.path.join(str(share_dir), "config", f"{name}.yaml")
        if name != UNINSTALLED:
            assert params[0] == config
        else:
            assert not any(isinstance(p, str) for p in params)
        assert isinstance(params[-1], dict) and "use_sim_time" in params[-1]


def test_missing_configs_are_announced(description):
    entities, _ = description
    announced = " ".join(e.kwargs["msg"] for e in of_type(entities, "LogInfo"))
    for name in PIPELINE | OPTIONAL:
        assert (f"config/{name}.yaml" in announced) == (name == UNINSTALLED)


def test_optional_nodes_are_conditional_and_arguments_are_declared(description):
    entities, created = description
    nodes = {n.kwargs["executable"]: n for n in of_type(entities, "Node")}
    for name in PIPELINE:
        assert nodes[name].kwargs.get("condition") is None
    replay = nodes["replay_node"].kwargs["condition"]
    assert type(replay).__name__ == "IfCondition"
    (not_equals,) = replay.args
    assert type(not_equals).__name__ == "NotEqualsSubstitution"
    bag, empty = not_equals.args
    assert type(bag).__name__ == "LaunchConfiguration" and bag.args == ("bag",) and empty == ""
    assert nodes["replay_node"].kwargs["parameters"][-1]["bag_path"].args[0] is bag
    arm = nodes["arm_sim_node"].kwargs["condition"]
    assert type(arm).__name__ == "IfCondition" and arm.args[0].args == ("sim_arm",)
    declared = {d.args[0]: d.kwargs for d in of_type(entities, "DeclareLaunchArgument")}
    assert declared["bag"]["default_value"] == ""
    assert declared["sim_arm"]["default_value"] == "false"
    used = {c.args[0] for c in created if type(c).__name__ == "LaunchConfiguration"}
    assert used <= set(declared), f"undeclared launch arguments {used - set(declared)}"
    from tref6_ros.robot import NAMED_POSES

    assert set(declared["arm_pose"]["choices"]) == set(NAMED_POSES)
