# An operator beside the robot, seen by an Azure Kinect: the circular trajectory in real time
# (10 Hz on the system clock, second-order carriages, the predictive rule at 0.132 m between
# cables) while the collision monitor reads body tracking from /body_tracking_data
# (visualization_msgs/MarkerArray, as the Azure Kinect ROS driver and Orbbec's K4A wrapper
# publish it) and keeps every cable 0.35 m from the operator's limbs: a cable that comes closer
# moves its carriage away while the platform holds on its path, and goes on when clear.
# No simulated operator runs: a real tracker, or any DDS peer, provides the skeletons. Here the
# markers must be in the robot frame `world`; for a camera in its own frame set tracker_frame
# (e.g. depth_camera_link) and tracker_pose (x, y, z, roll, pitch, yaw of that frame in world).
# Until skeletons arrive, and whenever none is fresh within skeleton_timeout_s (0.5 s), the
# people are unknown and the platform holds: start the tracker first. Ends after 300 ticks.
namespace: /cdpm
nodes:
  - executable: cdpm_plant
    params:
      robot_file: &robot params/robots/thesis_8cable.yaml
      mode: realtime
      rate_hz: &rate 10.0
      ticks: 300
      rail_model: &rails second_order
      command_timeout_s: 0.5
      initial_pose: [3.0, 3.5, 4.0, 0.0, 0.0, 0.0]
  - executable: cdpm_trajectory
    params:
      trajectory_file: params/trajectories/circular.csv
  - executable: cdpm_collision_monitor
    params: {robot_file: *robot, threshold_m: 0.132, human_threshold_m: &human 0.35,
             skeleton_input: azure_kinect, skeleton_timeout_s: 0.5}
  - executable: cdpm_reconfiguration
    params: {robot_file: *robot, policy: predictive, threshold_m: 0.132, rail_model: *rails,
             trajectory_file: params/trajectories/circular.csv, human_threshold_m: *human}
  - executable: cdpm_kinematics
    params: {robot_file: *robot, rail_model: *rails, rate_hz: *rate}
  - executable: cdpm_tension
    params: {robot_file: *robot, rail_model: *rails, rate_hz: *rate}
  - executable: cdpm_description
    params: {robot_file: *robot}
scenario:
  ends_with: cdpm_plant
  timeout_s: 180
