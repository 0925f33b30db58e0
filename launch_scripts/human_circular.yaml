# The thesis' circular cable–human run (chapter 5, Fig. 24) over DDS, in lockstep: the thesis rule
# (0.132 m between cables, Δq 0.1 m) with ideal rails, and a scripted operator
# (params/operators/circular_cable_8.yaml) whose right arm reaches under cable 8, published by
# cdpm_human_sim as the azure_kinect adapter reads it; cables keep 0.35 m from the operator's limbs.
# The platform holds while cable 8's carriage moves away. Its summary.json equals
# `cdpm simulate --robot params/robots/thesis_8cable.yaml --trajectory params/trajectories/circular.csv
#  --policy thesis --threshold 0.132 --human params/operators/circular_cable_8.yaml
#  --human-threshold 0.35`.
namespace: /cdpm
nodes:
  - executable: cdpm_plant
    params:
      robot_file: &robot params/robots/thesis_8cable.yaml
      mode: lockstep
      rate_hz: 10.0
      ticks: 206
      rail_model: ideal
      initial_pose: [3.0, 3.5, 4.0, 0.0, 0.0, 0.0]   # the trajectory's first sample
  - executable: cdpm_trajectory
    params:
      trajectory_file: params/trajectories/circular.csv
  - executable: cdpm_human_sim
    params: {operator_file: params/operators/circular_cable_8.yaml, format: azure_kinect}
  - executable: cdpm_collision_monitor
    params: {robot_file: *robot, threshold_m: 0.132, human_threshold_m: &human 0.35, skeleton_input: azure_kinect}
  - executable: cdpm_reconfiguration
    params: {robot_file: *robot, policy: thesis, threshold_m: 0.132, dq_m: 0.1, decision_period_s: 0.1, human_threshold_m: *human}
  - executable: cdpm_kinematics
    params: {robot_file: *robot}
  - executable: cdpm_tension
    params: {robot_file: *robot}
scenario:
  ends_with: cdpm_plant
  timeout_s: 300
