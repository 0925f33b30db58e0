//! The tension node on DDS: `pose_cmd(k)`, `rail_cmd(k)` and `joint_states(k)` in,
//! `tensions(k)` out.

use cdpm_msgs::cdpm::{CableTensions, RailCommand};
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_ros::{RosNode, names};
use futures::StreamExt;

use super::{TensionConfig, TensionTick};

/// Runs the node: one `tensions` per tick.
pub async fn serve(node: &mut RosNode<TensionConfig>) -> Result<(), String> {
    let config = node.config();
    let robot = crate::load_robot(&config.robot_file)?;
    let log = node.log().clone();
    let node_clock = node.clock().clone();
    let tensions = node.publisher::<CableTensions>(&names::TENSIONS)?;
    node.publishers_ready().await?;
    let poses = node.tick_subscription::<PoseStamped>(&names::POSE_CMD)?;
    let rails = node.tick_subscription::<RailCommand>(&names::RAIL_CMD)?;
    let states = node.tick_subscription::<JointState>(&names::JOINT_STATES)?;
    let mut updates = node.config_updates();
    let mut tick = TensionTick::new(robot, &config);
    let mut ticks = std::pin::pin!(crate::pairing::matched3(
        &poses,
        &rails,
        &states,
        log.clone(),
        &node_clock
    ));
    while let Some((stamp, pose, rail, state)) = ticks.next().await {
        crate::apply_updates(&mut updates, &mut tick);
        match tick.tick(stamp, &pose, &rail, &state) {
            Ok((message, status)) => {
                node.diagnostics().update(status);
                crate::publish(&tensions, "tensions", message, &log);
            }
            Err(e) => log.warn(e),
        }
    }
    Ok(())
}
