//! The plant on DDS: `/clock` and `joint_states` each tick, then the tick's commands applied
//! once they are in (lockstep) or when the tick's period ends (realtime).

use std::time::{Duration, Instant};

use cdpm_msgs::cdpm::{MotionHold, RailCommand, WinchCommand};
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::rosgraph_msgs::Clock;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs::Bool;
use cdpm_ros::clock::wall_time;
use cdpm_ros::{RosNode, names};
use futures::StreamExt;

use super::pacer::Pacer;
use super::{PlantConfig, PlantMode, PlantTick, TickOutcome};

/// Runs the plant.
pub async fn serve(node: &mut RosNode<PlantConfig>) -> Result<(), String> {
    let config = node.config();
    let robot = crate::load_robot(&config.robot_file)?;
    let log = node.log().clone();
    let mut tick = PlantTick::new(robot, &config)?;
    let clock = node.publisher::<Clock>(&names::CLOCK)?;
    let joint_states = node.publisher::<JointState>(&names::JOINT_STATES)?;
    let plant_hold = node.publisher::<MotionHold>(&names::PLANT_HOLD)?;
    node.publishers_ready().await?;
    let winch = node.subscription::<WinchCommand>(&names::WINCH_CMD)?;
    let rail = node.subscription::<RailCommand>(&names::RAIL_CMD)?;
    let estop = node.subscription::<Bool>(&names::ESTOP)?;
    // Only for the command latency in the diagnostics.
    let pose_cmd = node.subscription::<PoseStamped>(&names::POSE_CMD)?;
    let mut winch = std::pin::pin!(winch.decoded(&log));
    let mut rail = std::pin::pin!(rail.decoded(&log));
    let mut estop = std::pin::pin!(estop.decoded(&log));
    let mut pose_cmd = std::pin::pin!(pose_cmd.decoded(&log));
    let lockstep = config.mode == PlantMode::Lockstep;
    let period = Duration::from_nanos(crate::stamp::tick_nanos(config.rate_hz).unsigned_abs());
    let mut pacer = Pacer::start(period, !lockstep);
    let mut updates = node.config_updates();
    loop {
        let (clock_now, state) = tick.outputs();
        crate::publish(&clock, "/clock", clock_now, &log);
        crate::publish(&joint_states, "joint_states", state, &log);

        // Wait for this tick's commands (lockstep) or for the next tick (realtime).
        let deadline = tokio::time::sleep(Duration::from_secs_f64(config.lockstep_timeout_s));
        let mut deadline = std::pin::pin!(deadline);
        while !(lockstep && tick.ready()) {
            tokio::select! {
                received = winch.next() => match received {
                    Some((command, _)) => if let Err(e) = tick.winch(command, Instant::now(), wall_time().to_nanos()) {
                        log.warn(format!("winch_cmd dropped: {e}"));
                    },
                    None => return Err("winch_cmd subscription ended".into()),
                },
                received = rail.next() => match received {
                    Some((command, _)) => if let Err(e) = tick.rail(command) {
                        log.warn(format!("rail_cmd dropped: {e}"));
                    },
                    None => return Err("rail_cmd subscription ended".into()),
                },
                received = pose_cmd.next() => match received {
                    Some((pose, info)) => if let Some(published) = info.source_timestamp() {
                        tick.pose_published(pose.header.stamp, published.to_nanos());
                    },
                    None => return Err("pose_cmd subscription ended".into()),
                },
                received = estop.next() => match received {
                    Some((message, _)) => tick.estop(message.data),
                    None => return Err("estop subscription ended".into()),
                },
                _ = pacer.tick() => break,
                _ = &mut deadline, if lockstep => {
                    return Err(format!(
                        "lockstep: no {} for tick {} (t = {} s) within {} s; aborting the run",
                        tick.missing().join(" or "),
                        tick.ticks_run(),
                        crate::stamp::seconds(tick.stamp()),
                        config.lockstep_timeout_s
                    ));
                }
            }
        }

        crate::apply_updates(&mut updates, &mut tick);
        let step = tick.step(Instant::now());
        if let Some(notice) = step.notice {
            crate::publish(&plant_hold, "plant_hold", notice, &log);
        }
        if !matches!(step.outcome, TickOutcome::Moved | TickOutcome::NoCommand) {
            log.warn(format!("tick {}: {}", step.tick, step.outcome));
        }
        node.diagnostics().update(step.status);
        if config.ticks > 0 && tick.ticks_run() >= config.ticks {
            log.info(tick.summary());
            return Ok(());
        }
    }
}
