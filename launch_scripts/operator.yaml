# An operator drives the platform: the trajectory node forwards the newest `target_pose`
# (geometry_msgs/PoseStamped on /cdpm/target_pose) each tick while it is fresh (at most its
# `target_timeout_s`, 0.5 s, old; stamp it with the system clock, as ROS nodes do, to have
# late or reordered samples left out), in real time at 10 Hz on the system clock, until Ctrl-C. Poses that are not finite, outside the workspace box, wrench-infeasible or too fast
# for the winches are refused with a logged reason and the last good command stands;
# `/cdpm/estop` (std_msgs/Bool) holds the plant. The thesis rule keeps the cables apart.
namespace: /cdpm
nodes:
  - executable: cdpm_plant
    params:
      robot_file: &robot params/robots/thesis_8cable.yaml
      mode: realtime
      rate_hz: 10.0
      ticks: 0
      rail_model: ideal
      command_timeout_s: 0.5
      initial_pose: &start [3.0, 3.5, 4.0, 0.0, 0.0, 0.0]
  - executable: cdpm_trajectory
    params:
      trajectory_file: ""
      initial_pose: *start
  - executable: cdpm_collision_monitor
    params: {robot_file: *robot, threshold_m: 0.132}
  - executable: cdpm_reconfiguration
    params: {robot_file: *robot, policy: thesis, threshold_m: 0.132, dq_m: 0.1, decision_period_s: 0.1}
  - executable: cdpm_kinematics
    params: {robot_file: *robot}
  - executable: cdpm_tension
    params: {robot_file: *robot}
  - executable: cdpm_description
    params: {robot_file: *robot}
scenario:
  ends_with: cdpm_plant
  timeout_s: 0
