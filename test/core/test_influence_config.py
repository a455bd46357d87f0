"""config/influence.yaml is where the influence core's defaults come from.

A changed copy of the file under $TREF6_CONFIG_DIR, read by a fresh interpreter, changes
what the calls without options compute: each default estimate then equals the estimate this
process gets by passing the changed values explicitly, and differs from its own default.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml

from tref6_ros.config import config_file
from tref6_ros.influence import detect_switches, infer_influence_point
from tref6_ros.sim.pointmass import simulate

ROOT = Path(__file__).resolve().parents[2]

# Prints, as JSON, what the calls without options compute on two fixed protocol runs.
PROBE = """
import json
from tref6_ros.influence import detect_switches, infer_influence_point
from tref6_ros.sim.pointmass import simulate
one, two = simulate(3, 0.3), simulate(4, 0.1, switch_fractions=(0.5,))
default = infer_influence_point(one.positions, one.times)
print(json.dumps({
    "default": [default.method, default.point.tolist()],
    "tref6": infer_influence_point(
        one.positions, one.times, method="tref6", parameterization="time"
    ).point.tolist(),
    "paper": infer_influence_point(
        one.positions, one.times, method="paper", parameterization="time"
    ).point.tolist(),
    "switches": detect_switches(two.positions, two.times, parameterization="time"),
}))
"""


def run_probe(config_dir: Path) -> tuple[subprocess.CompletedProcess, dict | None]:
    """Run PROBE in a fresh interpreter that reads its config from ``config_dir`` first."""
    env = {**os.environ, "TREF6_CONFIG_DIR": str(config_dir)}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    done = subprocess.run(
        [sys.executable, "-c", PROBE], env=env, cwd=ROOT, capture_output=True, text=True,
        timeout=300,
    )
    return done, json.loads(done.stdout) if done.returncode == 0 else None


def shipped() -> dict:
    """The shipped file, parsed."""
    return yaml.safe_load(config_file("influence.yaml").read_text())


def test_a_changed_config_file_changes_the_defaults(tmp_path):
    cfg = shipped()
    section = cfg["influence"]
    section["method"] = "triangulation"
    section["parameterization"] = "arc_length"
    section["differentiation"]["baselines"] = "second_difference"
    section["window_time"] = 0.5
    section["tref6"]["magnitude"] = "none"
    section["detect_switches"]["max_switches"] = 0
    (tmp_path / "influence.yaml").write_text(yaml.safe_dump(cfg))
    done, got = run_probe(tmp_path)
    assert done.returncode == 0, done.stderr

    one, two = simulate(3, 0.3), simulate(4, 0.1, switch_fractions=(0.5,))
    x, t = one.positions, one.times
    expected = {
        "default": infer_influence_point(
            x, t, method="triangulation", parameterization="arc_length",
            differentiation="second_difference",
        ).point,
        "tref6": infer_influence_point(x, t, magnitude="none", window_time=0.5).point,
        "paper": infer_influence_point(
            x, t, method="paper", differentiation="second_difference"
        ).point,
    }
    shipped_defaults = {
        "default": infer_influence_point(x, t).point,
        "tref6": infer_influence_point(x, t).point,
        "paper": infer_influence_point(x, t, method="paper").point,
    }
    assert got["default"][0] == "triangulation"
    for key, point in expected.items():
        value = got["default"][1] if key == "default" else got[key]
        np.testing.assert_array_equal(value, point, err_msg=key)
        assert np.linalg.norm(point - shipped_defaults[key]) > 1e-6, key
    assert got["switches"] == []
    assert detect_switches(two.positions, two.times) != []


def test_a_config_without_the_influence_mapping_is_refused(tmp_path):
    (tmp_path / "influence.yaml").write_text("influence: 3\n")
    done, _ = run_probe(tmp_path)
    assert done.returncode != 0
    assert "expected an 'influence' mapping" in done.stderr
