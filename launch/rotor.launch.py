"""One rotor as several node processes, for installations with ``ros2 launch``.

    ros2 launch bearingless_ros rotor.launch.py processes:=2 config_file:=<model.yaml> [params_file:=<file>]

The same processes as ``bearingless-rotor rotor`` (bearingless_ros/ros/launcher.py): the model's
blades dealt into ``processes`` disjoint sets of consecutive blades, one ``rotor_node_<i>`` each
(``blades`` parameter), and with more than one the summing node ``rotor_sums``; all share
``start_time`` (simulated time 0, ``start_delay`` s from the launch).  Any of them ending ends the
launch (``Shutdown``), which stops the others with SIGINT: each finishes its recording.  With
``record_path`` in the params file every node process records there; give each its own file
with ``bearingless-rotor rotor``, which names them ``<name>.p<i>.mcap``.
"""
import time

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def _processes(context):
    from bearingless_ros.configuration.model_config import load_config
    from bearingless_ros.configuration.shipped import default_model_file
    from bearingless_ros.ros.launcher import blade_sets

    processes = int(LaunchConfiguration("processes").perform(context))
    config = LaunchConfiguration("config_file").perform(context) or str(default_model_file())
    params_file = LaunchConfiguration("params_file").perform(context)
    start = time.time() + float(LaunchConfiguration("start_delay").perform(context))
    sets = blade_sets(load_config(config).n_blades, processes)
    files = [params_file] if params_file else []
    actions = []
    for i, blades in enumerate(sets):
        own = {"config_file": config, "blades": list(blades)}
        if processes > 1:
            own["start_time"] = start
        actions.append(Node(package="bearingless_ros", executable="rotor_node",
                            name="rotor_node" if processes == 1 else f"rotor_node_{i}",
                            parameters=[*files, own], output="screen", on_exit=Shutdown()))
    if processes > 1:
        actions.append(Node(package="bearingless_ros", executable="rotor_sums", name="rotor_sums",
                            parameters=[{"config_file": config}], output="screen", on_exit=Shutdown()))
    return actions


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("processes", default_value="2", description="node processes (1 .. the rotor's blades)"),
        DeclareLaunchArgument("config_file", default_value="", description="model YAML; empty = the shipped one"),
        DeclareLaunchArgument("params_file", default_value="", description="node parameters (e.g. rotor_node.yaml)"),
        DeclareLaunchArgument("start_delay", default_value="8.0",
                              description="wall s from the launch to simulated time 0 (start_time)"),
        OpaqueFunction(function=_processes),
    ])
