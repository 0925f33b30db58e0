//! The guard on DDS: the driver's `joint_states` (from the node `joint_states_writer` names)
//! start the ticks; each tick's commands, checked, go to the hardware as soon as they are in.

use std::time::Instant;

use cdpm_msgs::cdpm::{MotionHold, RailCommand, WinchCommand};
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs::{Bool, Float64MultiArray};
use cdpm_msgs::std_srvs::{TriggerRequest, TriggerResponse, trigger_type};
use cdpm_msgs::trajectory_msgs::JointTrajectory;
use cdpm_ros::clock::wall_time;
use cdpm_ros::logging::NodeLog;
use cdpm_ros::throttle::Throttle;
use cdpm_ros::{Publisher, RosNode, names};
use futures::StreamExt;

use super::{GuardConfig, GuardStep, GuardTick, HardwareCommand, HardwareInterface};
use crate::plant::{Safety, TickOutcome, on_safety};

/// Where the set-points go: the one publisher of the interface asked for.
enum Hardware {
    Forward(Publisher<Float64MultiArray>),
    Trajectory(Publisher<JointTrajectory>),
}

/// Publishes what a step gives: `plant_hold`, the hardware's set-points, the status.
fn publish(
    node: &RosNode<GuardConfig>,
    GuardStep { step, command }: GuardStep,
    hardware: &Hardware,
    plant_hold: &Publisher<MotionHold>,
    log: &NodeLog,
) {
    if let Some(notice) = step.notice {
        crate::publish(plant_hold, "plant_hold", notice, log);
    }
    match (command, hardware) {
        (Some(HardwareCommand::Forward(array)), Hardware::Forward(publisher)) => {
            crate::publish(publisher, "hardware_commands", array, log);
        }
        (Some(HardwareCommand::Trajectory(trajectory)), Hardware::Trajectory(publisher)) => {
            crate::publish(publisher, "hardware_trajectory", trajectory, log);
        }
        _ => {}
    }
    if !matches!(step.outcome, TickOutcome::Moved | TickOutcome::NoCommand) {
        log.warn(format!("tick {}: {}", step.tick, step.status.message));
    }
    node.diagnostics().update(step.status);
}

/// Runs the guard.
pub async fn serve(node: &mut RosNode<GuardConfig>) -> Result<(), String> {
    let config = node.config();
    let robot = crate::load_robot(&config.plant.robot_file)?;
    let log = node.log().clone();
    let mut tick = GuardTick::new(robot, &config)?;
    let hardware = match tick.hardware().interface() {
        HardwareInterface::ForwardCommand => {
            Hardware::Forward(node.publisher(&names::HARDWARE_COMMANDS)?)
        }
        HardwareInterface::JointTrajectory => {
            Hardware::Trajectory(node.publisher(&names::HARDWARE_TRAJECTORY)?)
        }
    };
    let plant_hold = node.publisher::<MotionHold>(&names::PLANT_HOLD)?;
    node.publishers_ready().await?;
    let states = node.tick_subscription::<JointState>(&names::JOINT_STATES)?;
    let winch = node.tick_subscription::<WinchCommand>(&names::WINCH_CMD)?;
    let rail = node.tick_subscription::<RailCommand>(&names::RAIL_CMD)?;
    let estop = node.external_subscription::<Bool>(&names::ESTOP)?;
    let reset = node.service::<TriggerRequest, TriggerResponse>("reset_estop", &trigger_type())?;
    let mut states = std::pin::pin!(states.decoded(&log));
    let mut winch = std::pin::pin!(winch.decoded(&log));
    let mut rail = std::pin::pin!(rail.decoded(&log));
    let ended = |what| futures::stream::once(async move { Safety::Ended(what) });
    let estops = estop
        .decoded(&log)
        .map(|(message, _)| Safety::Estop(message.data))
        .chain(ended("estop subscription"));
    let resets = reset
        .receive_request_stream()
        .map(Safety::Reset)
        .chain(ended("~/reset_estop"));
    let mut safety = std::pin::pin!(futures::stream::select(estops, resets));
    let listen = std::time::Duration::from_secs_f64(config.plant.estop_listen_s);
    tick.plant()
        .listen_for_standing_estop(Instant::now() + listen);
    log.info(format!(
        "holding the robot until reset: call ~/reset_estop (ros2 service call {}/reset_estop std_srvs/srv/Trigger)",
        node.fully_qualified_name()
    ));
    let mut updates = node.config_updates();
    // Anyone can send bad input at any rate: what is said of it is throttled.
    let (mut state_warnings, mut command_warnings, mut reset_warnings) = (
        Throttle::default(),
        Throttle::default(),
        Throttle::default(),
    );
    loop {
        let steps: Vec<GuardStep> = tokio::select! {
            received = states.next() => match received {
                Some((state, _)) => tick.state(&state, Instant::now()).unwrap_or_else(|e| {
                    state_warnings.warn(&log, format_args!("joint_states refused: {e}"));
                    Vec::new()
                }),
                None => return Err("joint_states subscription ended".into()),
            },
            received = winch.next() => match received {
                Some((command, _)) => tick
                    .winch(command, Instant::now(), wall_time().to_nanos())
                    .into_iter()
                    .collect(),
                None => return Err("winch_cmd subscription ended".into()),
            },
            received = rail.next() => match received {
                Some((command, _)) => tick.rail(command, Instant::now()).into_iter().collect(),
                None => return Err("rail_cmd subscription ended".into()),
            },
            event = safety.next() => {
                on_safety(event, &reset, tick.plant(), &log, &mut reset_warnings).await?;
                // A pressed e-stop holds the robot now, not when the commands come.
                match tick.plant().estop_latched(Instant::now()) {
                    Some(_) => tick.step_now(Instant::now()).into_iter().collect(),
                    None => Vec::new(),
                }
            },
        };
        for warning in tick.take_warnings() {
            command_warnings.warn(&log, warning);
        }
        crate::apply_updates(&mut updates, &mut tick);
        for step in steps {
            publish(node, step, &hardware, &plant_hold, &log);
        }
    }
}
