# The thesis' circular run (Appendix A) over DDS, in lockstep and as fast as it goes: the thesis
# rule at 0.132 m with ideal rails, 200 ticks of 0.1 s. Its summary.json equals
# `cdpm simulate --robot params/robots/thesis_8cable.yaml --trajectory params/trajectories/circular.csv
#  --policy thesis --threshold 0.132`.
namespace: /cdpm
nodes:
  - executable: cdpm_plant
    params:
      robot_file: &robot params/robots/thesis_8cable.yaml
      mode: lockstep
      rate_hz: 10.0
      ticks: 200
      rail_model: ideal
      initial_pose: [3.0, 3.5, 4.0, 0.0, 0.0, 0.0]   # the trajectory's first sample
  - executable: cdpm_trajectory
    params:
      trajectory_file: params/trajectories/circular.csv
  - executable: cdpm_collision_monitor
    params: {robot_file: *robot, threshold_m: 0.132}
  - executable: cdpm_reconfiguration
    params: {robot_file: *robot, policy: thesis, threshold_m: 0.132, dq_m: 0.1, decision_period_s: 0.1}
  - executable: cdpm_kinematics
    params: {robot_file: *robot}
  - executable: cdpm_tension
    params: {robot_file: *robot}
scenario:
  ends_with: cdpm_plant
  timeout_s: 300
