"""The execution gate (at most once, fresh, after the skill), the arm's motion from its joint
states, and the planning job's deadline, cancel and claim/abandon handshake."""

import threading
import time

import numpy as np
import pytest

from tref6_ros.pipeline.gate import SPEED_FLOOR, ExecutionGate, MotionWatch
from tref6_ros.pipeline.planning import PlanningJob, start_job

S = 1_000_000_000
T = 1_800_000_000 * S  # a ROS time, ns
NAMES = tuple(f"joint_{i}" for i in range(1, 8))


def refusal(gate, stamp, now, explicit=False, sending=True, max_age=30.0):
    return gate.refusal(stamp, now, max_age=max_age, explicit=explicit, sending=sending)


def test_a_frame_is_executed_at_most_once_but_dry_runs_do_not_count():
    gate = ExecutionGate()
    gate.arm(T, "learned")
    assert refusal(gate, T + S, T + 2 * S) == ""
    gate.executed(T + S, T + 2 * S)
    assert gate.was_executed(T + S)
    again = refusal(gate, T + S, T + 5 * S, explicit=True)
    assert "already executed 3.0 s ago" in again and "at most once" in again
    assert refusal(gate, T + S, T + 5 * S, sending=False) == ""  # a dry run may look again
    assert refusal(gate, T + 4 * S, T + 5 * S) == ""  # a new grounding is a new frame


def test_only_fresh_frames_are_executed():
    gate = ExecutionGate()
    gate.arm(T, "learned")
    old = refusal(gate, T + S, T + 42 * S, explicit=True, max_age=30.0)
    assert "41.0 s old (max_frame_age 30 s)" in old
    assert refusal(gate, T + S, T + 42 * S, max_age=60.0) == ""
    future = refusal(gate, T + 100 * S, T + 2 * S)
    assert "98.0 s in the future" in future and "clocks disagree" in future
    assert "unstamped" in refusal(gate, 0, T, explicit=True)


def test_frames_grounded_before_the_skill_need_an_explicit_execute():
    gate = ExecutionGate()
    gate.arm(T + 10 * S, "loaded at start-up")  # a restarted node; the latched frame is older
    auto = refusal(gate, T + 7 * S, T + 12 * S)
    assert "grounded 3.0 s before the skill was loaded at start-up" in auto
    assert "ground the scene again or call ~/execute" in auto
    assert refusal(gate, T + 7 * S, T + 12 * S, explicit=True) == ""
    assert refusal(gate, T + 11 * S, T + 12 * S) == ""  # grounded after: executed on its own
    gate.arm(T + 20 * S, "learned")  # relearned: the frame of before is old news again
    assert "before the skill was learned" in refusal(gate, T + 11 * S, T + 21 * S)


def still_states(rng, n=20, rate=100.0, noise=0.0):
    return [(i / rate, 0.1 + noise * rng.standard_normal(7), noise * rng.standard_normal(7))
            for i in range(n)]


def test_motion_watch_tells_a_moving_arm_from_a_still_noisy_one():
    rng = np.random.default_rng(3)
    watch = MotionWatch(NAMES)
    for t, q, v in still_states(rng):
        watch.add(t, q, v)
    assert watch.moving() == ""  # exactly still
    noisy = MotionWatch(NAMES)
    for t, q, v in still_states(rng, noise=0.02):  # noise above the floor: still is still
        noisy.add(t, q, v)
    assert noisy.moving() == ""
    # The same noise with joint_3 accelerating to 0.3 rad/s over the last samples.
    for i in range(20, 30):
        v = 0.02 * rng.standard_normal(7)
        v[2] += min(0.3, 0.05 * (i - 19))
        noisy.add(i / 100.0, np.zeros(7), v)
    text = noisy.moving()
    assert text.startswith("the arm is moving (joint_3 at 0.")


def test_motion_watch_differentiates_positions_without_velocities():
    watch = MotionWatch(NAMES)
    for i in range(10):
        watch.add(i * 0.02, np.r_[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.2 * i * 0.02], None)
    assert "joint_7 at 0.200 rad/s" in watch.moving()
    slow = MotionWatch(NAMES)
    for i in range(10):
        slow.add(i * 0.02, np.full(7, 0.5 * SPEED_FLOOR * i * 0.02), None)
    assert slow.moving() == ""
    watch.add(0.0, np.zeros(7), None)  # out of order: ignored
    assert "joint_7" in watch.moving()


def test_a_job_stops_at_its_deadline_and_names_why():
    job = PlanningJob("~/execute", 0.05, stamp=1)
    assert not job.stop()
    time.sleep(0.08)
    assert job.stop() and "max_planning_time (0.05 s)" in job.why_stopped()
    cancelled = PlanningJob("new task frame", 10.0)
    cancelled.cancel("superseded by the task frame stamped 5 ns")
    assert cancelled.stop() and not cancelled.claim()
    assert cancelled.why_stopped() == "superseded by the task frame stamped 5 ns"
    stopping = threading.Event()
    external = PlanningJob("x", 10.0, stop=stopping.is_set)
    stopping.set()
    assert external.stop() and "shutting down" in external.why_stopped()


def test_claim_and_abandon_exclude_each_other():
    job = PlanningJob("~/execute", 10.0)
    assert job.abandon() and job.stop() and not job.claim()
    assert "caller" in job.why_stopped()
    sent = PlanningJob("~/execute", 10.0)
    assert sent.claim() and not sent.abandon()


def test_start_job_runs_the_work_and_hands_back_its_result_or_exception():
    job = PlanningJob("x", 10.0)
    start_job(job, lambda j: ("ok", j.label))
    assert job.wait(5.0) == ("ok", "x") and job.done

    def fail(j):
        raise RuntimeError("boom")

    failed = PlanningJob("y", 10.0)
    start_job(failed, fail)
    assert isinstance(failed.wait(5.0), RuntimeError)
    slow = PlanningJob("z", 10.0)
    release = threading.Event()
    start_job(slow, lambda j: release.wait(5.0))
    assert slow.wait(0.05) is None and not slow.done
    release.set()
    assert slow.wait(5.0) is True


@pytest.mark.parametrize("bad", [np.full(7, np.nan), np.zeros(3)])
def test_motion_watch_ignores_unusable_velocities(bad):
    watch = MotionWatch(NAMES)
    for i in range(6):
        watch.add(i * 0.01, np.full(7, 0.3 * i * 0.01), bad)
    assert "at 0.300 rad/s" in watch.moving()  # from the positions instead
