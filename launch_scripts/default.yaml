# The circular trajectory in real time, as on hardware: ticks at 10 Hz on the wall clock, 210 of
# them: the 20 s trajectory, after the platform's wait at its start for the carriages (0.6 s) and
# its speeding up from rest; the carriages are second-order drives with the robot file's
# dynamics and limits, and the kinematics and tension nodes predict where they will be each tick
# (the winch lengths fit the carriages the plant will have). The predictive rule at 0.132 m,
# looking 2 s ahead along the same trajectory file with the same carriage dynamics: it places
# the carriages before the platform sets off (the trajectory waits until they are there) and
# moves them early enough that the lagging carriages clear cables before they come close.
namespace: /cdpm
nodes:
  - executable: cdpm_plant
    params:
      robot_file: &robot params/robots/thesis_8cable.yaml
      mode: realtime
      rate_hz: &rate 10.0
      ticks: 210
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
  - executable: cdpm_markers
    params: {robot_file: *robot}
  - executable: cdpm_workspace
    params: {robot_file: *robot}
scenario:
  ends_with: cdpm_plant
  timeout_s: 120
