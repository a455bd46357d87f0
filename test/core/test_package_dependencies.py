"""package.xml declares what the package imports, with keys rosdep can install.

Every import of tref6_ros/, msg_adapters/ and launch/ (an AST scan, imports inside functions
too) is mapped to its rosdep key; a required import must be declared in package.xml, a
declared key must be imported (or be listed below with the reason it is not), and every key
must be one that exists. The keys were looked up in ros/rosdistro (commit 8468e88c):
rosdep/python.yaml, rosdep/base.yaml and the packages of jazzy/distribution.yaml. A Python
dependency without a key is a pip requirement in requirements*.txt, never a made-up key.
"""

import ast
import functools
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SOURCES = ("tref6_ros", "msg_adapters", "launch")
OWN = {"tref6_ros", "msg_adapters"}

IMPORT_KEYS = {
    # rosdep/python.yaml
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "cv2": "python3-opencv",
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "PIL": "python3-pil",  # Pillow: the physical demo's GIF (sim.physics.playback)
    "tqdm": "python3-tqdm",
    "numba": "python3-numba",
    "open3d": "python3-open3d-pip",
    "rosbags": "python3-rosbags-pip",
    "openai": "python3-openai-pip",
    # ROS 2 Jazzy packages (jazzy/distribution.yaml)
    "pinocchio": "pinocchio",
    "coal": "coal",  # the collision library pinocchio ships with (coal-library/coal, in Jazzy)
    "rclpy": "rclpy",
    "rcl_interfaces": "rcl_interfaces",
    "rosgraph_msgs": "rosgraph_msgs",
    "std_msgs": "std_msgs",
    "std_srvs": "std_srvs",
    "geometry_msgs": "geometry_msgs",
    "sensor_msgs": "sensor_msgs",
    "nav_msgs": "nav_msgs",
    "trajectory_msgs": "trajectory_msgs",
    "visualization_msgs": "visualization_msgs",
    "diagnostic_msgs": "diagnostic_msgs",
    "control_msgs": "control_msgs",  # ros-controls/control_msgs, released into Jazzy
    "tf2_ros": "tf2_ros_py",  # the Python module tf2_ros is the package tf2_ros_py
    "launch": "launch",
    "launch_ros": "launch_ros",
    "ament_index_python": "ament_index_python",
}
"""Top-level module -> its rosdep key."""
KEYS_WITHOUT_IMPORT = {
    "ament_python": "the build type",
    "libusb-1.0": "open3d's import loads libusb-1.0.so.0 (rosdep/base.yaml)",
    "python3-pytest": "the tests (test_depend)",
    "ament_copyright": "the tests (test_depend, ament_lint)",
}
"""Keys declared for something else than an import of the scanned sources."""
PIP_ONLY = {
    "torch": "requirements-grounded-sam.txt",
    "transformers": "requirements-grounded-sam.txt",
    "movement_primitives": "requirements-dev.txt",
    "mujoco": "requirements.txt",
}
"""Imports without a rosdep key, only inside the functions of optional features (the
Grounded-SAM backend, a benchmark's comparison): the requirements file that names them."""
PIP_REQUIRED = {
    "mcap": "requirements.txt",
}
"""Required imports without a rosdep key (mcap checks the chunk CRCs of every bag read,
tref6_ros.bag_chunks): a pip requirement of requirements.txt, which the README's ROS section
installs beside rosdep's keys."""
VERIFIED_KEYS = set(IMPORT_KEYS.values()) | set(KEYS_WITHOUT_IMPORT)


def declared() -> dict[str, set[str]]:
    """package.xml's keys per dependency tag."""
    root = ET.parse(REPO / "package.xml").getroot()
    tags: dict[str, set[str]] = {}
    for element in root:
        if element.tag.endswith("depend"):
            tags.setdefault(element.tag, set()).add(element.text.strip())
    return tags


def _optional(node: ast.AST, parents: dict[ast.AST, ast.AST]) -> bool:
    """True when ``node`` sits in a ``try`` whose handler catches ImportError."""
    while node in parents:
        node = parents[node]
        if isinstance(node, ast.Try):
            for handler in node.handlers:
                names = ast.unparse(handler.type) if handler.type is not None else ""
                if "ImportError" in names or "ModuleNotFoundError" in names:
                    return True
    return False


def _in_function(node: ast.AST, parents: dict[ast.AST, ast.AST]) -> bool:
    while node in parents:
        node = parents[node]
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            return True
    return False


@functools.cache
def imports(at_module_level: bool = False) -> dict[str, bool]:
    """Third-party top-level module -> whether every import of it is optional.

    Optional: inside a ``try`` that catches ImportError. With ``at_module_level``, only the
    imports outside functions (those that run when the module is imported).
    """
    found: dict[str, bool] = {}
    for folder in SOURCES:
        for path in sorted((REPO / folder).rglob("*.py")):
            tree = ast.parse(path.read_text(), filename=str(path))
            parents = {child: node for node in ast.walk(tree)
                       for child in ast.iter_child_nodes(node)}
            for node in ast.walk(tree):
                if isinstance(node, ast.Import):
                    names = [alias.name for alias in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    names = [node.module]
                else:
                    continue
                if at_module_level and _in_function(node, parents):
                    continue
                for name in names:
                    top = name.partition(".")[0]
                    if top in OWN or top in sys.stdlib_module_names or top == "__future__":
                        continue
                    found[top] = found.get(top, True) and _optional(node, parents)
    return found


def test_every_import_has_a_known_key_or_a_pip_requirement():
    unknown = sorted(set(imports()) - set(IMPORT_KEYS) - set(PIP_ONLY) - set(PIP_REQUIRED))
    assert unknown == [], f"imports without a rosdep key or pip requirement: {unknown}"
    for module, requirements in (PIP_ONLY | PIP_REQUIRED).items():
        names = (REPO / requirements).read_text().lower().replace("-", "_")
        assert module.lower() in names, f"{module} is not in {requirements}"


def test_every_required_import_is_declared():
    exec_keys = declared().get("exec_depend", set()) | declared().get("depend", set())
    missing = sorted(f"{module} ({IMPORT_KEYS[module]})" for module, optional in imports().items()
                     if not optional and module in IMPORT_KEYS
                     and IMPORT_KEYS[module] not in exec_keys)
    assert missing == [], f"imported but not in package.xml: {missing}"
    eager = sorted(m for m, optional in imports(at_module_level=True).items()
                   if not optional and m in PIP_ONLY)
    assert eager == [], f"imported when a module loads, but no rosdep key: {eager}"


def test_every_declared_key_is_imported_or_explained():
    used = {IMPORT_KEYS[m] for m in imports() if m in IMPORT_KEYS}
    tags = declared()
    unused = sorted(k for keys in tags.values() for k in keys
                    if k not in used and k not in KEYS_WITHOUT_IMPORT)
    assert unused == [], f"declared in package.xml but never imported: {unused}"


def test_every_declared_key_exists_in_rosdep():
    keys = {k for keys in declared().values() for k in keys}
    assert sorted(keys - VERIFIED_KEYS) == [], "keys not looked up in ros/rosdistro"
    assert "python3-mcap-pip" not in keys and "rosidl_runtime_py" not in keys


def test_entries_without_an_import_are_still_needed():
    imported = imports()
    for key in KEYS_WITHOUT_IMPORT:
        module = next((m for m, k in IMPORT_KEYS.items() if k == key), None)
        assert module is None or module not in imported, (
            f"{key} is imported now: drop it from KEYS_WITHOUT_IMPORT")
    assert "numba" in imported and not imported["numba"]  # required: infer_node needs it
    assert imported.get("tf2_ros") is True  # optional: frame_node degrades without it
