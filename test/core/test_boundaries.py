"""The core runs without ROS: every module outside the ROS shell imports with ROS blocked.

The ROS shell is the node modules (``tref6_ros.nodes``), the whole-system runner
(``tref6_ros.system``) and the graph benchmarks; ``msg_adapters`` is the bridge. Every other
module of ``tref6_ros`` is imported in a fresh interpreter in which ``rclpy``, every
``*_msgs`` package and the other ROS client packages cannot be imported, and no import
statement in its source (also one inside a function) names them.
"""

import ast
import json
import pkgutil
import subprocess
import sys
from pathlib import Path

import tref6_ros

REPO = Path(__file__).resolve().parents[2]
SHELL = ("tref6_ros.nodes", "tref6_ros.system", "tref6_ros.benchmarks.replay",
         "tref6_ros.benchmarks.system")
ROS_TOP = ("rclpy", "rcl_interfaces", "std_srvs", "builtin_interfaces", "rosidl_runtime_py",
           "rosidl_parser", "tf2_ros", "launch", "launch_ros", "ament_index_python")

BLOCKER = """
import importlib.abc, importlib.util, json, sys, traceback
ROS_TOP = set(json.loads(sys.argv[1]))
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        top = name.partition('.')[0]
        if top in ROS_TOP or top.endswith('_msgs'):
            raise ImportError(f'ROS package {name!r} imported')
        return None
sys.meta_path.insert(0, Block())
failures = {}
for module in json.loads(sys.argv[2]):
    try:
        importlib.import_module(module)
    except Exception as exc:
        failures[module] = f'{type(exc).__name__}: {exc}'
print(json.dumps(failures))
"""


def core_modules() -> list[str]:
    """Every module of tref6_ros outside the ROS shell."""
    names = [m.name for m in pkgutil.walk_packages(tref6_ros.__path__, "tref6_ros.")]
    return sorted(n for n in names + ["tref6_ros"]
                  if not any(n == s or n.startswith(s + ".") for s in SHELL))


def _ros_names(tree: ast.AST) -> list[str]:
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.append(node.module)
    return [n for n in found
            if n.partition(".")[0] in ROS_TOP or n.partition(".")[0].endswith("_msgs")]


def test_the_shell_list_names_real_modules():
    names = {m.name for m in pkgutil.walk_packages(tref6_ros.__path__, "tref6_ros.")}
    for shell in SHELL:
        assert shell in names, f"{shell} is not a module any more: update SHELL"
    assert len(core_modules()) > 50


def test_core_modules_import_with_ros_blocked():
    modules = core_modules()
    result = subprocess.run(
        [sys.executable, "-c", BLOCKER, json.dumps(ROS_TOP), json.dumps(modules)],
        capture_output=True, text=True, cwd=str(REPO), timeout=600, check=True,
    )
    failures = json.loads(result.stdout.strip().splitlines()[-1])
    assert failures == {}, failures


def test_core_sources_name_no_ros_package():
    offenders = {}
    for name in core_modules():
        module_path = _source(name)
        if module_path is None:
            continue
        names = _ros_names(ast.parse(module_path.read_text(encoding="utf-8")))
        if names:
            offenders[name] = names
    assert offenders == {}, offenders


def test_the_blocker_catches_a_ros_import(tmp_path):
    """The check above can fail: a module that imports rclpy is refused."""
    (tmp_path / "leaky.py").write_text("import std_msgs.msg\n")
    result = subprocess.run(
        [sys.executable, "-c", BLOCKER, json.dumps(ROS_TOP), json.dumps(["leaky"])],
        capture_output=True, text=True, cwd=str(tmp_path), timeout=120, check=True,
        env={"PYTHONPATH": str(tmp_path), "PATH": "/usr/bin:/bin"},
    )
    failures = json.loads(result.stdout.strip().splitlines()[-1])
    assert "ROS package 'std_msgs'" in failures["leaky"]
    assert _ros_names(ast.parse("def f():\n    from rclpy.node import Node\n")) == ["rclpy.node"]


def _source(name: str) -> Path | None:
    base = Path(tref6_ros.__file__).parent
    parts = name.split(".")[1:]
    for candidate in (base.joinpath(*parts).with_suffix(".py"),
                      base.joinpath(*parts, "__init__.py")):
        if candidate.is_file():
            return candidate
    return None
