"""``tref6-bench perception --randomised`` end to end on a handful of scenes."""

from tref6_ros.benchmarks import perception
from tref6_ros.benchmarks.perception_randomised import _outcome, jobs


def test_outcomes_separate_ok_inaccurate_and_wrong_frames():
    assert _outcome(0.004, 1.0) == "ok"
    assert _outcome(0.015, 1.0) == "inaccurate"
    assert _outcome(0.004, 5.0) == "inaccurate"
    assert _outcome(0.04, 1.0) == "wrong frame"
    assert _outcome(0.004, 12.0) == "wrong frame"


def test_scenes_are_split_into_tuning_and_held_out_seeds():
    split = jobs(10)
    assert [s for s, _ in split].count("tuning") == 3
    assert [s for s, _ in split].count("held-out") == 5
    assert [s for s, _ in split].count("held-out-wide") == 2


def test_the_suite_runs_on_a_few_scenes_and_names_its_backend(tmp_path, capsys):
    status = perception.main(
        ["--randomised", "--scenes", "5", "--workers", "1", "--out", str(tmp_path)]
    )
    assert status in (0, 1)
    report = (tmp_path / "perception_randomised.md").read_text()
    assert "--randomised --scenes 5" in report
    assert "## tuning" in report and "## held-out" in report and "## held-out-wide" in report
    rows = [line for line in report.splitlines() if line.startswith("| door / handle")]
    assert any("| open3d | offline |" in r for r in rows)
    assert any("| mujoco | offline |" in r for r in rows)
    assert "Grounded-SAM: not run" in report
    assert (tmp_path / "perception_randomised.png").stat().st_size > 1000
    csv_rows = (tmp_path / "perception_randomised.csv").read_text().splitlines()
    assert len(csv_rows) == 1 + 2 * 5 and csv_rows[0].startswith("split,seed,task")
    assert "scenes" in capsys.readouterr().out  # progress lines


def test_grounded_sam_without_weights_is_not_run_and_says_why(tmp_path, capsys):
    argv = ["--randomised", "--scenes", "3", "--segmenter", "grounded_sam", "--out",
            str(tmp_path)]
    assert perception.main(argv) == 2
    assert "grounded_sam not run" in capsys.readouterr().out
    assert not (tmp_path / "perception_randomised.md").exists()
