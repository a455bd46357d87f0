"""A recorded motion posed again in the physical world, rendered and written as a GIF."""

from __future__ import annotations

import numpy as np
from PIL import Image

from tref6_ros.perception.mounting import fixed_camera
from tref6_ros.robot.model import NAMED_POSES
from tref6_ros.sim.physics.playback import playback_frames, write_gif
from tref6_ros.sim.physics.tasks import make_task
from tref6_ros.sim.physics.world import FIXED_CAMERA, PhysicsWorld


def test_a_playback_shows_the_recorded_door_swinging_and_is_written_as_a_gif(tmp_path):
    home = np.asarray(NAMED_POSES["home"], dtype=float)
    times = np.array([0.0, 1.0])
    arm = np.vstack([home, home])
    hinge = (times, np.radians([0.0, 80.0]))
    with PhysicsWorld([make_task("door")], fixed_camera=fixed_camera(),
                      wrist_intrinsics=None) as world:
        frames = playback_frames(world, times, arm, camera=FIXED_CAMERA,
                                 joints={"door_hinge": hinge}, fps=2.0)
        assert np.degrees(world.data.joint("door_hinge").qpos[0]) > 79.0  # posed, not stepped
        assert world.data.time == 0.0
    assert len(frames) == 3 and frames[0].shape == (240, 320, 3)
    changed = np.abs(frames[-1].astype(int) - frames[0].astype(int)).max(axis=2) > 30
    assert changed.mean() > 0.01  # the door swung open in view
    path = write_gif(frames, tmp_path / "run.gif", fps=2.0)
    with Image.open(path) as gif:
        assert gif.n_frames == 3 and gif.size == (320, 240)
