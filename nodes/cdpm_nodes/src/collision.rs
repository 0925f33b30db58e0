//! `cdpm_collision_monitor`: the clearance of every cable pair at the commanded pose with the
//! measured carriages.

use cdpm_core::distance::{PairDistance, all_cable_pairs};
use cdpm_core::{CableGeometry, Pose, Robot};
use cdpm_msgs::cdpm::{Clearance, ClearancePair};
use cdpm_msgs::diagnostic_msgs::KeyValue;
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs::Header;
use cdpm_ros::RosNode;
use cdpm_ros::diagnostics::Level;
use cdpm_ros::names;
use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, ParamValue, Parameters};
use futures::StreamExt;

/// Distances of all pairs; buffers reused from tick to tick.
#[derive(Debug, Clone)]
pub struct Monitor {
    geometry: CableGeometry,
    pairs: Vec<PairDistance>,
}

impl Monitor {
    /// A monitor for `robot`.
    pub fn new(robot: &Robot) -> Self {
        Self {
            geometry: CableGeometry::new(robot),
            pairs: Vec::new(),
        }
    }

    /// All cable pairs at `pose` with carriages at `heights`.
    pub fn pairs(&mut self, robot: &Robot, pose: &Pose, heights: &[f64]) -> &[PairDistance] {
        self.geometry.update(robot, pose, heights);
        all_cable_pairs(&self.geometry, &mut self.pairs);
        &self.pairs
    }
}

/// The `clearance` message for `pairs`.
pub fn clearance_message(
    robot: &Robot,
    header: Header,
    pairs: &[PairDistance],
    threshold: f64,
) -> Clearance {
    let pairs = pairs
        .iter()
        .map(|p| ClearancePair {
            kind: ClearancePair::CABLE_CABLE,
            cable_a: robot.cables[p.i].name.clone(),
            cable_b: robot.cables[p.j].name.clone(),
            person: String::new(),
            limb: String::new(),
            distance: p.closest.distance,
            threshold,
            point_a: p.closest.on_first.into(),
            point_b: p.closest.on_second.into(),
        })
        .collect();
    Clearance { header, pairs }
}

/// Parameters of `cdpm_collision_monitor`.
#[derive(Clone, Debug, PartialEq)]
pub struct CollisionConfig {
    /// Robot file.
    pub robot_file: String,
    /// Pairs closer than this are too close (m); reported with each pair.
    pub threshold_m: f64,
    /// World frame.
    pub frame_id: String,
}

impl Default for CollisionConfig {
    fn default() -> Self {
        Self {
            robot_file: String::new(),
            threshold_m: 0.132,
            frame_id: "world".into(),
        }
    }
}

impl NodeConfig for CollisionConfig {
    fn declare(&self) -> Vec<ParamSpec> {
        vec![
            crate::robot_file_spec(&self.robot_file),
            ParamSpec::new(
                "threshold_m",
                ParamValue::Double(self.threshold_m),
                "pair distance below which cables are too close, m",
            )
            .double_range(0.0, 10.0)
            .live(),
            crate::frame_id_spec(&self.frame_id),
        ]
    }

    fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        Ok(Self {
            robot_file: crate::robot_file_param(p)?,
            threshold_m: p.double("threshold_m")?,
            frame_id: p.string("frame_id")?,
        })
    }
}

/// Runs the node: one `clearance` per tick, from `pose_cmd(k)` and `joint_states(k)`.
pub async fn serve(node: &mut RosNode<CollisionConfig>) -> Result<(), String> {
    let config = node.config();
    let robot = crate::load_robot(&config.robot_file)?;
    let log = node.log().clone();
    let clearance = node.publisher::<Clearance>(&names::CLEARANCE)?;
    node.publishers_ready().await?;
    let poses = node.subscription::<PoseStamped>(&names::POSE_CMD)?;
    let states = node.subscription::<JointState>(&names::JOINT_STATES)?;
    let updates = node.config_updates();
    let mut monitor = Monitor::new(&robot);
    let mut ticks = 0_u64;
    let mut refused = 0_u64;
    let mut ticks_stream = std::pin::pin!(crate::pairing::matched(&poses, &states, log.clone()));
    while let Some((stamp, pose, state)) = ticks_stream.next().await {
        let inputs = crate::pose_from_msg(&pose.pose)
            .map_err(|e| format!("pose_cmd: {e}"))
            .and_then(|pose| Ok((pose, crate::joints::measured(&robot, &state)?)));
        let (pose, measured) = match inputs {
            Ok(inputs) => inputs,
            Err(e) => {
                refused += 1;
                log.warn(format!(
                    "tick at {} s dropped: {e}",
                    crate::stamp::seconds(stamp)
                ));
                continue;
            }
        };
        let threshold = updates.borrow().threshold_m;
        let pairs = monitor.pairs(&robot, &pose, &measured.heights);
        let closest = pairs
            .iter()
            .map(|p| p.closest.distance)
            .fold(f64::INFINITY, f64::min);
        let header = Header::new(stamp, config.frame_id.clone());
        crate::publish(
            &clearance,
            "clearance",
            clearance_message(&robot, header, pairs, threshold),
            &log,
        );
        ticks += 1;
        let level = if closest < threshold {
            Level::Warn
        } else {
            Level::Ok
        };
        node.diagnostics().update(
            level,
            format!("closest pair {closest:.4} m (threshold {threshold} m)"),
            vec![
                KeyValue::new("ticks", ticks),
                KeyValue::new("closest_m", closest),
                KeyValue::new("refused_inputs", refused),
            ],
        );
    }
    Ok(())
}
