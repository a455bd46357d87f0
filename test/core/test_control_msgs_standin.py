"""The test-only control_msgs stand-in is wire-compatible with Jazzy's control_msgs 5.8.0.

``make test`` builds test/interfaces/control_msgs into the venv (test/interfaces/
build_control_msgs.py); rosidl writes each interface's type hashes into
``share/control_msgs/<kind>/<Name>.json``. A hash covers every field's name and type and the
constants (not the comments), so equal hashes mean the nodes and a real Gen3 driver's
controllers understand each other's messages.
"""

import json
import sys
from pathlib import Path

import pytest

SHARE = Path(sys.prefix) / "share" / "control_msgs"
JAZZY = {  # from a build of Jazzy's control_msgs (ros2-from-pypi.md)
    "action/FollowJointTrajectory":
        "RIHS01_738ebcb7a2d7cfa42f9f1001cc99ce3a4383d1cfe508015d9be8485e4b1c66f6",
    "action/GripperCommand":
        "RIHS01_e17c0e644eccf14bea84a0a93e0977182872c2eb7873ca6694900059b46dbc84",
    "action/ParallelGripperCommand":
        "RIHS01_adfd3c1ebe8abc38ebcc0e454b6423d291d4010dd5697d14eca5b9be4726ae18",
    "msg/JointTrajectoryControllerState":
        "RIHS01_51d8dd89cc624cbe9daaeeb4d80d6de9b86168ffdc3be41fefc0953e3c26e480",
    "msg/JointTolerance":
        "RIHS01_c254f9cece0f3b733017b6990fd46d1326e25242d6b8844398c97d9a88e7d648",
}


@pytest.mark.parametrize("name", sorted(JAZZY))
def test_type_hash_matches_jazzy(name):
    path = SHARE / f"{name}.json"
    assert path.is_file(), (f"{path} missing: the stand-in is not built into {sys.prefix} "
                            "(make .venv/.tref6-control-msgs)")
    hashes = {h["type_name"]: h["hash_string"]
              for h in json.loads(path.read_text())["type_hashes"]}
    assert hashes[f"control_msgs/{name}"] == JAZZY[name]


def test_the_standin_is_kept_out_of_user_workspaces():
    interfaces = Path(__file__).resolve().parents[1] / "interfaces"
    assert (interfaces / "COLCON_IGNORE").is_file()
    assert (interfaces / "control_msgs" / "package.xml").is_file()
