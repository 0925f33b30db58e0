//! The reconfiguration node on DDS: `pose_cmd(k)`, `joint_states(k)` and `clearance(k)` in;
//! `rail_cmd(k)`, `events` and `motion_hold(k)` out.

use cdpm_msgs::cdpm::{Clearance, MotionHold, RailCommand, ReconfigurationEvent};
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_ros::{RosNode, names};
use futures::StreamExt;

use super::{ReconfigurationConfig, ReconfigurationTick, Reconfigurator, motion_ahead};

/// Runs the node: per tick, `rail_cmd`, the decision's `events` and `motion_hold`.
pub async fn serve(node: &mut RosNode<ReconfigurationConfig>) -> Result<(), String> {
    let config = node.config();
    let robot = crate::load_robot(&config.robot_file)?;
    let log = node.log().clone();
    let node_clock = node.clock().clone();
    let rail_cmd = node.publisher::<RailCommand>(&names::RAIL_CMD)?;
    let events = node.publisher::<ReconfigurationEvent>(&names::EVENTS)?;
    let motion_hold = node.publisher::<MotionHold>(&names::MOTION_HOLD)?;
    node.publishers_ready().await?;
    let poses = node.tick_subscription::<PoseStamped>(&names::POSE_CMD)?;
    let states = node.tick_subscription::<JointState>(&names::JOINT_STATES)?;
    let clearances = node.tick_subscription::<Clearance>(&names::CLEARANCE)?;
    let rule = Reconfigurator::new(
        &config.rule(),
        config.predictive.rails,
        config.hold_tolerance_m,
        motion_ahead(&config.trajectory_file)?,
        config.lookahead_step_s,
        config.human_threshold_m,
    );
    let mut tick = ReconfigurationTick::new(robot, rule, &config.frame_id);
    let mut ticks = std::pin::pin!(crate::pairing::matched3(
        &poses,
        &states,
        &clearances,
        log.clone(),
        &node_clock
    ));
    while let Some((stamp, pose, state, clearance)) = ticks.next().await {
        let output = match tick.tick(stamp, &pose, &state, &clearance) {
            Ok(output) => output,
            Err(e) => {
                log.warn(format!("tick at {} s dropped: {e}", tick.run_time(stamp)));
                continue;
            }
        };
        for warning in &output.warnings {
            log.warn(warning);
        }
        for event in output.events {
            crate::publish(&events, "events", event, &log);
        }
        crate::publish(&rail_cmd, "rail_cmd", output.rail, &log);
        crate::publish(&motion_hold, "motion_hold", output.motion_hold, &log);
        node.diagnostics().update(output.status);
    }
    Ok(())
}
