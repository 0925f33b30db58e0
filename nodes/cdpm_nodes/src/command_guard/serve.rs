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
use cdpm_ros::lifecycle::Step;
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
    // Configured, and whether active. While not active, the driver's states and the graph's
    // commands are taken and dropped: an activation starts from the robot as it is then.
    let mut configured: Option<GuardTick> = None;
    let mut active = false;

    loop {
        // Safety first: a reset sent before an activation is refused, never taken by it.
        let steps: Vec<GuardStep> = tokio::select! {
            biased;
            event = safety.next() => match (event, configured.as_mut()) {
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
                let (outcome, steps) = transition(step, &mut configured, &mut active, node, &log);
                if let (Step::Configure, Some(tick), true) = (step, configured.as_mut(), pressed.get()) {
                    tick.plant().estop(true, Instant::now());
                }
                pending.finish(outcome)?;
                for step in steps {
                    publish(node, step, &hardware, &plant_hold, &log);
                }
                if step == Step::Shutdown {
                    return Ok(());
                }
                continue;
            }
            received = states.next() => match (received, configured.as_mut().filter(|_| active)) {
                (Some((state, _)), Some(tick)) => tick.state(&state, Instant::now()).unwrap_or_else(|e| {
                    state_warnings.warn(&log, format_args!("joint_states refused: {e}"));
                    Vec::new()
                }),
                (Some(_), None) => Vec::new(),
                (None, _) => return Err("joint_states subscription ended".into()),
            },
            received = winch.next() => match (received, configured.as_mut().filter(|_| active)) {
                (Some((command, _)), Some(tick)) => tick
                    .winch(command, Instant::now(), wall_time().to_nanos())
                    .into_iter()
                    .collect(),
                (Some(_), None) => Vec::new(),
                (None, _) => return Err("winch_cmd subscription ended".into()),
            },
            received = rail.next() => match (received, configured.as_mut().filter(|_| active)) {
                (Some((command, _)), Some(tick)) => tick.rail(command, Instant::now()).into_iter().collect(),
                (Some(_), None) => Vec::new(),
                (None, _) => return Err("rail_cmd subscription ended".into()),
            },
        };
        if let Some(tick) = configured.as_mut() {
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

/// Carries out a lifecycle step: its outcome, and what it sends (a deactivation ends the tick
/// in progress as a stop, holding the robot where it stands).
fn transition(
    step: Step,
    configured: &mut Option<GuardTick>,
    active: &mut bool,
    node: &RosNode<GuardConfig>,
    log: &NodeLog,
) -> (Result<(), String>, Vec<GuardStep>) {
    match step {
        Step::Configure => {
            let config = node.config();
            let outcome = crate::load_robot(&config.plant.robot_file)
                .and_then(|robot| GuardTick::new(robot, &config))
                .map(|mut tick| {
                    let listen = std::time::Duration::from_secs_f64(config.plant.estop_listen_s);
                    tick.plant()
                        .listen_for_standing_estop(Instant::now() + listen);
                    *configured = Some(tick);
                });
            (outcome, Vec::new())
        }
        Step::Cleanup => {
            *configured = None;
            (Ok(()), Vec::new())
        }
        Step::Activate => match configured {
            None => (Err("not configured".into()), Vec::new()),
            Some(_) => {
                *active = true;
                log.info(format!(
                    "holding the robot until reset: call ~/reset_estop (ros2 service call {}/reset_estop std_srvs/srv/Trigger)",
                    node.fully_qualified_name()
                ));
                (Ok(()), Vec::new())
            }
        },
        Step::Deactivate | Step::Shutdown => {
            let was_active = std::mem::take(active);
            let steps = match configured.as_mut().filter(|_| was_active) {
                Some(tick) => {
                    tick.plant().deactivate();
                    tick.step_now(Instant::now()).into_iter().collect()
                }
                None => Vec::new(),
            };
            (Ok(()), steps)
        }
    }
}
