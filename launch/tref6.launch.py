"""Launch the TReF-6 pipeline: record, infer, ground, frame and dmp nodes with their config.

    ros2 launch tref6_ros tref6.launch.py                        # beside the Kinova driver
    ros2 launch tref6_ros tref6.launch.py bag:=bags/<demo> sim_arm:=true   # no robot, no camera

Each node gets ``share/tref6_ros/config/<node>.yaml`` (its defaults, as installed by setup.py).
Optional: ``bag:=PATH`` starts replay_node playing that rosbag2 bag (the arm and camera
stand-in), ``sim_arm:=true`` starts arm_sim_node (a simulated Gen3 behind a
joint_trajectory_controller; do not combine with the real driver), ``use_sim_time:=true``
makes every node follow /clock (which replay_node then publishes from the bag).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, LogInfo
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, NotEqualsSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

PACKAGE = "tref6_ros"
PIPELINE_NODES = ("record_node", "infer_node", "ground_node", "frame_node", "dmp_node")
"""The five pipeline executables, always started."""
OPTIONAL_NODES = ("replay_node", "arm_sim_node")
"""Started on request: replay_node with bag:=PATH, arm_sim_node with sim_arm:=true."""


def _config(name):
    """The installed config file of ``name`` as a one-element list, or [] if none is installed."""
    path = os.path.join(get_package_share_directory(PACKAGE), "config", f"{name}.yaml")
    return [path] if os.path.isfile(path) else []


def _node(name, overrides, condition=None):
    """A Node action for executable ``name`` with its config file, then ``overrides``."""
    return Node(
        package=PACKAGE,
        executable=name,
        name=name,
        output="screen",
        emulate_tty=True,
        parameters=[*_config(name), overrides],
        condition=condition,
    )


def generate_launch_description():
    """The launch description: arguments, the five pipeline nodes, the optional stand-ins."""
    bag = LaunchConfiguration("bag")
    use_sim_time = ParameterValue(LaunchConfiguration("use_sim_time"), value_type=bool)
    arguments = [
        DeclareLaunchArgument("bag", default_value="",
                              description="rosbag2 bag for replay_node to play ('' = no replay)"),
        DeclareLaunchArgument("rate", default_value="1.0",
                              description="replay speed factor (1 real time, 0 fastest)"),
        DeclareLaunchArgument("loop", default_value="false", choices=["true", "false"],
                              description="replay the bag in a loop"),
        DeclareLaunchArgument("sim_arm", default_value="false", choices=["true", "false"],
                              description="start arm_sim_node, a simulated arm + JTC"),
        DeclareLaunchArgument("arm_pose", default_value="home",
                              choices=["home", "retract", "zero"],
                              description="start-up pose of the simulated arm"),
        DeclareLaunchArgument("use_sim_time", default_value="false", choices=["true", "false"],
                              description="every node follows /clock (published by replay_node)"),
    ]
    missing = [LogInfo(msg=f"{PACKAGE}: no config/{name}.yaml installed; {name} starts with "
                           "its built-in defaults")
               for name in (*PIPELINE_NODES, *OPTIONAL_NODES) if not _config(name)]
    pipeline = [_node(name, {"use_sim_time": use_sim_time}) for name in PIPELINE_NODES]
    replay = _node(
        "replay_node",
        {
            "use_sim_time": False,  # the source of /clock runs on wall time
            "bag_path": ParameterValue(bag, value_type=str),
            "rate": ParameterValue(LaunchConfiguration("rate"), value_type=float),
            "loop": ParameterValue(LaunchConfiguration("loop"), value_type=bool),
            "publish_clock": use_sim_time,
        },
        condition=IfCondition(NotEqualsSubstitution(bag, "")),
    )
    arm = _node(
        "arm_sim_node",
        {
            "use_sim_time": use_sim_time,
            "initial_pose": ParameterValue(LaunchConfiguration("arm_pose"), value_type=str),
        },
        condition=IfCondition(LaunchConfiguration("sim_arm")),
    )
    return LaunchDescription([*arguments, *missing, *pipeline, replay, arm])
