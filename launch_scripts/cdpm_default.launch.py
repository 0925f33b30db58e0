"""ROS 2 launch file for users who have ROS 2 installed: the graph of launch_scripts/default.yaml
(realtime, second-order carriages, predictive rule at 0.132 m). Build first (`cargo build --release --workspace`) and run
from the repository root:

    ros2 launch launch_scripts/cdpm_default.launch.py

It starts the same binaries with the same parameters; it does not record or summarise (that is
`cdpm_launch`'s job). Not run in this repository's tests: no ROS 2 distribution installs here.
"""
from launch import LaunchDescription
from launch.actions import ExecuteProcess

ROBOT = "params/robots/thesis_8cable.yaml"
BIN = "target/release/"


def node(executable, **params):
    # A realtime run is on the system clock: nobody publishes /clock (cdpm_launch sets the
    # same; a lockstep launch would set use_sim_time true for every node).
    params.setdefault("use_sim_time", False)
    args = [BIN + executable, "--ros-args", "-r", "__ns:=/cdpm"]
    for name, value in params.items():
        if isinstance(value, list):
            value = "[" + ",".join(repr(float(v)) for v in value) + "]"
        elif isinstance(value, bool):
            value = "true" if value else "false"
        args += ["-p", f"{name}:={value}"]
    return ExecuteProcess(cmd=args, output="screen", name=executable)


def generate_launch_description():
    return LaunchDescription([
        node("cdpm_plant", robot_file=ROBOT, mode="realtime", rate_hz=10.0, ticks=210,
             rail_model="second_order", command_timeout_s=0.5,
             initial_pose=[3.0, 3.5, 4.0, 0.0, 0.0, 0.0]),
        node("cdpm_trajectory", trajectory_file="params/trajectories/circular.csv"),
        node("cdpm_collision_monitor", robot_file=ROBOT, threshold_m=0.132),
        node("cdpm_reconfiguration", robot_file=ROBOT, policy="predictive", threshold_m=0.132,
             rail_model="second_order", trajectory_file="params/trajectories/circular.csv"),
        node("cdpm_kinematics", robot_file=ROBOT, rail_model="second_order", rate_hz=10.0),
        node("cdpm_tension", robot_file=ROBOT, rail_model="second_order", rate_hz=10.0),
        node("cdpm_description", robot_file=ROBOT),
        node("cdpm_markers", robot_file=ROBOT),
        node("cdpm_workspace", robot_file=ROBOT),
    ])
