"""Launch description for ``ros2 launch``: the Cartesian LQ controller, and optionally the arm.

    ros2 launch $(cartesian-lq ros launch-file) arm:=ur5 sim:=true
    ros2 launch $(cartesian-lq ros launch-file) arm:=/path/robot.urdf \
        controller_name:=effort_controller params_file:=/path/params.yaml

Each node is its own process, started through the ``cartesian-lq ros`` command (the
package is a pip package, not an ament one, so ``launch_ros.actions.Node`` cannot find
it): the controller (``cartesian-lq ros controller``) and, with ``sim:=true``, the
simulated arm (``cartesian-lq ros sim``) behind the same topics. ``params_file`` is a
ROS parameter file for both (e.g. ``robot_description``, ``joints``, ``dt``, ``weights``
under ``cartesian_lq:`` and ``simulated_arm:``; see ``cartesian_lq.ros.settings``).
Needs the ``launch`` package of a ROS 2 installation (no PyPI wheel provides it); not
imported by the library or its tests.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, OpaqueFunction
from launch.substitutions import LaunchConfiguration

ARGUMENTS = {
    "arm": ("", "catalog name or URDF path (else robot_description from params_file)"),
    "sim": ("false", "also start the simulated arm (true/false)"),
    "controller_name": ("effort_controller", "efforts go to /<controller_name>/commands"),
    "dt": ("0.004", "control period [s] (= the period of the arm's joint states)"),
    "delay_periods": ("1", "periods a command takes to act on the arm (predicted over)"),
    "params_file": ("", "a ROS parameter file for the nodes"),
}


def _processes(context, *args, **kwargs):
    value = {name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS}
    arm = [value["arm"]] if value["arm"] else []
    ros_args = ["--ros-args", "--params-file", value["params_file"]] if value["params_file"] else []
    common = ["--controller-name", value["controller_name"]]
    controller = ExecuteProcess(
        cmd=[
            "cartesian-lq",
            "ros",
            "controller",
            *arm,
            *common,
            "--dt",
            value["dt"],
            "--delay-periods",
            value["delay_periods"],
            *ros_args,
        ],
        name="cartesian_lq",
        output="screen",
    )
    processes = [controller]
    if value["sim"].lower() in ("true", "1", "yes"):
        processes.append(
            ExecuteProcess(
                cmd=[
                    "cartesian-lq",
                    "ros",
                    "sim",
                    *arm,
                    *common,
                    "--period",
                    value["dt"],
                    *ros_args,
                ],
                name="simulated_arm",
                output="screen",
            )
        )
    return processes


def generate_launch_description():
    """The launch arguments and the processes they select."""
    declared = [
        DeclareLaunchArgument(name, default_value=default, description=description)
        for name, (default, description) in ARGUMENTS.items()
    ]
    return LaunchDescription([*declared, OpaqueFunction(function=_processes)])
