"""config/influence.yaml states the defaults the code actually uses."""

import inspect
from pathlib import Path

import yaml

from tref6_ros.influence import detect_switches, infer_influence_point
from tref6_ros.influence.inference import _DERIVATIVE_OPTIONS
from tref6_ros.influence.methods import METHODS, TREF6_DEFAULTS
from tref6_ros.influence.switches import DETECT_MAGNITUDE

CONFIG = Path(__file__).resolve().parents[1] / "config" / "influence.yaml"


def test_yaml_defaults_agree_with_the_code():
    cfg = yaml.safe_load(CONFIG.read_text())["influence"]
    signature = inspect.signature(infer_influence_point).parameters
    assert cfg["method"] == signature["method"].default
    assert cfg["parameterization"] == signature["parameterization"].default
    assert cfg["differentiation"]["tref6"] == METHODS["tref6"].differentiation
    for name, method in METHODS.items():
        if name != "tref6":
            assert method.differentiation == cfg["differentiation"]["baselines"], name
    for key in ("smoothing", "savgol_window", "savgol_order", "window_time", "window_length"):
        assert cfg[key] == _DERIVATIVE_OPTIONS[key], key
    assert cfg["tref6"] == TREF6_DEFAULTS
    detect = inspect.signature(detect_switches).parameters
    for key, value in cfg["detect_switches"].items():
        if key == "magnitude":
            continue
        assert detect[key].default == value, key
    assert cfg["detect_switches"]["magnitude"] == DETECT_MAGNITUDE
