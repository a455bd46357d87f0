"""Build the test-only control_msgs stand-in into the venv (run by ``make``, once).

Steps (ros2-from-pypi.md, "Building an interface package"):

1. The ament/rosidl wheels' exported CMake files name the include directories of the machine
   that built them (``/opt/python/cp311-cp311/include/python3.11`` and that prefix's numpy
   include); rewrite them to this venv's Python and numpy includes, or rosidl's generate step
   fails with "includes non-existent path".
2. Copy ``test/interfaces/control_msgs`` to ``<venv>/control_msgs_build/src`` (the source tree
   holds a COLCON_IGNORE so that a user's workspace never picks the stand-in up) and build it
   with colcon, merged into the venv prefix itself: its libraries land in ``<venv>/lib`` (which
   the wheels' bootstrapper puts on LD_LIBRARY_PATH), its Python package in site-packages and
   its ament index entry in ``<venv>/share``, exactly where the wheels' std_msgs lives. No
   environment variable is needed afterwards.

Usage: ``python test/interfaces/build_control_msgs.py`` with the venv's python.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import sysconfig
import time
from pathlib import Path

import numpy

HERE = Path(__file__).resolve().parent
PACKAGE = HERE / "control_msgs"
BUILT_PREFIX = re.compile(r"/opt/python/cp3\d+-cp3\d+")


def fix_cmake_include_paths(prefix: Path) -> int:
    """Point the wheels' exported CMake include paths at this venv's; return files changed."""
    python_include = sysconfig.get_paths()["include"]
    numpy_include = numpy.get_include()
    changed = 0
    for path in sorted((prefix / "share").glob("*/cmake/*.cmake")):
        text = path.read_text()
        if "/opt/python/" not in text:
            continue
        new = re.sub(BUILT_PREFIX.pattern + r"/lib/python3\.\d+/site-packages/numpy/(_core|core)"
                     r"/include", numpy_include, text)
        new = re.sub(BUILT_PREFIX.pattern + r"/include/python3\.\d+", python_include, new)
        if new != text:
            path.write_text(new)
            changed += 1
    return changed


def build(prefix: Path) -> None:
    """colcon build of the stand-in, merged into ``prefix``."""
    work = prefix / "control_msgs_build"
    shutil.rmtree(work, ignore_errors=True)
    shutil.copytree(PACKAGE, work / "src" / "control_msgs")
    env = dict(os.environ, AMENT_PREFIX_PATH=str(prefix), CMAKE_PREFIX_PATH=str(prefix))
    env["PATH"] = f"{prefix / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    command = [str(prefix / "bin" / "colcon"), "--log-base", str(work / "log"), "build",
               "--merge-install", "--base-paths", str(work / "src"),
               "--build-base", str(work / "build"), "--install-base", str(prefix),
               "--cmake-args", f"-DPython3_EXECUTABLE={sys.executable}",
               "-DBUILD_TESTING=OFF", "--event-handlers", "console_cohesion-"]
    started = time.monotonic()
    result = subprocess.run(command, cwd=work, env=env, capture_output=True, text=True)
    if result.returncode != 0:
        sys.stderr.write(result.stdout[-20000:] + result.stderr[-5000:])
        raise SystemExit(f"control_msgs stand-in: colcon build failed ({result.returncode})")
    print(f"control_msgs stand-in built into {prefix} in {time.monotonic() - started:.0f} s")


def main() -> int:
    """Fix the CMake paths, then build."""
    prefix = Path(sys.prefix)
    print(f"control_msgs stand-in: {fix_cmake_include_paths(prefix)} CMake files fixed")
    build(prefix)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
