# `default.yaml` at 100 Hz: the same graph, carriages and rule, ticking at 100 Hz on the wall
# clock (2100 ticks: the 20 s trajectory after the wait at its start). The rule's look-ahead is in seconds (2 s ahead, poses
# 0.1 s apart), so it plans as at 10 Hz while it decides every tick, ten times as often; the
# trajectory file's 10 Hz samples are interpolated between.
namespace: /cdpm
nodes:
  - executable: cdpm_plant
    params:
      robot_file: &robot params/robots/thesis_8cable.yaml
      mode: realtime
      rate_hz: &rate 100.0
      ticks: 2100
      rail_model: &rails second_order
      command_timeout_s: 0.5
      initial_pose: [3.0, 3.5, 4.0, 0.0, 0.0, 0.0]
  - executable: cdpm_trajectory
    params:
      trajectory_file: params/trajectories/circular.csv
  - executable: cdpm_collision_monitor
    params: {robot_file: *robot, threshold_m: 0.132}
  - executable: cdpm_reconfiguration
    params: {robot_file: *robot, policy: predictive, threshold_m: 0.132, rail_model: *rails,
             trajectory_file: params/trajectories/circular.csv}
  - executable: cdpm_kinematics
    params: {robot_file: *robot, rail_model: *rails, rate_hz: *rate}
  - executable: cdpm_tension
    params: {robot_file: *robot, rail_model: *rails, rate_hz: *rate}
  - executable: cdpm_description
    params: {robot_file: *robot}
scenario:
  ends_with: cdpm_plant
  timeout_s: 120
