"""colcon builds the ament_python package; executables land where `ros2 run` looks for them."""

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
VENV = Path(sys.prefix)
COLCON = VENV / "bin" / "colcon"
# Not package sources: the venv (it holds ament packages colcon would find), VCS and outputs.
SKIP = {
    ".venv",
    ".git",
    "build",
    "install",
    "log",
    "out",
    ".pytest_cache",
    ".ruff_cache",
    "__pycache__",
    ".ci",
    ".notes",
}


def setup_py_nodes() -> list[str]:
    """The NODES list of setup.py, read without running setup()."""
    tree = ast.parse((REPO / "setup.py").read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "NODES" for t in node.targets
        ):
            return list(ast.literal_eval(node.value))
    raise AssertionError("setup.py has no NODES list")


def user_shell(install: Path, command: str) -> subprocess.CompletedProcess:
    """Run ``command`` in bash the way a user would: AMENT_PREFIX_PATH with the venv, then
    ``source install/setup.bash`` (ros2-from-pypi.md), with the venv's python first on PATH."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("AMENT", "COLCON", "PYTHON"))}
    env["AMENT_PREFIX_PATH"] = str(VENV)
    env["PATH"] = f"{VENV / 'bin'}:{env.get('PATH', '/usr/bin:/bin')}"
    script = f"source {install / 'setup.bash'} && {command}"
    return subprocess.run(
        ["bash", "-c", script],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        cwd=install.parent,
    )  # not the source tree


@pytest.fixture(scope="module")
def install(tmp_path_factory) -> Path:
    if not COLCON.exists():
        pytest.skip(f"colcon is not installed in {VENV} (requirements-dev.txt)")
    root = tmp_path_factory.mktemp("colcon")
    src = root / "src" / "tref6_ros"
    shutil.copytree(
        REPO,
        src,
        ignore=lambda d, names: [n for n in names if n in SKIP or n.endswith(".egg-info")],
    )
    result = subprocess.run(
        [
            str(COLCON),
            "--log-base",
            str(root / "log"),
            "build",
            "--base-paths",
            str(root / "src"),
            "--build-base",
            str(root / "build"),
            "--install-base",
            str(root / "install"),
        ],
        cwd=root,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "1 package finished" in result.stdout
    return root / "install"


def test_every_node_executable_is_installed(install):
    lib = install / "tref6_ros" / "lib" / "tref6_ros"
    nodes = setup_py_nodes()
    assert "infer_node" in nodes
    for name in nodes:
        exe = lib / name
        assert exe.is_file(), f"{name} missing from {lib}: {sorted(os.listdir(lib))}"
        assert os.access(exe, os.X_OK)
        assert exe.read_text().startswith(f"#!{VENV}"), "the executable must use the venv's python"


def test_ament_index_marker_and_share_files(install):
    share = install / "tref6_ros" / "share"
    assert (share / "ament_index" / "resource_index" / "packages" / "tref6_ros").is_file()
    assert (share / "tref6_ros" / "package.xml").is_file()
    for name in ("infer_node.yaml", "replay_node.yaml", "record_node.yaml", "fastdds_profile.xml"):
        assert (share / "tref6_ros" / "config" / name).is_file(), name
    for name in setup_py_nodes():
        assert (share / "tref6_ros" / "config" / "schema" / f"{name}.yaml").is_file(), name
    # The shipped bags, found by name by `ros2 launch ... bag:=door_demo_fixed`.
    shipped = sorted(p.parent.name for p in (REPO / "bags").glob("*/metadata.yaml"))
    bags = share / "tref6_ros" / "bags"
    installed = sorted(p.parent.name for p in bags.glob("*/metadata.yaml"))
    assert installed == shipped and len(shipped) >= 2
    for name in shipped:
        for part in (REPO / "bags" / name).iterdir():
            assert (bags / name / part.name).is_file(), part


def test_installed_params_file_is_what_the_installed_node_prints(install):
    # setup.py generated the params file from the schema; the installed node reads the
    # installed schema (not the source tree's) to print the same file.
    config = install / "tref6_ros" / "share" / "tref6_ros" / "config"
    lib = install / "tref6_ros" / "lib" / "tref6_ros"
    for name in ("dmp_node", "frame_node"):
        result = user_shell(install, f"{lib / name} --print-params")
        assert result.returncode == 0, result.stdout + result.stderr
        assert result.stdout == (config / f"{name}.yaml").read_text()
        assert f"{name}:\n  ros__parameters:\n" in result.stdout


def test_infer_node_help_runs_from_the_install(install):
    # Find the executable as `ros2 run` does: package prefix from the ament index, then lib/<pkg>.
    find = user_shell(
        install,
        'python -c "from ament_index_python.packages import '
        "get_package_prefix; print(get_package_prefix('tref6_ros'))\"",
    )
    assert find.returncode == 0, find.stderr
    prefix = Path(find.stdout.strip())
    assert prefix == install / "tref6_ros"
    exe = prefix / "lib" / "tref6_ros" / "infer_node"
    result = user_shell(install, f"{exe} --help")
    assert result.returncode == 0, result.stdout + result.stderr
    assert "usage: infer_node" in result.stdout
    assert "parameterization" in result.stdout
    # The sourced install, not the source tree, provides the package.
    where = user_shell(
        install,
        "python -c 'import tref6_ros, msg_adapters; "
        "print(tref6_ros.__file__); print(msg_adapters.__file__)'",
    )
    assert where.returncode == 0, where.stderr
    for line in where.stdout.split():
        assert line.startswith(str(install)), line
