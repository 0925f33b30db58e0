# A real robot instead of cdpm_plant: its ros2_control stack in namespace /cdpm, a
# joint_state_broadcaster (/cdpm/joint_state_broadcaster) publishing joint_states (cables and
# carriages, metres, positions at least) and a position forward_command_controller
# (forward_position_controller, joints: the cables then the carriages) taking the set-points.
# No node ticks until the driver's first joint_states; the command guard applies every check
# the plant applies before anything reaches the hardware, and holds the robot until someone who
# sees it resets the e-stop (`ros2 service call /cdpm/cdpm_command_guard/reset_estop
# std_srvs/srv/Trigger`). Realtime, on the system clock, the circular trajectory, until Ctrl-C.
# Not a rated safety function: a hardware e-stop is required (docs/safety.md).
namespace: /cdpm
nodes:
  - executable: cdpm_command_guard
    params:
      robot_file: &robot params/robots/thesis_8cable.yaml
      joint_states_writer: &driver /cdpm/joint_state_broadcaster
      rate_hz: 10.0
      rail_model: ideal
      command_timeout_s: 0.5
      hardware_interface: forward_command
    remaps: {hardware_commands: forward_position_controller/commands}
  - executable: cdpm_trajectory
    params:
      trajectory_file: params/trajectories/circular.csv
      joint_states_writer: *driver
  - executable: cdpm_collision_monitor
    params: {robot_file: *robot, threshold_m: 0.132, joint_states_writer: *driver}
  - executable: cdpm_reconfiguration
    params: {robot_file: *robot, policy: thesis, threshold_m: 0.132, joint_states_writer: *driver}
  - executable: cdpm_kinematics
    params: {robot_file: *robot, joint_states_writer: *driver}
  - executable: cdpm_tension
    params: {robot_file: *robot, joint_states_writer: *driver}
  - executable: cdpm_description
    params: {robot_file: *robot}
scenario:
  ends_with: cdpm_command_guard
  timeout_s: 0
