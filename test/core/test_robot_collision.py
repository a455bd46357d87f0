"""Collision model of the Gen3 and the validator's collision rule (tref6_ros.robot.clearance)."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from tref6_ros.parameters import defaults
from tref6_ros.robot import RULES, TrajectoryRejected, time_parameterize
from tref6_ros.robot.clearance import ClearanceChecker, Obstacles, PlanClearance
from tref6_ros.robot.collision import LINKS, TABLE, CollisionModel

NO_POINTS = np.zeros((0, 3))
HOME = np.array([0.0, 0.2618, np.pi, -2.2689, 0.0, 0.9599, np.pi / 2])
#: Shoulder forward, elbow and wrist down: the wrist is in the table.
INTO_TABLE = np.array([0.0, 1.8, np.pi, -0.6, 0.0, 0.2, np.pi / 2])
#: Shoulder forward and down, elbow just above the table, the forearm and wrist in it.
FOREARM_DOWN = np.array([0.0, 1.99, -1.89, 0.06, -2.99, -1.41, 2.41])
#: joint_2 back to its limit side and the elbow folded: the wrist comes down onto the base.
FOLDED = np.array([0.0, -2.2, 0.0, -2.5, 0.0, -2.0, 0.0])
#: Arm straight up: far from the scene points of these tests (points on the arm at the plan's
#: start are the arm as the camera saw it, and are dropped).
UP = np.zeros(7)


@pytest.fixture(scope="module")
def model():
    return CollisionModel()


#: dmp_node's clearance and contact radius: the plan check's defaults.
CHECK = {k: defaults("dmp_node")[k] for k in ("clearance", "contact_radius")}


def checker(model, points=NO_POINTS, table=0.0, **kw):
    return ClearanceChecker(model, Obstacles(points, table), **{**CHECK, **kw})


def test_the_volumes_are_kinovas_links_with_their_urdf_lengths(model):
    assert model.names == LINKS  # no tool volume: the tool offset is identity
    lengths = {v.name: v.length for v in model.volumes}
    assert lengths["base_link"] == pytest.approx(0.15643)
    assert lengths["half_arm_1_link"] == pytest.approx(np.hypot(0.21038, 0.006375))
    assert lengths["bracelet_link"] == pytest.approx(0.061525)
    assert len(model.geometry.geometryObjects) == len(LINKS) + 1  # and the table
    pairs = {(model.names[i], model.names[j]) for i, j in model.self_pairs}
    assert ("forearm_link", "spherical_wrist_1_link") not in pairs  # adjacent
    assert ("base_link", "bracelet_link") in pairs


def test_batched_kinematics_equal_pinocchios(model):
    robot = model.robot
    rng = np.random.default_rng(3)
    q = np.array([robot.random_configuration(rng) for _ in range(4)])
    poses = model.joint_poses(q)
    for n, row in enumerate(q):
        pin.forwardKinematics(robot.model, robot.data, robot.to_pinocchio(row))
        for k in range(8):
            np.testing.assert_allclose(poses[n, k], robot.data.oMi[k].homogeneous, atol=1e-12)
        _, _, tool = model.segments(row)
        np.testing.assert_allclose(tool[0], robot.fk(row, "tool_frame")[:3, 3], atol=1e-12)


def test_home_pose_is_clear_of_table_and_itself(model):
    report = checker(model).check(HOME[None])
    assert report.contact is None
    nearest = min(d for *_, d, _ in [(a, b, d, p) for a, b, d, p in
                                     model.pair_distances(HOME, 0.0)])
    assert nearest > model.settings.self_clearance


def test_the_forearm_in_the_table_is_refused_naming_it(model):
    s, e, _ = model.segments(FOREARM_DOWN)
    low = np.minimum(s[0, :, 2], e[0, :, 2]) - model.radii
    assert low[LINKS.index("forearm_link")] < 0  # the forearm's wrist end is in the table
    contact = checker(model).check(FOREARM_DOWN[None], UP).contact
    assert contact.obstacle == "the table" and "forearm_link" in contact.links
    assert all(low[LINKS.index(name)] < 0.02 for name in contact.links)
    assert "half_arm_2_link" not in contact.links  # the elbow is 6 cm above the table
    assert "forearm_link" in contact.describe(1.0)


def test_the_wrist_in_the_table_is_refused_naming_the_link_and_the_table(model):
    contact = checker(model).check(INTO_TABLE[None]).contact
    assert contact is not None and contact.obstacle == "the table"
    s, e, _ = model.segments(INTO_TABLE)
    axis = (e[0] - s[0]) / np.linalg.norm(e[0] - s[0], axis=1)[:, None]
    # the lowest point: a capsule's end minus its radius, a cylinder's lowest rim point
    drop = np.where(model.capsules, 1.0, np.sqrt(1.0 - axis[:, 2] ** 2)) * model.radii
    depth = np.minimum(s[0, :, 2], e[0, :, 2]) - drop
    assert contact.link == model.names[int(np.argmin(depth))]  # the deepest volume
    assert contact.distance == pytest.approx(depth.min(), abs=1e-6)
    assert contact.point[2] == pytest.approx(0.0)
    # a lower table clears it
    assert checker(model, table=depth.min() - 0.05).check(INTO_TABLE[None]).contact is None


def test_an_edge_beside_the_forearm_is_refused_naming_the_forearm(model):
    s, e, _ = model.segments(HOME)
    f = LINKS.index("forearm_link")
    middle = (s[0, f] + e[0, f]) / 2
    axis = (e[0, f] - s[0, f]) / np.linalg.norm(e[0, f] - s[0, f])
    upper = (s[0, f - 1] + e[0, f - 1]) / 2  # the upper arm folded beside it at home
    away = middle - upper - axis * ((middle - upper) @ axis)  # square to the forearm
    away /= np.linalg.norm(away)
    # an edge along the forearm, 1 cm off its surface (radius 4 cm), on the far side
    points = middle + away * 0.05 + np.linspace(-0.02, 0.02, 5)[:, None] * axis
    contact = checker(model, points, table=None).check(HOME[None], UP).contact
    assert contact.link == "forearm_link" and contact.obstacle == "a scene point"
    assert contact.distance == pytest.approx(0.01, abs=1e-3)
    assert checker(model, points, table=None, clearance=0.005).check(HOME[None], UP).contact is None
    # the same points seen on the arm at the plan's start are the arm itself
    assert checker(model, points, table=None).check(HOME[None], HOME).contact is None


def test_a_folded_pose_collides_with_itself(model):
    contact = checker(model, table=None).check(FOLDED[None]).contact
    assert contact is not None and contact.obstacle != "the table"
    assert contact.obstacle in LINKS and contact.link in LINKS
    assert contact.distance < model.settings.self_clearance


def test_the_contact_region_near_the_tool_is_exempt_only_in_contact(model):
    _, _, tool = model.segments(HOME)
    handle = tool[0] + np.array([0.0, 0.0, -0.03])  # the object just under the tool point
    q = np.repeat(HOME[None], 5, axis=0)
    check = checker(model, handle[None], table=None)
    refused = check.check(q, UP, contact_start=None).contact
    assert refused is not None and refused.link == "bracelet_link" and refused.index == 0
    assert check.check(q, UP, contact_start=2).contact is None  # in contact from point 2 on
    far = checker(model, handle[None], table=None, contact_radius=0.02)
    assert far.check(q, UP, contact_start=2).contact is not None  # outside the radius


def test_a_subset_of_pairs_has_the_distances_of_the_full_computation(model):
    every = model.pair_distances(INTO_TABLE, 0.0)
    ids = model.table_pair_ids
    assert ids[0] == -1 and sorted(ids[1:]) == list(range(len(model.self_pairs), len(every)))
    wanted = np.array([1, ids[6], ids[7]])  # a self pair, the wrist and the bracelet to table
    subset = model.pair_distances(INTO_TABLE, 0.0, wanted)
    assert [(a, b) for a, b, *_ in subset] == [every[k][:2] for k in wanted]
    assert [b for _, b, *_ in subset[1:]] == [TABLE, TABLE]
    # coal's GJK stops at its tolerance (1e-6 m): repeated calls differ below it
    np.testing.assert_allclose([x[2] for x in subset], [every[k][2] for k in wanted], atol=1e-6)
    assert subset[1][2] < 0  # the wrist is in the table


def test_the_plan_check_finds_the_same_first_point_as_checking_every_point(model):
    s = np.linspace(0.0, 1.0, 400)[:, None]
    target = HOME + np.array([0.3, 1.2, 0.0, 0.4, 0.0, -0.5, 0.0])
    q = HOME + s * (target - HOME)
    exhaustive = dataclasses.replace(model.settings, sweep_margin=0.0)
    fast = checker(model).check(q).contact
    every = ClearanceChecker(CollisionModel(model.robot, exhaustive),
                             Obstacles(NO_POINTS, 0.0), **CHECK).check(q).contact
    assert fast is not None and every is not None
    assert (fast.index, fast.link, fast.obstacle) == (every.index, every.link, every.obstacle)
    assert fast.index > 0


def test_the_validator_refuses_a_colliding_plan_naming_link_point_and_time(model):
    s = np.linspace(0.0, 1.0, 200)[:, None]
    plan = time_parameterize(HOME + s * (INTO_TABLE - HOME), HOME)
    assert "collision" in RULES
    plan.validated()  # without the check: every other rule passes
    with pytest.raises(TrajectoryRejected) as info:
        plan.validated(clearance=PlanClearance(checker(model)))
    err = info.value
    assert err.rule == "collision" and 0 < err.point < plan.n_points
    text = str(err)
    assert "the table" in text and f"t = {plan.times[err.point]:.2f} s" in text
    assert any(name in text for name in LINKS)
    safe = time_parameterize(HOME + s * 0.1, HOME)
    assert safe.validated(clearance=PlanClearance(checker(model))).plan is safe


def test_scene_points_out_of_reach_or_on_the_table_are_dropped(model):
    points = np.array([[0.5, 0.0, 0.005], [3.0, 0.0, 0.3], [0.5, 0.0, 0.3]])
    kept = checker(model, points).points
    np.testing.assert_allclose(kept, points[2:])
    assert TABLE == "table"


def test_the_tool_fixed_volumes_do_not_move_with_the_posture(model):
    from tref6_ros.robot.collision import TOOL_FIXED

    robot = model.robot
    rng = np.random.default_rng(5)
    target = robot.fk(HOME, "tool_frame")
    branches = [robot.solve(target, robot.random_configuration(rng), "tool_frame", restarts=0)
                for _ in range(20)]
    q = np.array([b.q for b in branches if b.converged])
    assert len(q) >= 5
    start, end, _ = model.segments(q)
    spread = np.max(np.ptp(np.concatenate([start, end], axis=-1), axis=0), axis=-1)
    for name, moved in zip(model.names, spread, strict=True):
        if name in TOOL_FIXED:
            assert moved < 1e-3, name  # joint_6 sits 0.175 mm off joint_5's axis
    assert spread[model.names.index("spherical_wrist_1_link")] > 0.05  # the elbow's circle
    assert spread[model.names.index("half_arm_2_link")] > 0.05
