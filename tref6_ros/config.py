"""Where the package's configuration files live, and reading them.

One lookup for every module: ``$TREF6_CONFIG_DIR`` first (a user's own copy), then the source
checkout (also an editable install), then a colcon install's ``<prefix>/share/tref6_ros/config``
and the interpreter prefix's share folder (``setup.py`` data_files put them there).
"""

from __future__ import annotations

import copy
import functools
import os
import sys
from pathlib import Path

import yaml

PACKAGE = "tref6_ros"


def config_dirs() -> list[Path]:
    """Candidate configuration directories, most specific first."""
    here = Path(__file__).resolve().parents
    user = os.environ.get("TREF6_CONFIG_DIR")
    candidates = [Path(user)] if user else []
    candidates.append(here[1] / "config")
    if len(here) > 4:  # <prefix>/lib/pythonX.Y/site-packages/tref6_ros/config.py
        candidates.append(here[4] / "share" / PACKAGE / "config")
    candidates.append(Path(sys.prefix) / "share" / PACKAGE / "config")
    return candidates


def config_file(name: str) -> Path:
    """Path of ``config/<name>`` from the first candidate directory that holds it.

    Raises
    ------
    FileNotFoundError
        When no candidate directory holds the file; the message lists where it looked.
    """
    candidates = config_dirs()
    for directory in candidates:
        if (directory / name).is_file():
            return directory / name
    raise FileNotFoundError(f"config file {name!r} not found in {[str(c) for c in candidates]}")


def load_yaml(name_or_path: str | Path) -> dict:
    """Read a YAML mapping: a bare name is looked up with :func:`config_file`, a path is read.

    Returns a fresh copy each call; the parsed file is cached until its modification time
    changes, so per-frame callers do not re-parse it.

    Raises
    ------
    ValueError
        When the file does not hold a mapping at its top level.
    """
    path = Path(name_or_path)
    if not path.is_absolute() and path.parent == Path(".") and not path.is_file():
        path = config_file(str(path))
    return copy.deepcopy(_parsed(str(path.resolve()), path.stat().st_mtime_ns))


@functools.lru_cache(maxsize=32)
def _parsed(path: str, mtime_ns: int) -> dict:
    with open(path, encoding="utf-8") as stream:
        data = yaml.safe_load(stream)
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a YAML mapping at the top level")
    return data


def task_label(task: str) -> str:
    """A task's label, the paper's task name (``task_label`` in ``config/scenes.yaml``).

    What the offline VLM stand-in answers as the task (it cannot infer one), for the chain
    and ``tref6-demo`` alike.
    """
    return str(load_yaml("scenes.yaml")[task]["task_label"])
