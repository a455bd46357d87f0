"""Which OpenGL MuJoCo renders with, chosen before MuJoCo is first imported.

MuJoCo reads ``MUJOCO_GL`` once, when it is imported: a process that imports it before
choosing cannot render offscreen later. This module is light (no MuJoCo, no open3d) so that
test set-up and entry points can choose first.
"""

from __future__ import annotations

import glob
import os

__all__ = ["gl_backend"]


def gl_backend() -> str:
    """Set and return ``MUJOCO_GL``: kept if set, else glfw with a display, egl with a GPU
    render node, osmesa (CPU) otherwise.
    """
    if not os.environ.get("MUJOCO_GL"):
        if os.environ.get("DISPLAY"):
            os.environ["MUJOCO_GL"] = "glfw"
        elif glob.glob("/dev/dri/renderD*") or os.path.exists("/dev/nvidia0"):
            os.environ["MUJOCO_GL"] = "egl"
        else:
            os.environ["MUJOCO_GL"] = "osmesa"
    return os.environ["MUJOCO_GL"]
