//! The kinematics node on DDS: `winch_cmd(k)` once tick k's commands, state and the interlock's
//! verdicts are in; `pose` for every `joint_states`. A managed node: all of it only while
//! active.

use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{CableTensions, Clearance, RailCommand, WinchCommand};
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::tf2_msgs::TFMessage;
use cdpm_ros::clock::RosClock;
use cdpm_ros::lifecycle::{Managed, Step};
use cdpm_ros::logging::NodeLog;
use cdpm_ros::qos::Purpose;
use cdpm_ros::throttle::Throttle;
use cdpm_ros::{RosNode, TickSubscription, names};
use futures::{Stream, StreamExt};

use super::{KinematicsConfig, KinematicsTick};
use crate::pairing;
use crate::stamp_gate::StampGate;

/// A tick's commands and state, matched with the verdicts that gate them.
fn tick_inputs<'a>(
    poses: &'a TickSubscription<PoseStamped>,
    rails: &'a TickSubscription<RailCommand>,
    states: &'a TickSubscription<JointState>,
    clearances: &'a TickSubscription<Clearance>,
    allocations: &'a TickSubscription<CableTensions>,
    log: &NodeLog,
    clock: &RosClock,
) -> impl Stream<
    Item = (
        Time,
        (PoseStamped, RailCommand, JointState),
        (Clearance, CableTensions),
    ),
> + 'a {
    let commands = pairing::matched3(poses, rails, states, log.clone(), clock)
        .map(|(stamp, pose, rail, state)| (stamp, (pose, rail, state)));
    let verdicts = pairing::matched(clearances, allocations, log.clone(), clock)
        .map(|(stamp, clearance, allocation)| (stamp, (clearance, allocation)));
    pairing::pair(commands, verdicts)
}

/// Runs the node, a managed one: it reads and publishes only while active.
pub async fn serve(node: &mut RosNode<KinematicsConfig>) -> Result<(), String> {
    let config = node.config();
    let log = node.log().clone();
    let clock = node.clock().clone();
    let winch_cmd = node.publisher::<WinchCommand>(&names::WINCH_CMD)?;
    let estimate = node.publisher::<PoseStamped>(&names::POSE)?;
    // Transient-local, so that a recorder or RViz joining late gets the last ticks' frames.
    let tf = node.publisher_as::<TFMessage>(&names::TF, Purpose::Lockstep)?;
    node.publishers_ready().await?;
    let poses = node.tick_subscription::<PoseStamped>(&names::POSE_CMD)?;
    let rails = node.tick_subscription::<RailCommand>(&names::RAIL_CMD)?;
    // Twice: once matched with each tick's commands, once for the pose estimate of every state.
    let tick_states = node.tick_subscription::<JointState>(&names::JOINT_STATES)?;
    let states = node.tick_subscription::<JointState>(&names::JOINT_STATES)?;
    // The interlock: no winch command for a tick without the collision monitor's and the
    // tension allocation's output for it, so the plant stops when either of them is gone.
    let clearances = node.tick_subscription::<Clearance>(&names::CLEARANCE)?;
    let allocations = node.tick_subscription::<CableTensions>(&names::TENSIONS)?;
    let mut updates = node.config_updates();
    let mut commands = std::pin::pin!(tick_inputs(
        &poses,
        &rails,
        &tick_states,
        &clearances,
        &allocations,
        &log,
        &clock
    ));
    // The pose of every state, but not of one stamped from the future.
    let mut state_gate = StampGate::new(states.topic(), clock.clone(), log.clone());
    let mut measurements = std::pin::pin!(states.decoded(&log));
    // Said at most once a second: one per joint_states.
    let mut state_warnings = Throttle::default();
    let mut lifecycle = node.lifecycle(config.autostart)?;
    // While inactive nothing is read: what comes waits in the per-tick topics' history for the
    // activation.
    let mut managed = Managed::<KinematicsTick>::default();
    loop {
        let active = managed.active().is_some();
        tokio::select! {
            pending = lifecycle.next() => {
                let pending = pending.ok_or("the lifecycle services ended")?;
                let step = pending.step();
                let configure = || {
                    let robot = crate::load_robot(&node.config().robot_file)?;
                    Ok(KinematicsTick::new(robot, &node.config()))
                };
                pending.finish(managed.step(step, configure).map(|_| ()))?;
                if step == Step::Shutdown {
                    return Ok(());
                }
            }
            inputs = commands.next(), if active => {
                let Some((stamp, (pose, rail, state), (clearance, tensions))) = inputs else { return Ok(()) };
                let Some(tick) = managed.active() else { continue };
                crate::apply_updates(&mut updates, tick);
                match tick.command(stamp, (&pose, &rail, &state), (&clearance, &tensions)) {
                    Ok(output) => {
                        if let Some(refused) = &output.refused {
                            log.warn(refused);
                        }
                        crate::publish(&winch_cmd, "winch_cmd", output.command, &log);
                    }
                    Err(e) => log.warn(e),
                }
            }
            measured = measurements.next(), if active => {
                let Some((state, _)) = measured else { return Ok(()) };
                let Some(tick) = managed.active() else { continue };
                if !state_gate.admits(state.header.stamp) {
                    continue;
                }
                match tick.estimate(&state) {
                    Ok(found) => {
                        node.diagnostics().update(found.status);
                        crate::publish(&estimate, "pose", found.pose, &log);
                        crate::publish(&tf, "/tf", found.frames, &log);
                    }
                    Err(e) => state_warnings.warn(&log, e),
                }
            }
        }
    }
}
