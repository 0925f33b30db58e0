//! The collision monitor on DDS: `pose_cmd(k)` and `joint_states(k)` in, `clearance(k)` out.

use cdpm_msgs::cdpm::Clearance;
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_ros::{RosNode, names};
use futures::StreamExt;

use super::{CollisionConfig, CollisionTick};

/// Runs the node: one `clearance` per tick.
pub async fn serve(node: &mut RosNode<CollisionConfig>) -> Result<(), String> {
    let config = node.config();
    let robot = crate::load_robot(&config.robot_file)?;
    let log = node.log().clone();
    let node_clock = node.clock().clone();
    let clearance = node.publisher::<Clearance>(&names::CLEARANCE)?;
    node.publishers_ready().await?;
    let poses = node.tick_subscription::<PoseStamped>(&names::POSE_CMD)?;
    let states = node.tick_subscription::<JointState>(&names::JOINT_STATES)?;
    let mut updates = node.config_updates();
    let mut tick = CollisionTick::new(robot, &config);
    let mut ticks = std::pin::pin!(crate::pairing::matched(
        &poses,
        &states,
        log.clone(),
        &node_clock
    ));
    let mut clock = crate::stamp::RunClock::default();
    while let Some((stamp, pose, state)) = ticks.next().await {
        let t = clock.tick(stamp);
        crate::apply_updates(&mut updates, &mut tick);
        match tick.tick(stamp, &pose, &state) {
            Ok((message, status)) => {
                crate::publish(&clearance, "clearance", message, &log);
                node.diagnostics().update(status);
            }
            Err(e) => log.warn(format!("tick at {t} s dropped: {e}")),
        }
    }
    Ok(())
}
