"""Position, orientation and pose DMPs: reproduction, exact rollout, scaling, bad input."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from tref6_ros.dmp import (
    DMPParams,
    LinearDMP,
    OrientationDMP,
    PoseDMP,
    PositionDMP,
    dmp_params,
)
from tref6_ros.skill import synthetic

MOTIONS = {
    "minimum-jerk": synthetic.minimum_jerk_demo,
    "door arc": synthetic.door_arc_demo,
    "zig-zag": synthetic.zigzag_demo,
}


def rms_mm(a, b):
    return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1)))) * 1e3


def angles_deg(qa, qb):
    return np.degrees((Rotation.from_quat(qa) * Rotation.from_quat(qb).inv()).magnitude())


def rms_deg(qa, qb):
    return float(np.sqrt(np.mean(angles_deg(qa, qb) ** 2)))


# ------------------------------------------------------------------------ reproduction


@pytest.mark.parametrize("motion", MOTIONS)
def test_pose_dmp_reproduces_demo_within_1mm_and_half_degree(motion):
    times, p, q = MOTIONS[motion]()
    _, rp, rq = PoseDMP().fit(times, p, q).rollout()
    # Targets are 1 mm and 0.5 deg; the exact rollout does far better (micrometres).
    assert rms_mm(rp, p) < 1.0 and rms_deg(rq, q) < 0.5
    assert rms_mm(rp, p) < 0.02 and rms_deg(rq, q) < 0.002


@pytest.mark.parametrize("motion", MOTIONS)
def test_position_and_orientation_dmps_reproduce_alone(motion):
    times, p, q = MOTIONS[motion]()
    _, rp = PositionDMP().fit(times, p).rollout()
    _, rq = OrientationDMP().fit(times, q).rollout()
    assert rms_mm(rp, p) < 0.02
    assert rms_deg(rq, q) < 0.002
    np.testing.assert_allclose(np.linalg.norm(rq, axis=1), 1.0, atol=1e-12)


@pytest.mark.parametrize("motion", MOTIONS)
def test_uneven_sampling_and_other_rollout_rate(motion):
    # Fit on 400 randomly chosen samples of a 1 ms demo, roll out at 10 ms.
    times, p, q = MOTIONS[motion](n=3001)
    rng = np.random.default_rng(0)
    keep = np.sort(np.r_[0, rng.choice(np.arange(1, 3000), 398, replace=False), 3000])
    assert np.ptp(np.diff(times[keep])) > 0.01  # really uneven
    t_out, rp, rq = PoseDMP().fit(times[keep], p[keep], q[keep]).rollout(dt=0.01)
    np.testing.assert_allclose(t_out, times[::10], atol=1e-12)
    assert rms_mm(rp, p[::10]) < 0.2
    assert rms_deg(rq, q[::10]) < 0.02


def test_epoch_time_stamps_as_from_a_bag():
    times, p, q = synthetic.door_arc_demo()
    t_out, rp, rq = PoseDMP().fit(times + 1.7e9, p, q).rollout()
    assert t_out[0] == 0.0 and t_out[-1] == pytest.approx(3.0, abs=1e-6)
    assert rms_mm(rp, p) < 0.01 and rms_deg(rq, q) < 0.001


def test_fewer_basis_functions_are_less_accurate_on_wiping():
    times, p, q = synthetic.zigzag_demo()
    err = {n: rms_mm(PoseDMP(n_basis=n).fit(times, p, q).rollout()[1], p) for n in (10, 50)}
    assert err[10] > 1.0 > 0.02 > err[50]


def test_orientation_beyond_half_a_turn_is_continuous():
    times = np.linspace(0.0, 2.0, 400)
    s = synthetic.minimum_jerk(times / 2.0)[:, None]
    q = Rotation.from_rotvec(s * np.radians(300.0) * np.array([0.0, 0.6, 0.8])).as_quat()
    _, rq = OrientationDMP().fit(times, q).rollout()
    assert rms_deg(rq, q) < 0.01
    assert np.min(np.einsum("ij,ij->i", rq[1:], rq[:-1])) > 0.999  # no jumps, no flips


# -------------------------------------------------------------------------- exact rollout


def test_lfilter_rollout_matches_an_ode_solver():
    times, p, _ = synthetic.zigzag_demo()
    params = dmp_params()
    core = LinearDMP(params).fit(times, p - p[-1])
    t_out, e = core.rollout(p[0] - p[-1])
    tau, az, bz = core.duration, params.alpha_z, params.beta_z

    def rhs(t, state):
        f = core.forcing(np.array([t]), tau)[0]
        return np.r_[state[3:] / tau, (-az * bz * state[:3] - az * state[3:] + f) / tau]

    sol = solve_ivp(rhs, (0.0, tau), np.r_[p[0] - p[-1], 0, 0, 0], t_eval=t_out, rtol=1e-10,
                    atol=1e-13, method="DOP853")
    assert np.max(np.abs(sol.y[:3].T - e)) < 2e-5  # 20 um, from the 3 ms linear hold of f


def test_temporal_scaling_is_the_same_path_slower():
    times, p, q = synthetic.door_arc_demo()
    dmp = PoseDMP().fit(times, p, q)
    t1, p1, q1 = dmp.rollout(n_samples=601)
    t2, p2, q2 = dmp.rollout(duration=6.0, n_samples=1201)
    assert t2[-1] == pytest.approx(6.0)
    np.testing.assert_allclose(t2[::2], 2.0 * t1, atol=1e-12)
    assert np.max(np.linalg.norm(p2[::2] - p1, axis=1)) < 1e-5
    assert np.max(angles_deg(q2[::2], q1)) < 1e-3
    # Half the speed: velocities halve.
    v1 = np.gradient(p1, t1, axis=0)
    v2 = np.gradient(p2, t2, axis=0)[::2]
    assert np.max(np.abs(v2 - 0.5 * v1)) < 1e-3


# --------------------------------------------------------------- new starts, goals, scaling


def test_new_start_and_goal_are_reached():
    times, p, q = synthetic.minimum_jerk_demo()
    dmp = PoseDMP().fit(times, p, q)
    start, goal = np.array([0.3, 0.3, 0.3]), np.array([0.5, -0.2, 0.4])
    qs = Rotation.from_euler("xyz", [3.0, 0.2, -0.4]).as_quat()
    qg = Rotation.from_euler("xyz", [2.5, -0.3, 0.9]).as_quat()
    _, rp, rq = dmp.rollout(start, qs, goal, qg)
    np.testing.assert_allclose(rp[0], start, atol=1e-12)
    assert angles_deg(rq[:1], qs[None])[0] < 1e-6
    assert np.linalg.norm(rp[-1] - goal) < 1e-3  # converged within 1 mm at t = tau
    assert angles_deg(rq[-1:], qg[None])[0] < 0.1


def test_position_scale_scales_a_relative_rollout_exactly():
    # The paper's deployment rule: goal and forcing of a DMP starting at 0, both times k.
    times, p, q = synthetic.door_arc_demo()
    rel = p - p[0]
    dmp = PoseDMP().fit(times, rel, q)
    _, base, qb = dmp.rollout()
    _, scaled, qs = dmp.rollout(goal_position=1.3 * rel[-1], position_scale=1.3)
    np.testing.assert_allclose(scaled, 1.3 * base, atol=1e-13)
    np.testing.assert_allclose(qs, qb, atol=1e-15)  # orientation is never scaled


def test_pose_dmp_dict_round_trip_rolls_out_identically():
    times, p, q = synthetic.zigzag_demo()
    dmp = PoseDMP(n_basis=20).fit(times, p, q)
    again = PoseDMP.from_dict(dmp.to_dict())
    for a, b in zip(dmp.rollout(dt=0.01), again.rollout(dt=0.01), strict=True):
        np.testing.assert_array_equal(a, b)
    assert again.params.n_basis == 20


# ------------------------------------------------------------------------------ bad input


@pytest.fixture(scope="module")
def demo():
    return synthetic.minimum_jerk_demo(n=50)


def test_nan_is_a_clear_error(demo):
    times, p, q = demo
    bad = p.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="positions contains NaN"):
        PositionDMP().fit(times, bad)
    badq = q.copy()
    badq[4, 0] = np.inf
    with pytest.raises(ValueError, match="quaternions contains NaN or inf"):
        PoseDMP().fit(times, p, badq)


def test_times_must_increase(demo):
    times, p, _ = demo
    t = times.copy()
    t[10] = t[9]
    with pytest.raises(ValueError, match=r"strictly increasing \(times\[10\] <= times\[9\]\)"):
        PositionDMP().fit(t, p)


def test_too_few_samples(demo):
    times, p, _ = demo
    with pytest.raises(ValueError, match="at least 5 samples, got 4"):
        PositionDMP().fit(times[:4], p[:4])


def test_quaternions_non_unit_are_fixed_zero_rejected(demo):
    times, _, q = demo
    reference = OrientationDMP().fit(times, q).rollout()[1]
    scaled = q * np.linspace(0.5, 3.0, len(q))[:, None]
    flipped = scaled * np.where(np.arange(len(q)) % 7 == 3, -1.0, 1.0)[:, None]
    np.testing.assert_allclose(OrientationDMP().fit(times, flipped).rollout()[1], reference,
                               atol=1e-12)
    zero = q.copy()
    zero[5] = 0.0
    with pytest.raises(ValueError, match="zero-norm quaternion"):
        OrientationDMP().fit(times, zero)


def test_shape_mismatch_and_unfitted(demo):
    times, p, q = demo
    with pytest.raises(ValueError, match=r"shape \(50, 3\) to match times"):
        PositionDMP().fit(times, p[:-1])
    with pytest.raises(ValueError, match="not fitted"):
        PoseDMP().rollout()
    dmp = PositionDMP().fit(times, p)
    with pytest.raises(ValueError, match="dt must be positive"):
        dmp.rollout(dt=0.0)
    with pytest.raises(ValueError, match="start must have shape"):
        dmp.rollout(start=[0.0, 0.0])


@pytest.mark.parametrize(
    ("change", "match"),
    [({"n_basis": 1}, "n_basis"), ({"final_phase": 1.5}, "final_phase"),
     ({"alpha_z": -1.0}, "alpha_z"), ({"basis_overlap": 0.0}, "basis_overlap")],
)
def test_bad_parameters(change, match):
    with pytest.raises(ValueError, match=match):
        dmp_params(**change)


def test_parameters_come_from_the_config_file():
    params = dmp_params()
    assert isinstance(params, DMPParams)
    assert params.beta_z == pytest.approx(params.alpha_z / 4)
    assert np.exp(-params.alpha_s) == pytest.approx(params.final_phase)


# ---------------------------------------------------------------------------- benchmark


def test_benchmark_writes_its_report(tmp_path):
    from tref6_ros.benchmarks import dmp as bench

    argv = ["--repeats", "2", "--reference-repeats", "1", "--motions", "door arc",
            "--out", str(tmp_path)]
    assert bench.main(argv) == 0
    text = (tmp_path / "dmp.md").read_text()
    assert text.splitlines()[2].startswith("Command: `.venv/bin/tref6-bench dmp --repeats 2")
    assert text.count("| door arc |") == 3
    assert (tmp_path / "dmp.png").stat().st_size > 10_000
