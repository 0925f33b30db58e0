"""ROS 2 launch file for users who have ROS 2 installed: the graph of launch_scripts/default.yaml
(realtime, second-order carriages, predictive rule at 0.132 m), each node a `launch_ros` Node of
its package (`cdpm_nodes`, `cdpm_description`), as `ros2 run` finds it once the packages are
built and the workspace sourced. From the repository root (the robot and trajectory files are
launch arguments, relative to where you launch):

    ros2 launch launch_scripts/cdpm_default.launch.py
    ros2 launch launch_scripts/cdpm_default.launch.py robot_file:=/abs/robot.yaml

The launch shuts down when the plant exits (after its 210 ticks). It does not record or
summarise: that is `cdpm_launch`'s job (`ros2 bag record -a` records the same topics). A test
reads this file (`cargo test -p cdpm_launch --test startup the_python_launch_file`): every
executable and parameter it names exists; no ROS 2 distribution installs here to run it.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

NAMESPACE = "cdpm"


def node(package, executable, **params):
    # A realtime run is on the system clock: nobody publishes /clock (cdpm_launch sets the
    # same; a lockstep launch would set use_sim_time true for every node).
    params.setdefault("use_sim_time", False)
    return Node(package=package, executable=executable, namespace=NAMESPACE,
                parameters=[params], output="screen")


def generate_launch_description():
    robot = LaunchConfiguration("robot_file")
    trajectory = LaunchConfiguration("trajectory_file")
    # The managed nodes (cdpm_plant, cdpm_kinematics) come up by themselves (autostart), as no
    # lifecycle manager runs here; cdpm_launch brings them up through their lifecycle services.
    plant = node("cdpm_nodes", "cdpm_plant", robot_file=robot, mode="realtime", rate_hz=10.0,
                 ticks=210, rail_model="second_order", command_timeout_s=0.5,
                 initial_pose=[3.0, 3.5, 4.0, 0.0, 0.0, 0.0], autostart=True)
    return LaunchDescription([
        DeclareLaunchArgument("robot_file", default_value="params/robots/thesis_8cable.yaml",
                              description="the robot file (docs/robot-file.md)"),
        DeclareLaunchArgument("trajectory_file",
                              default_value="params/trajectories/circular.csv",
                              description="the trajectory CSV to play"),
        plant,
        node("cdpm_nodes", "cdpm_trajectory", trajectory_file=trajectory),
        node("cdpm_nodes", "cdpm_collision_monitor", robot_file=robot, threshold_m=0.132),
        node("cdpm_nodes", "cdpm_reconfiguration", robot_file=robot, policy="predictive",
             threshold_m=0.132, rail_model="second_order", trajectory_file=trajectory),
        node("cdpm_nodes", "cdpm_kinematics", robot_file=robot, rail_model="second_order",
             rate_hz=10.0, autostart=True),
        node("cdpm_nodes", "cdpm_tension", robot_file=robot, rail_model="second_order",
             rate_hz=10.0),
        node("cdpm_description", "cdpm_description", robot_file=robot),
        node("cdpm_nodes", "cdpm_markers", robot_file=robot),
        node("cdpm_nodes", "cdpm_workspace", robot_file=robot),
        # The run is the plant's: when it ends, so does the launch.
        RegisterEventHandler(OnProcessExit(
            target_action=plant,
            on_exit=[EmitEvent(event=Shutdown(reason="cdpm_plant exited"))])),
    ])
