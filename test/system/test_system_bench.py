"""tref6-bench system's report: targets judged on both memory columns (no ROS graph)."""

from tref6_ros.benchmarks.system import report


def _summary(resident, private, total, ok=True):
    return {
        "ok": ok, "failed_stage": None if ok else "plan", "scene_bag": "/b/door_x_fixed",
        "wall_time_s": 48.7,
        "stages": [{"name": "start", "seconds": 4.8}, {"name": "plan", "seconds": 1.4}],
        "constraint": {"ok": ok, "criteria": "handle path within 2 cm"},
        "memory_mb": {"peak_rss_per_process": resident, "peak_private_per_process": private,
                      "peak_simultaneous_total": total},
    }


def test_report_states_each_target_from_the_measured_columns():
    text = report({"door": _summary({"ground_node": 417.0, "dmp_node": 266.0},
                                    {"ground_node": 160.0, "dmp_node": 109.0}, 1847.0)},
                  "tref6-bench system")
    assert text.startswith("Command: `tref6-bench system`")
    assert "| ground_node | 417 / 160 |" in text
    assert "Largest node: 417 MB resident, 160 MB private" in text
    assert "NOT met resident, PASS private" in text
    assert "all at once 1847 MB (target 2048 MB: PASS)" in text
    row = "| door | door_x_fixed | validated, executed | met: handle path within 2 cm | 49 |"
    assert row in text


def test_a_failed_run_is_reported_as_such():
    text = report({"peg": _summary({"a": 100.0}, {"a": 50.0}, 500.0, ok=False)}, "x")
    assert "FAILED at plan" in text and "NOT met: handle" in text
    assert "PASS resident, PASS private" in text
