"""ament_python build of tref6_ros: the core library, msg_adapters and the node executables.

Each node's params file ``share/tref6_ros/config/<node>.yaml`` is generated here from its
schema ``config/schema/<node>.yaml`` (by the ROS-free :mod:`tref6_ros.parameters`).
"""

import sys
from glob import glob
from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = "tref6_ros"
HERE = Path(__file__).resolve().parent
PARAMS_DIR = "build/params"
"""Where the generated params files are written, relative to this file (not kept in git)."""

NODES = [
    "infer_node",
    "replay_node",
    "record_node",
    "frame_node",
    "arm_sim_node",
    "mujoco_sim_node",
    "dmp_node",
    "ground_node",
]

TOOLS = {
    "tref6-bench": "tref6_ros.benchmarks.__main__:main",
    "tref6-make-bags": "tref6_ros.tools.make_bags:main",
    "tref6-make-physics-bags": "tref6_ros.tools.physics_bags:main",
    "tref6-demo": "tref6_ros.system.demo:main",
}



def bag_data_files() -> list[tuple[str, list[str]]]:
    """The shipped bags (``bags/<name>/``, about 26 MB) for ``share/tref6_ros/bags/<name>``.

    ``ros2 launch tref6_ros tref6.launch.py mode:=demo bag:=door_demo_fixed`` finds them there
    by name (:func:`tref6_ros.launch_modes.resolve_bag`).
    """
    return [(f"share/{PACKAGE}/bags/{folder.name}",
             sorted(str(f.relative_to(HERE)) for f in folder.iterdir() if f.is_file()))
            for folder in sorted((HERE / "bags").glob("*/"))
            if (folder / "metadata.yaml").is_file()]


def params_files() -> list[str]:
    """Write ``build/params/<node>.yaml`` from each node's schema; their paths for data_files."""
    sys.path.insert(0, str(HERE))
    from tref6_ros.parameters import write_params_files

    written = write_params_files(NODES, HERE / PARAMS_DIR)
    return [str(Path(p).relative_to(HERE)) for p in written]


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=[PACKAGE, f"{PACKAGE}.*", "msg_adapters", "msg_adapters.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", sorted(glob("config/*.yaml") + glob("config/*.urdf")
                                          + glob("config/*.xml")) + params_files()),
        (f"share/{PACKAGE}/config/schema", sorted(glob("config/schema/*.yaml"))),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
        (f"share/{PACKAGE}/bags", ["bags/README.md"]),
        *bag_data_files(),
    ],
    package_data={PACKAGE: ["py.typed"]},
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="tref6_ros developers",
    maintainer_email="tref6-ros@example.org",
    description="TReF-6 one-shot skill transfer for the Kinova Gen3 on ROS 2 Jazzy.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [f"{n} = {PACKAGE}.nodes.{n}:main" for n in NODES]
        + [f"{name} = {target}" for name, target in TOOLS.items()],
    },
)
