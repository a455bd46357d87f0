"""MJCF fragments compose into one model that MuJoCo compiles."""

import mujoco
import pytest

from tref6_ros.sim.physics.fragment import MjcfFragment, compose


def test_fragments_compose_into_one_model():
    floor = MjcfFragment("floor", worldbody='<geom name="floor" type="plane" size="1 1 0.1"/>')
    box = MjcfFragment(
        "box",
        asset='<material name="box_red" rgba="1 0 0 1"/>',
        worldbody='<body name="box" pos="0 0 0.5"><freejoint/>'
                  '<geom name="box_geom" type="box" size="0.05 0.05 0.05" material="box_red"/>'
                  '</body>',
        sensor='<framepos name="box_pos" objtype="body" objname="box"/>',
    )
    model = mujoco.MjModel.from_xml_string(compose([floor, box]))
    data = mujoco.MjData(model)
    for _ in range(1000):  # 2 s: the box falls and comes to rest on the floor
        mujoco.mj_step(model, data)
    assert model.ngeom == 2 and model.nsensor == 1
    assert data.sensordata[2] == pytest.approx(0.05, abs=2e-3)


def test_duplicate_fragment_names_are_refused():
    with pytest.raises(ValueError, match="unique"):
        compose([MjcfFragment("a"), MjcfFragment("a")])
