"""`tref6-bench planning` at a small size: far frames refused by reachability, the near ones
cancelled at the budget, the report and the figure written."""

from tref6_ros.benchmarks import planning


def test_planning_benchmark_reports_refusals_and_cancellations(tmp_path):
    code = planning.main(["--frames", "2", "--near", "1", "--budget", "0.5", "--out",
                          str(tmp_path)])
    text = (tmp_path / "planning.md").read_text()
    assert code == 0, text
    assert "Command: `tref6-bench planning --frames 2 --near 1 --budget 0.5" in text
    assert "| tuning | 2 |" in text and "| held-out | 2 |" in text
    assert "| issue 13's frames | 3 |" in text and "MISSED" not in text
    assert "| 0.250 | stopped |" in text  # the near door's plan was cancelled
    assert (tmp_path / "planning.png").stat().st_size > 10_000
