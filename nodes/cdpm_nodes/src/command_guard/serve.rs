//! The guard on DDS: the driver's `joint_states` (from the node `joint_states_writer` names)
//! start the ticks; each tick's commands, checked, go to the hardware as soon as they are in.
//! A managed node: only while active, each activation latched until an e-stop reset.

use std::time::Instant;

use cdpm_msgs::cdpm::{MotionHold, RailCommand, WinchCommand};
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs::{Bool, Float64MultiArray};
use cdpm_msgs::std_srvs::{TriggerRequest, TriggerResponse, trigger_type};
use cdpm_msgs::trajectory_msgs::JointTrajectory;
use cdpm_ros::clock::wall_time;
use cdpm_ros::lifecycle::{Managed, Step};
use cdpm_ros::logging::NodeLog;
use cdpm_ros::throttle::Throttle;
use cdpm_ros::{Publisher, RosNode, names};
use futures::StreamExt;

use super::{GuardConfig, GuardStep, GuardTick, HardwareCommand, HardwareInterface};
use crate::plant::{NOT_ACTIVE, Safety, TickOutcome, on_safety, refuse_reset, safety_events};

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

/// Runs the guard, a managed node: set-points go out only while it is active.
pub async fn serve(node: &mut RosNode<GuardConfig>) -> Result<(), String> {
    let config = node.config();
    let log = node.log().clone();
    let hardware = match config.interface {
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
    let (safety, pressed) = safety_events(&estop, &reset, &log);
    let mut safety = std::pin::pin!(safety);
    let mut lifecycle = node.lifecycle(config.plant.autostart)?;
    let mut updates = node.config_updates();
    // Anyone can send bad input at any rate: what is said of it is throttled.
    let (mut state_warnings, mut command_warnings, mut reset_warnings) = (
        Throttle::default(),
        Throttle::default(),
        Throttle::default(),
    );
    // While not active, the driver's states and the graph's commands are taken and dropped: an
    // activation starts from the robot as it is then.
    let mut managed = Managed::<GuardTick>::default();

    loop {
        let active = managed.active().is_some();
        // Safety first: a reset sent before an activation is refused, never taken by it.
        let steps: Vec<GuardStep> = tokio::select! {
            biased;
            event = safety.next() => match (event, managed.configured()) {
                (Some(Safety::Reset(request)), Some(tick)) if active => {
                    on_safety(Some(Safety::Reset(request)), &reset, tick.plant(), &log, &mut reset_warnings).await?;
                    Vec::new()
                }
                (Some(Safety::Reset(request)), _) => {
                    refuse_reset(&reset, request, NOT_ACTIVE, &log, &mut reset_warnings).await;
                    Vec::new()
                }
                (event, Some(tick)) => {
                    on_safety(event, &reset, tick.plant(), &log, &mut reset_warnings).await?;
                    // A pressed e-stop holds the robot now, not when the commands come.
                    match (active, tick.plant().estop_latched(Instant::now())) {
                        (true, Some(_)) => tick.step_now(Instant::now()).into_iter().collect(),
                        _ => Vec::new(),
                    }
                }
                (event, None) => match event {
                    Some(Safety::Estop(_)) => Vec::new(),
                    Some(Safety::Ended(what)) => return Err(format!("{what} ended")),
                    _ => return Err("estop and ~/reset_estop ended".into()),
                },
            },
            pending = lifecycle.next() => {
                let pending = pending.ok_or("the lifecycle services ended")?;
                let step = pending.step();
                let (outcome, steps) = transition(step, &mut managed, node, pressed.get(), &log);
                pending.finish(outcome)?;
                for step in steps {
                    publish(node, step, &hardware, &plant_hold, &log);
                }
                if step == Step::Shutdown {
                    return Ok(());
                }
                continue;
            }
            received = states.next() => match (received, managed.active()) {
                (Some((state, _)), Some(tick)) => tick.state(&state, Instant::now()).unwrap_or_else(|e| {
                    state_warnings.warn(&log, format_args!("joint_states refused: {e}"));
                    Vec::new()
                }),
                (Some(_), None) => Vec::new(),
                (None, _) => return Err("joint_states subscription ended".into()),
            },
            received = winch.next() => match (received, managed.active()) {
                (Some((command, _)), Some(tick)) => tick
                    .winch(command, Instant::now(), wall_time().to_nanos())
                    .into_iter()
                    .collect(),
                (Some(_), None) => Vec::new(),
                (None, _) => return Err("winch_cmd subscription ended".into()),
            },
            received = rail.next() => match (received, managed.active()) {
                (Some((command, _)), Some(tick)) => tick.rail(command, Instant::now()).into_iter().collect(),
                (Some(_), None) => Vec::new(),
                (None, _) => return Err("rail_cmd subscription ended".into()),
            },
        };
        if let Some(tick) = managed.configured() {
            for warning in tick.take_warnings() {
                command_warnings.warn(&log, warning);
            }
            crate::apply_updates(&mut updates, tick);
        }
        for step in steps {
            publish(node, step, &hardware, &plant_hold, &log);
        }
    }
}

/// Carries out a lifecycle step: its outcome, and what it sends. Configured, it listens for a
/// standing e-stop, latched already if one was `pressed`; a deactivation ends the tick in
/// progress as a stop, holding the robot where it stands.
fn transition(
    step: Step,
    managed: &mut Managed<GuardTick>,
    node: &RosNode<GuardConfig>,
    pressed: bool,
    log: &NodeLog,
) -> (Result<(), String>, Vec<GuardStep>) {
    let config = node.config();
    let configure = || {
        let mut tick = GuardTick::new(crate::load_robot(&config.plant.robot_file)?, &config)?;
        let now = Instant::now();
        let listen = std::time::Duration::from_secs_f64(config.plant.estop_listen_s);
        tick.plant().listen_for_standing_estop(now + listen);
        if pressed {
            tick.plant().estop(true, now);
        }
        Ok(tick)
    };
    match (step, managed.step(step, configure)) {
        (_, Err(e)) => (Err(e), Vec::new()),
        (Step::Activate, Ok(_)) => {
            log.info(format!(
                "holding the robot until reset: call ~/reset_estop (ros2 service call {}/reset_estop std_srvs/srv/Trigger)",
                node.fully_qualified_name()
            ));
            (Ok(()), Vec::new())
        }
        (Step::Deactivate | Step::Shutdown, Ok(Some(was_active))) => {
            was_active.plant().deactivate();
            let steps = was_active.step_now(Instant::now()).into_iter().collect();
            (Ok(()), steps)
        }
        (_, Ok(_)) => (Ok(()), Vec::new()),
    }
}
