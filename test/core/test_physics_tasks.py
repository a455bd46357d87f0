"""The task objects of the physical world and their physics judges (issue 15)."""

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from tref6_ros.perception.mounting import fixed_camera
from tref6_ros.sim.physics.environment import environment_fragment
from tref6_ros.sim.physics.fragment import Contact, MjcfFragment, TaskState, compose
from tref6_ros.sim.physics.judges import (
    classify_failure,
    judge,
    judge_door,
    judge_peg,
    judge_wiping,
)
from tref6_ros.sim.physics.tasks import TASKS, make_task
from tref6_ros.sim.physics.tasks.base import load_physics
from tref6_ros.sim.physics.tasks.family import randomised_variant, randomised_variants
from tref6_ros.sim.scenes import list_variations, make_scene
from tref6_ros.sim.scenes.layout import load_config, rotation_about
from tref6_ros.sim.scenes.mujoco_render import camera_xml

CFG = load_config()
MM = 1e-3


#: Elliptic friction cones with a high impedance ratio: MuJoCo's advice for grasping. With the
#: default pyramidal cones a brush held by its pads creeps out of them under a steady press.
GRASP_OPTION = ('<option timestep="0.002" integrator="implicitfast" cone="elliptic" '
                'impratio="10"/>')


def world(task, *extra, option=None):
    parts = [environment_fragment(CFG), task.fragment, *extra]
    model = mujoco.MjModel.from_xml_string(compose(parts) if option is None
                                           else compose(parts, option=option))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def run(task, model, data, seconds, control=None, every=5):
    """Step for ``seconds``, calling ``control(t)`` first; the task's states every few steps."""
    states = []
    steps = int(round(seconds / model.opt.timestep))
    for k in range(steps):
        if control is not None:
            control(data.time)
        mujoco.mj_step(model, data)
        if k % every == 0 or k == steps - 1:
            states.append(task.state(model, data))
    return states


def test_the_36_variations_compile_and_report_their_state():
    names = {t: list_variations(t) for t in TASKS}
    assert sum(len(v) for v in names.values()) == 36
    for task, variations in names.items():
        for variation in [*variations, "demo"]:
            t = make_task(task, variation)
            model, data = world(t)
            state = t.state(model, data)
            assert all(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b) >= 0
                       for b in t.bodies)
            assert all(model.geom(g).name.startswith(f"{task}_")
                       for g in range(model.ngeom) if not model.geom(g).name.startswith("env_"))
            # At rest only the free objects (peg object, brush) touch, and only the table.
            for c in state.contacts:
                assert {c.geom1, c.geom2} & set(t.truth.moving_geoms), c
                assert "env_table" in (c.geom1, c.geom2), c
            assert set(state.joints) == set(t.joints)


def _corners(model, data, name):
    size = model.geom(name).size
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    R = data.geom(name).xmat.reshape(3, 3)
    return data.geom(name).xpos + (signs * size) @ R.T


def _near_mesh(points, part):
    """Largest distance (m) from a point to the nearest vertex of the open3d part's mesh."""
    vertices = np.asarray(part.mesh.vertices)
    d = np.linalg.norm(points[:, None, :] - vertices[None], axis=2).min(axis=1)
    return float(d.max())


PAIRS = {  # physics box geom -> the open3d part it stands for
    "door": {"door_cabinet_box": "cabinet", "door_panel": "door", "door_tape": "seam",
             "door_handle_bar": "handle", "door_handle_post_0": "handle",
             "door_handle_post_1": "handle", "door_plinth": "plinth"},
    "wiping": {"wiping_board_box": "board", "wiping_brush_felt": "brush_felt",
               "wiping_brush_block": "brush"},
    "peg": {},
}


@pytest.mark.parametrize("task", sorted(TASKS))
def test_physics_geometry_is_the_open3d_scenes(task):
    module = __import__("tref6_ros.sim.scenes.tasks", fromlist=[task]).__dict__[task]
    for variation in [*list_variations(task), "demo"]:
        t = make_task(task, variation, seed=3, jitter=0.02)
        parts, scene = module.build(CFG, variation, np.random.default_rng([3, 0]), jitter=0.02)
        model, data = world(t)
        by_name = {}
        for p in parts:
            by_name.setdefault(p.name, []).append(p)
        for geom, part in PAIRS[task].items():
            if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, geom) < 0:
                assert part not in by_name  # only raised cabinets have a plinth
                continue
            assert _near_mesh(_corners(model, data, geom), by_name[part][0]) < MM, (variation,
                                                                                    geom)
        if task == "door":
            anchor, axis = data.xanchor[0], data.xaxis[0]
            assert scene.constraint.distance(anchor[None])[0] < MM
            assert axis @ scene.constraint.vector == pytest.approx(1.0, abs=1e-9)
            bar = data.geom("door_handle_bar")
            front = bar.xpos + t.truth.normal * model.geom("door_handle_bar").size[0]
            assert np.linalg.norm(front - scene.interaction_point) < MM
        elif task == "peg":
            rod = data.geom("peg_rod")
            top = rod.xpos + np.array([0, 0, model.geom("peg_rod").size[1]])
            assert np.linalg.norm(top - scene.influence_point) < MM
            assert model.geom("peg_rod").size[0] == pytest.approx(CFG["peg"]["rod"]["radius"])
            lo, hi = (np.asarray(x) for x in (by_name["rod"][0].mesh.get_min_bound(),
                                              by_name["rod"][0].mesh.get_max_bound()))
            assert np.allclose((lo + hi) / 2, rod.xpos, atol=MM)
        else:
            stain = data.geom("wiping_stain")
            n = t.truth.board_axes[2]
            surface = stain.xpos - n * model.geom("wiping_stain").size[1]
            assert np.linalg.norm(surface - scene.constraint.point) < MM
            rim = t.truth.stain_points()
            assert np.allclose(scene.constraint.distance(rim), 0.0, atol=1e-9)  # on the board
            radius = scene.params["stain_radius"]
            assert np.allclose(np.linalg.norm(rim - surface, axis=1), radius, atol=1e-9)
            assert t.truth.stain_area == pytest.approx(np.pi * radius**2, rel=0.002)


@pytest.mark.parametrize(("task", "variation"), [("door", "hinge_right-left_angled"),
                                              ("door", "hinge_bottom-frontal"),
                                              ("peg", "blue_cap-purple_rod"),
                                              ("wiping", "black_stain-tilt_30")])
def test_the_physical_world_has_the_open3d_scenes_depth(task, variation):
    """MuJoCo's depth of the physics model from the fixed camera is the raycaster's."""
    camera = fixed_camera().resized(320, 240)
    scene = make_scene(task, variation, noise=False, camera=camera)
    model, data = world(make_task(task, variation),
                        MjcfFragment("camera", worldbody=camera_xml(camera)))
    renderer = mujoco.Renderer(model, camera.height, camera.width)
    try:
        renderer.enable_depth_rendering()
        renderer.update_scene(data, camera="rgbd")
        depth = renderer.render().copy()
    finally:
        renderer.close()
    seen = np.isfinite(scene.exact_depth)
    error = np.abs(depth - scene.exact_depth)
    assert np.median(error[seen]) < 0.1 * MM
    for name in set(scene.truth.labels.values()) - {"object", "brush_felt"}:
        # the peg object has its hole here; the felt is a strip a pixel or two high
        mask = scene.truth.mask(name) & seen
        if mask.sum() >= 50:
            assert np.percentile(error[mask], 95) < MM, name


# --- door -------------------------------------------------------------------------------------

def _drive_door(variation, degrees, seconds=2.0):
    """Open the door by a mocap hand connected to its handle, along the hinge's arc."""
    t = make_task("door", variation)
    h = t.truth.handle_point
    rig = MjcfFragment(
        "rig", worldbody=f'<body name="rig_hand" mocap="true" pos="{h[0]} {h[1]} {h[2]}"/>',
        equality='<connect name="rig_grip" body1="rig_hand" body2="door_door" anchor="0 0 0"/>')
    model, data = world(t, rig)
    target = np.deg2rad(degrees)

    def control(time):
        T = rotation_about(t.truth.axis_point, t.truth.axis_dir, target * min(time / seconds, 1))
        data.mocap_pos[0] = T[:3, :3] @ h + T[:3, 3]

    return t, run(t, model, data, seconds + 0.5, control)


@pytest.mark.parametrize("variation", ["hinge_right-frontal", "hinge_bottom-left_angled",
                                       "hinge_top-right_angled"])
def test_a_scripted_opening_reaches_its_angle_and_the_judge_says_so(variation):
    t, states = _drive_door(variation, 70.0)
    angle = np.rad2deg(states[-1].joints["door_hinge"])
    assert angle == pytest.approx(70.0, abs=1.0)
    outcome = judge(t.truth, states)
    assert outcome.success, outcome.reason
    assert outcome.measures["max_angle_deg"] >= 60.0


def test_a_motion_that_stops_at_30_deg_fails_with_its_reason():
    t, states = _drive_door("hinge_left-frontal", 30.0)
    outcome = judge_door(t.truth, states)
    assert not outcome.success and outcome.failure == "not_achieved"
    assert outcome.measures["max_angle_deg"] == pytest.approx(30.0, abs=1.0)
    assert "short of 60 deg" in outcome.reason


def _push_door(push):
    """The hinge angle (deg) after 1 s of ``push`` (N) at the handle, about the hinge axis."""
    t = make_task("door", "hinge_right-frontal")
    model, data = world(t)
    torque = push * t.truth.scene.params["handle_radius"] * t.truth.axis_dir
    data.xfrc_applied[model.body("door_door").id, 3:] = torque
    return np.rad2deg(run(t, model, data, 1.0)[-1].joints["door_hinge"])


def test_the_hinge_resists_a_push_below_its_friction_and_yields_to_a_firm_one():
    # 0.5 N x 0.3 m is below the hinge's 0.3 N m friction loss; 5 N is well above it.
    assert _push_door(0.5) < 0.5
    assert _push_door(5.0) > 20.0


@pytest.mark.parametrize("hinge", ["bottom", "top"])
def test_a_flap_door_left_half_open_stays_there(hinge):
    t = make_task("door", f"hinge_{hinge}-frontal")
    model, data = world(t)
    data.joint("door_hinge").qpos[0] = np.deg2rad(45.0)
    angle = np.rad2deg(run(t, model, data, 1.0)[-1].joints["door_hinge"])
    assert angle == pytest.approx(45.0, abs=0.5)  # its stay carries it, its friction holds it


# --- peg --------------------------------------------------------------------------------------

def _drop(variation, offset, tilt_deg=0.0):
    """Release the object 3 cm above the rod's top, ``offset`` (m) beside its axis and tilted
    by ``tilt_deg`` about x.
    """
    t = make_task("peg", variation)
    model, data = world(t)
    top, rest = t.truth.rod_top, t.truth.object_rest
    data.qpos[:3] = [top[0] + offset, top[1] - offset, top[2] + rest[2] + 0.03]
    q = Rotation.from_euler("x", tilt_deg, degrees=True).as_quat()
    data.qpos[3:7] = [q[3], q[0], q[1], q[2]]
    mujoco.mj_forward(model, data)
    return t, run(t, model, data, 2.5, every=10)


@pytest.mark.parametrize("variation", ["red_cube-blue_rod", "blue_cap-yellow_rod",
                                       "green_ring-purple_rod"])
@pytest.mark.parametrize(("offset", "tilt"), [(0.0, 0.0), (0.003, 10.0)])
def test_a_peg_object_released_above_the_rod_lands_on_it(variation, offset, tilt):
    t, states = _drop(variation, offset, tilt)
    outcome = judge_peg(t.truth, states, released_at=0.0)
    assert outcome.success, outcome.reason
    z = states[-1].poses["peg_object"][0][2]
    base = CFG["peg"]["rod"]["base_height"]
    assert z == pytest.approx(base + t.truth.object_rest[2], abs=2 * MM)  # on the rod's base
    assert outcome.measures["speed_mps"] < 0.01
    assert outcome.measures["off_axis_m"] <= t.truth.hole_radius - t.truth.rod_radius + MM


def test_distractor_rods_stand_where_the_open3d_scene_has_them():
    t = make_task("peg", "blue_cap-green_rod", seed=2, jitter=0.03, distractors=True)
    parts, _ = __import__("tref6_ros.sim.scenes.tasks.peg", fromlist=["build"]).build(
        CFG, "blue_cap-green_rod", np.random.default_rng([2, 0]), jitter=0.03, distractors=True)
    model, data = world(t)
    rods = [p for p in parts if p.name.startswith("rod_") and not p.name.endswith("_base")]
    assert len(rods) == 4
    for part in rods:
        centre = part.mesh.get_axis_aligned_bounding_box().get_center()
        assert np.allclose(data.geom(f"peg_{part.name}").xpos, centre, atol=MM)
    assert len(t.truth.fixed_geoms) == 10  # five rods, five bases


def test_a_peg_object_released_beside_the_rod_misses_it():
    t, states = _drop("red_cube-green_rod", 0.06)
    outcome = judge_peg(t.truth, states, released_at=0.0)
    assert not outcome.success and outcome.failure == "not_achieved"
    assert "off the rod's axis" in outcome.reason
    assert outcome.measures["off_axis_m"] > 0.04


# --- wiping -----------------------------------------------------------------------------------

def _stroke(variation, across, press=0.004, seconds=2.0):
    """Press the brush ``press`` (m) past the board's surface by a mocap hand (a soft weld)
    and stroke it up the slope through the stain, ``across`` (m) beside its centre.
    """
    t = make_task("wiping", variation)
    u, w, n = t.truth.board_axes
    q = Rotation.from_matrix(np.column_stack([u, w, n])).as_quat()
    wxyz = f"{q[3]} {q[0]} {q[1]} {q[2]}"
    centre = t.truth.stain_centre + w * across
    start = centre - u * 0.08 + n * 0.01
    rig = MjcfFragment(
        "rig", worldbody=f'<body name="rig_hand" mocap="true" pos="{" ".join(map(str, start))}" '
                         f'quat="{wxyz}"/>',
        equality='<weld name="rig_hold" body1="rig_hand" body2="wiping_brush" '
                 'relpose="0 0 0 1 0 0 0" solref="-2000 -100"/>')
    model, data = world(t, rig)
    data.qpos[:3] = start
    data.qpos[3:7] = [q[3], q[0], q[1], q[2]]
    mujoco.mj_forward(model, data)

    def control(time):
        down = min(time / 0.3, 1.0)
        along = -0.08 + 0.16 * np.clip((time - 0.3) / (seconds - 0.3), 0.0, 1.0)
        data.mocap_pos[0] = centre + u * along + n * (0.01 * (1 - down) - press * down)

    return t, run(t, model, data, seconds + 0.2, control)


@pytest.mark.parametrize("variation", ["blue_stain-tilt_30", "red_stain-tilt_90"])
def test_a_brush_pressed_on_a_tilted_board_senses_its_force_and_sweeps_the_stain(variation):
    t, states = _stroke(variation, 0.0)
    n = t.truth.board_axes[2]
    pressed = [s for s in states if s.time > 0.5]
    force = np.array([s.forces["wiping_contact"] @ n for s in pressed])
    touch = np.array([s.forces["wiping_touch"][0] for s in pressed])
    assert np.all((force > 1.0) & (force < 20.0)), (force.min(), force.max())
    assert np.allclose(touch, force, rtol=0.05, atol=0.2)  # the touch sensor agrees
    compression = np.array([s.joints["wiping_felt_press"] for s in pressed])
    stiffness = load_physics()["wiping"]["felt_stiffness"]
    # The felt's spring carries the press: compression = force / stiffness, within the felt's
    # own weight and the spring's damping while the force changes.
    assert np.median(np.abs(compression * stiffness - force)) < 0.5
    outcome = judge_wiping(t.truth, states)
    # The 5 cm wide felt drawn through the middle of a 5.6 cm stain covers the band
    # |w| <= 2.5 cm of the disc: (2 / pi R^2) (a sqrt(R^2 - a^2) + R^2 asin(a / R)).
    R, a = CFG["wiping"]["stain"]["radius"], CFG["wiping"]["brush"]["size"][1] / 2
    band = 2 / (np.pi * R**2) * (a * np.sqrt(R**2 - a**2) + R**2 * np.arcsin(a / R))
    assert outcome.measures["swept_fraction"] == pytest.approx(band, abs=0.02)
    assert outcome.measures["force_fraction"] >= 0.9
    assert outcome.success, outcome.reason


def test_a_stroke_beside_the_stain_sweeps_too_little_of_it():
    t, states = _stroke("black_stain-tilt_45", 0.04)
    outcome = judge_wiping(t.truth, states)
    assert not outcome.success and outcome.failure == "not_achieved"
    assert outcome.measures["swept_fraction"] < 0.3
    assert outcome.measures["force_fraction"] >= 0.9  # it pressed well, on the wrong place


def test_pressing_too_hard_is_out_of_the_force_range():
    t, states = _stroke("blue_stain-tilt_45", 0.0, press=0.02)
    outcome = judge_wiping(t.truth, states)
    assert not outcome.success
    assert outcome.measures["max_force_n"] > 20.0 and outcome.measures["force_fraction"] < 0.9


# --- a two-finger hand: grasps held by friction ---------------------------------------------

def wxyz(R):
    q = Rotation.from_matrix(R).as_quat()
    return np.array([q[3], q[0], q[1], q[2]])


def hand_fragment(pos, R, opening):
    """A two-finger hand at ``pos`` with axes ``R`` (fingers closing along its x, ``opening``
    (m) between the pads), a free body welded to the mocap body ``rig_target``: it moves
    through its own degrees of freedom, so its pads' friction acts (a mocap body is moved
    by placing it, which contact friction does not resist). ``ctrl`` squeezes (N per finger).
    """
    q, p = " ".join(map(str, wxyz(R))), " ".join(map(str, pos))
    fingers = "".join(
        f'<body name="rig_finger{k}" pos="{s * (opening / 2 + 0.004)} 0 0">'
        f'<joint name="rig_slide{k}" type="slide" axis="{s} 0 0" range="-0.03 0.02" '
        f'damping="30"/><geom name="rig_pad{k}" type="box" size="0.004 0.01 0.01" mass="0.05" '
        'friction="1 0.01 0.0001" condim="4"/></body>' for k, s in enumerate((-1, 1)))
    return MjcfFragment(
        "rig",
        worldbody=(f'<body name="rig_target" mocap="true" pos="{p}" quat="{q}"/>'
                   f'<body name="rig_hand" pos="{p}" quat="{q}"><freejoint/>'
                   '<geom name="rig_palm" type="sphere" size="0.005" mass="0.5" contype="0" '
                   f'conaffinity="0"/>{fingers}</body>'),
        actuator="".join(f'<motor name="rig_squeeze{k}" joint="rig_slide{k}" gear="-1"/>'
                         for k in range(2)),
        equality='<weld name="rig_hold" body1="rig_target" body2="rig_hand"/>')


def _pinch_door(squeeze, degrees=70.0, seconds=2.0):
    """Pinch the handle's bar across its width and draw the hand along the hinge's arc."""
    t = make_task("door", "hinge_right-frontal")
    tr = t.truth
    bar = tr.handle_point - tr.normal * CFG["door"]["handle"]["bar"] / 2
    R0 = np.column_stack([np.cross(tr.normal, tr.axis_dir), -tr.axis_dir, tr.normal])
    model, data = world(t, hand_fragment(bar, R0, CFG["door"]["handle"]["bar"] + 0.001))

    def control(time):
        data.ctrl[:] = squeeze
        s = np.clip((time - 0.3) / seconds, 0.0, 1.0)
        T = rotation_about(tr.axis_point, tr.axis_dir, np.deg2rad(degrees) * s * s * (3 - 2 * s))
        data.mocap_pos[0] = T[:3, :3] @ bar + T[:3, 3]
        data.mocap_quat[0] = wxyz(T[:3, :3] @ R0)

    return t, run(t, model, data, seconds + 0.8, control)


def test_a_handle_pinched_by_two_fingers_opens_the_door_by_friction():
    t, states = _pinch_door(2.0)
    outcome = judge(t.truth, states, released_at=states[-1].time + 1.0)
    assert outcome.success, outcome.reason
    assert outcome.measures["max_angle_deg"] > 65.0


def test_a_pinch_too_weak_for_the_hinge_slips_off_the_handle():
    t, states = _pinch_door(0.3)  # 0.6 N of friction against the hinge's 1 N at the handle
    outcome = judge(t.truth, states, released_at=states[-1].time + 1.0)
    assert not outcome.success and outcome.failure == "slip", outcome.reason
    assert outcome.measures["max_angle_deg"] < 5.0


def _pick_and_place(variation, squeeze, beside=0.0, release=2.6):
    """Pinch the object, lift it, carry it 2 cm over the rod's top (or ``beside`` it), open."""
    t = make_task("peg", variation)
    tr = t.truth
    start = tr.object_rest.copy()
    spec = CFG["peg"]["objects"][tr.scene.params["object"]]
    width = float(spec["size"]) if "size" in spec else 2 * float(spec["radius"])
    model, data = world(t, hand_fragment(start, np.eye(3), width + 0.002))
    above = tr.rod_top + np.array([beside, 0.0, start[2] + 0.02])
    lift = np.array([*start[:2], above[2]])

    def control(time):
        data.ctrl[:] = squeeze if time < release else -5.0
        path = start + (lift - start) * np.clip((time - 0.3) / 0.7, 0.0, 1.0)
        data.mocap_pos[0] = path + (above - lift) * np.clip(time - 1.0, 0.0, 1.0)

    return t, run(t, model, data, release + 0.9, control)


@pytest.mark.parametrize("variation", ["red_cube-red_rod", "blue_cap-blue_rod",
                                       "green_ring-yellow_rod"])
def test_a_peg_object_picked_up_carried_and_released_over_the_rod_lands_on_it(variation):
    t, states = _pick_and_place(variation, 10.0)
    carried = max(s.poses["peg_object"][0][2] for s in states)
    assert carried > t.truth.rod_top[2]  # it was lifted above the rod
    outcome = judge_peg(t.truth, states, released_at=2.6)
    assert outcome.success, outcome.reason
    _, beside = _pick_and_place(variation, 10.0, beside=0.06)
    assert judge_peg(t.truth, beside, released_at=2.6).failure == "not_achieved"


def test_an_object_that_slips_from_the_fingers_before_the_release_is_a_slip():
    t, states = _pick_and_place("red_cube-red_rod", 0.1)  # 0.2 N of friction, 0.3 N of cube
    outcome = judge_peg(t.truth, states, released_at=2.6)
    assert outcome.failure == "slip", outcome.reason


def test_a_brush_held_by_the_fingers_wipes_the_stain():
    """Pick the brush up by its block, turn it onto the tilted board, press and stroke."""
    t = make_task("wiping", "blue_stain-tilt_30")
    u, w, n = t.truth.board_axes
    (_, ly, lz), felt = CFG["wiping"]["brush"]["size"], CFG["wiping"]["brush"]["felt"]
    start = np.array([*t.truth.scene.params["brush_xy"], felt + lz / 2])  # the block's middle
    R_table = np.column_stack([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    R_board = np.column_stack([w, -u, n])  # the brush's x up the slope, its z the normal
    turn = Slerp([0.0, 1.0], Rotation.from_matrix([R_table, R_board]))
    lifted = start + np.array([0.0, 0.0, 0.15])
    approach = t.truth.stain_centre - u * 0.08 + n * (felt + lz / 2 + 0.02)
    pressed = approach - n * 0.024  # 4 mm past the board's surface
    model, data = world(t, hand_fragment(start, R_table, ly + 0.002), option=GRASP_OPTION)

    def control(time):
        data.ctrl[:] = 20.0
        if time < 1.0:
            p, R = start + (lifted - start) * max(time - 0.4, 0.0) / 0.6, R_table
        elif time < 2.0:
            p, R = lifted + (approach - lifted) * (time - 1.0), turn(time - 1.0).as_matrix()
        else:
            p = approach + (pressed - approach) * min((time - 2.0) / 0.4, 1.0)
            p, R = p + u * 0.16 * np.clip((time - 2.4) / 1.6, 0.0, 1.0), R_board
        data.mocap_pos[0], data.mocap_quat[0] = p, wxyz(R)

    states = run(t, model, data, 4.2, control)
    outcome = judge_wiping(t.truth, states)
    assert outcome.success, outcome.reason
    assert outcome.measures["swept_fraction"] > 0.9


# --- failure reasons --------------------------------------------------------------------------

def test_a_foreign_body_on_the_cabinet_is_a_collision():
    t = make_task("door", "hinge_right-frontal")
    top = t.truth.axis_point.copy()
    top[2] = CFG["door"]["cabinet"]["height"] + 0.05
    top[:2] -= t.truth.normal[:2] * 0.15  # above the cabinet's middle
    probe = MjcfFragment("probe", worldbody=f'<body name="forearm" pos="{" ".join(map(str, top))}">'
                         '<freejoint/><geom name="forearm_link" type="box" size="0.03 0.03 0.03"'
                         ' mass="1"/></body>')
    model, data = world(t, probe)
    states = run(t, model, data, 1.0)
    kind, reason = classify_failure(t.truth, states)
    assert kind == "collision" and "forearm_link touched door_cabinet_box" in reason
    outcome = judge(t.truth, states)
    assert outcome.failure == "collision" and not outcome.success


def _state(time, *contacts):
    return TaskState(time=time, joints={"door_hinge": 0.2}, contacts=tuple(contacts))


def test_a_handle_lost_before_the_release_is_a_slip_and_the_table_is_no_collision():
    t = make_task("door", "hinge_left-frontal")
    held = Contact("right_finger_pad", "door_handle_bar", 4.0)
    table = Contact("env_table", "door_cabinet_box", 30.0)
    states = [_state(0.01 * k, held, table) for k in range(50)]
    states += [_state(0.5 + 0.01 * k, table) for k in range(50)]
    kind, reason = classify_failure(t.truth, states, released_at=1.2)
    assert kind == "slip" and "at 0.50 s" in reason
    assert classify_failure(t.truth, states, released_at=0.52) is None  # let go on purpose
    assert classify_failure(t.truth, states) is None
    outcome = judge_door(t.truth, states, released_at=1.2)
    assert outcome.failure == "slip" and "short of 60 deg" in outcome.reason


# --- the randomised family --------------------------------------------------------------------

def test_the_randomised_family_is_deterministic_and_its_splits_differ():
    a, b = randomised_variant("door", 4, "tuning"), randomised_variant("door", 4, "tuning")
    assert a.params == b.params and a.variation == b.variation
    assert randomised_variant("door", 4, "held-out").params != a.params
    with pytest.raises(ValueError, match="split"):
        randomised_variant("door", 0, "nope")


@pytest.mark.parametrize("task", sorted(TASKS))
def test_randomised_variants_compile_and_match_their_open3d_scene(task):
    variants = randomised_variants(task, 20, "tuning") + randomised_variants(task, 5,
                                                                             "held-out-wide")
    assert len({str(v.params) for v in variants}) == len(variants)
    for v in variants:
        t = v.physics_task()
        model = mujoco.MjModel.from_xml_string(compose([environment_fragment(v.cfg),
                                                        t.fragment]))
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        _, scene = v.scene_parts()
        if task == "door":
            assert scene.constraint.distance(data.xanchor[0][None])[0] < MM
        elif task == "peg":
            rod = data.geom("peg_rod")
            top = rod.xpos + np.array([0, 0, model.geom("peg_rod").size[1]])
            assert np.linalg.norm(top - scene.influence_point) < MM
            assert t.truth.hole_radius > t.truth.rod_radius + 2 * MM
        else:
            assert np.linalg.norm(t.truth.stain_centre - scene.constraint.point) < MM
