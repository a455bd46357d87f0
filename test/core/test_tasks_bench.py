"""The task benchmark's bookkeeping (tref6_ros.benchmarks.tasks): files, counts, paper numbers.

One tiny real run (door, two variations, rows tref6 and baseline) through ``main``; the
success rates themselves are benchmark results and are not asserted here.
"""

import json
import re
from pathlib import Path

import matplotlib.image as mpimg
import pytest

from tref6_ros.benchmarks import tasks as bench
from tref6_ros.benchmarks.__main__ import available
from tref6_ros.benchmarks.tasks_report import (
    LEARN_FAILED,
    PAPER,
    count_cell,
    rate_cell,
    successes_per_seed,
)
from tref6_ros.pipeline.chain import REASONS, run_variation
from tref6_ros.robot import Gen3

PAPER_TEX = Path("/work/shared/reference/tref6-paper.tex")
VARIATIONS = ["hinge_right-frontal", "hinge_top-frontal"]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("tasks")
    argv = ["--tasks", "door", "--rows", "tref6", "baseline", "--variations", *VARIATIONS,
            "--out", str(out), "--no-progress"]
    status = bench.main(argv)
    return out, status, json.loads((out / "tasks.json").read_text())


def test_the_benchmark_is_registered_and_helpers_are_not():
    names = available()
    assert "tasks" in names
    assert "tasks_report" not in names and "tasks_figures" not in names


def test_a_tiny_run_writes_every_file_with_the_right_shape(tiny):
    out, status, data = tiny
    assert status in (0, 1)  # 1 = target not met; a crash or bad selection would be 2
    assert {p.name for p in out.iterdir()} == {"door.md", "door.png", "summary.md", "tasks.json"}
    assert data["rows"] == ["tref6", "baseline"] and data["seeds"] == [0]
    runs = {(o["row"], o["variation"]) for o in data["outcomes"]}
    assert runs == {(r, v) for r in ("tref6", "baseline") for v in VARIATIONS}
    for o in data["outcomes"]:
        assert o["ok"] == (o["reason"] == "")
        assert o["ok"] or o["reason"] in REASONS
    md = (out / "door.md").read_text().splitlines()
    assert md[0].startswith("Command: `.venv/bin/tref6-bench tasks --tasks door")
    assert (out / "summary.md").read_text().startswith(md[0])
    per_var = md[md.index("## Per variation") + 2:]
    assert per_var[0] == "| variation | tref6 | baseline |"
    assert [line.split("|")[1].strip() for line in per_var[2:4]] == VARIATIONS
    assert not per_var[4].startswith("| hinge")
    assert any("door_max_deviation_m | 0.02" in line for line in md)
    image = mpimg.imread(out / "door.png")
    assert image.ndim == 3 and image.shape[1] > 2 * image.shape[0]  # demo + 2 panels side by side


def test_the_tables_count_the_real_outcomes(tiny):
    out, _, data = tiny
    md = (out / "door.md").read_text()
    for col, row in enumerate(("tref6", "baseline")):
        got = [o for o in data["outcomes"] if o["row"] == row]
        ok = sum(o["ok"] for o in got)
        overall = re.search(r"^\| Overall Success Rate \|(.*)$", md, re.M).group(1).split("|")
        assert overall[2 + col].strip() == f"{100 * ok / len(got):.1f} %"
        frontal = re.search(r"^\| Frontal \(`frontal`\) \|(.*)$", md, re.M).group(1).split("|")
        assert frontal[2 + col].strip() == f"{ok}/2"  # both variations are frontal
        hinge_top = re.search(r"^\| Hinge at Top .*\|(.*)\|(.*)\|$", md, re.M)
        top = [o for o in got if o["variation"] == "hinge_top-frontal"][0]
        assert hinge_top.group(1 + col).strip() == f"{int(top['ok'])}/1"
    summary = (out / "summary.md").read_text()
    ok = sum(o["ok"] for o in data["outcomes"] if o["row"] == "tref6")
    assert f"| tref6 | {50.0 * ok:.1f} % |" in summary


def test_a_record_is_the_chain_outcome_it_wraps():
    row = bench.make_rows()["tref6"]
    cache = bench.LearntCache()
    learnt = cache.get("door", row, 0)
    assert cache.get("door", row, 0) is learnt and len(cache) == 1  # learnt once
    record = bench.run_one(learnt, "door", "hinge_right-frontal", row, 0, Gen3())
    direct = run_variation(learnt, "hinge_right-frontal", seed=0)
    assert (record.ok, record.reason) == (direct.ok, direct.reason)
    assert record.report["max_deviation_m"] == pytest.approx(direct.report["max_deviation_m"])


def test_counts_over_seeds_give_mean_and_spread():
    recs = [bench.Record("peg", "tref6", s, v, ok) for s, v, ok in [
        (0, "red_cube-red_rod", True), (0, "blue_cap-red_rod", True),
        (1, "red_cube-red_rod", False), (1, "blue_cap-red_rod", True)]]
    recs.append(bench.Record("peg", "baseline", 0, "red_cube-red_rod", True))
    assert successes_per_seed(recs, "peg", "tref6", [0, 1]) == ([2, 1], 2)
    assert successes_per_seed(recs, "peg", "tref6", [0, 1], (0, "red_cube")) == ([1, 0], 1)
    assert successes_per_seed(recs, "peg", "baseline", [0]) == ([1], 1)
    assert rate_cell([2, 1], 2) == "75.0 % (50.0..100.0)"
    assert rate_cell([1], 3) == "33.3 %"
    assert count_cell([2, 1], 2) == "1.5/2 (1..2)"
    uneven = recs + [bench.Record("peg", "tref6", 1, "green_ring-red_rod", True)]
    with pytest.raises(ValueError, match="different numbers"):
        successes_per_seed(uneven, "peg", "tref6", [0, 1])


def test_a_demo_that_cannot_be_learnt_fails_each_variation_with_its_reason():
    row = bench.make_rows()["wrist camera"]
    record = bench.run_one("grounding the peg demonstration: no segment", "peg",
                           "red_cube-red_rod", row, 0, Gen3())
    assert not record.ok and record.reason == LEARN_FAILED
    assert "no segment" in record.detail


def test_rows_follow_the_goal_scaling_rules_at_run_time(monkeypatch):
    from tref6_ros.dmp import params

    default = params.skill_params().goal_scaling
    monkeypatch.setattr(params, "GOAL_SCALINGS", (default, "none", "shiny"))
    names = list(bench.make_rows())
    assert names[:3] == ["tref6", "baseline", "paper influence"]
    assert "no goal scaling" in names and "shiny goal scaling" in names
    assert f"{default} goal scaling" not in names
    assert bench.make_rows()["no goal scaling"].goal_scaling == "none"


def test_bad_selections_are_refused(tmp_path, capsys):
    assert bench.main(["--rows", "no_such_row", "--out", str(tmp_path)]) == 2
    assert "unknown row 'no_such_row'" in capsys.readouterr().err
    assert bench._pick(["no_depth-noise"], list(bench.make_rows()), "row") == ["no depth noise"]


def test_the_paper_numbers_are_transcribed():
    assert PAPER["peg"].overall == (20.0, 53.3)
    assert PAPER["door"].overall == (8.3, 66.7)
    assert PAPER["wiping"].overall == (33.3, 66.7)
    assert PAPER["peg"].groups[1].cells["yellow_rod"][1:] == ((0, 3), (3, 3))
    assert PAPER["door"].groups[0].cells["right_angled"][1:] == ((0, 4), (2, 4))
    assert PAPER["door"].groups[1].cells["hinge_top"][1:] == ((0, 3), (0, 3))
    assert PAPER["wiping"].groups[1].cells["tilt_45"][1:] == ((3, 3), (2, 3))
    assert PAPER["wiping"].grasping == (100.0, 77.8)
    for table in PAPER.values():  # every group block adds up to the overall rates
        for group in table.groups:
            for col in (0, 1):
                wins = sum(cell[1 + col][0] for cell in group.cells.values())
                trials = sum(cell[1 + col][1] for cell in group.cells.values())
                assert trials == table.variations
                assert round(100 * wins / trials, 1) == table.overall[col]


@pytest.mark.skipif(not PAPER_TEX.exists(), reason="the paper's source is not on this machine")
def test_every_paper_cell_matches_the_paper_source():
    tex = PAPER_TEX.read_text().replace(r"\mathbf{", "").replace("}", "")
    for table in PAPER.values():
        for group in table.groups:
            for label, base, ours in group.cells.values():
                label = label.replace("°", r"^\circ").replace("45^", "$45^").replace(
                    "90^", "$90^").replace("30^", "$30^")
                line = re.search(rf"\\quad {re.escape(label)}\$? &(.*)", tex).group(1)
                found = re.findall(r"(\d+)/(\d+)", line)[:2]
                assert [tuple(map(int, f)) for f in found] == [base, ours], label
        block = tex[tex.index(rf"\label{{tab:success_rates_{_label(table.name)}"):]
        for name, value in (("Overall Success Rate", table.overall),
                            ("Grasping Success Rate", table.grasping),
                            ("Execution Success (Given Grasp)", table.execution)):
            got = re.search(rf"{re.escape(name)} & \$([\d.]+)\\%\$ & \$([\d.]+)", block)
            assert (float(got.group(1)), float(got.group(2))) == value, name


def _label(name):
    return {"Peg-in-hole Dropping": "peg_in_hole", "Cabinet Door Opening": "door_open",
            "Surface Wiping": "wiping"}[name]


def test_the_mujoco_world_is_an_option_with_its_own_results_and_the_family():
    from tref6_ros.benchmarks.tasks_physics import SETS, jobs

    args = bench.parse_args(["--world", "mujoco"])
    assert args.out.name == "tasks_mujoco" and args.family == 10
    assert bench.parse_args([]).out.name == "tasks"
    with pytest.raises(SystemExit):
        bench.parse_args(["--world", "mujoco", "--family", "-1"])
    chosen = jobs(["door"], 2)
    assert [sum(j.set == s for j in chosen) for s in SETS] == [12, 2, 2]
    drawn = [j for j in chosen if j.set != "paper"]
    assert all(j.cfg is not None and j.variation.startswith("hinge_") for j in drawn)
    places = {str(j.cfg["door"]["placements"]) for j in drawn}
    assert len(places) == 4  # the splits draw other cabinets from other seeds
    assert "tasks_physics" not in available()
