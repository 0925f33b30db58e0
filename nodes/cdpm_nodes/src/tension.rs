//! `cdpm_tension`: the tension allocation for the commanded pose with the carriages where they
//! will be after the tick's rail command (as `cdpm_kinematics` predicts them), margin
//! included (thesis 3.3; the fast exact method for 8 cables, clarabel otherwise).

use cdpm_core::tension::{Method, Objective, TensionAllocator};
use cdpm_core::{CableGeometry, Robot};
use cdpm_msgs::cdpm::{CableTensions, RailCommand};
use cdpm_msgs::diagnostic_msgs::KeyValue;
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs::Header;
use cdpm_ros::RosNode;
use cdpm_ros::diagnostics::Level;
use cdpm_ros::names;
use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, ParamValue, Parameters};
use futures::StreamExt;

use crate::rails::{CarriagePrediction, RailModel};

/// Parameters of `cdpm_tension`.
#[derive(Clone, Debug, PartialEq)]
pub struct TensionConfig {
    /// Robot file.
    pub robot_file: String,
    /// `fast`, `qp` or `lp`.
    pub method: String,
    /// `min_norm` or `centered`.
    pub objective: String,
    /// World frame.
    pub frame_id: String,
    /// How the plant's carriages follow their set-points (`ideal` or `second_order`).
    pub rail_model: String,
    /// The plant's tick rate, Hz.
    pub rate_hz: f64,
}

impl Default for TensionConfig {
    fn default() -> Self {
        Self {
            robot_file: String::new(),
            method: "fast".into(),
            objective: "min_norm".into(),
            frame_id: "world".into(),
            rail_model: "ideal".into(),
            rate_hz: 10.0,
        }
    }
}

impl NodeConfig for TensionConfig {
    fn declare(&self) -> Vec<ParamSpec> {
        vec![
            crate::robot_file_spec(&self.robot_file),
            ParamSpec::new(
                "method",
                ParamValue::String(self.method.clone()),
                "fast (exact, 8 cables), qp or lp (clarabel)",
            )
            .choices(&["fast", "qp", "lp"])
            .live(),
            ParamSpec::new(
                "objective",
                ParamValue::String(self.objective.clone()),
                "minimum-norm tensions, or centred between the limits",
            )
            .choices(&["min_norm", "centered"]),
            crate::frame_id_spec(&self.frame_id),
            crate::rail_model_spec(&self.rail_model, crate::kinematics::PREDICTED_CARRIAGES),
            crate::rate_hz_spec(self.rate_hz, crate::kinematics::PLANT_RATE),
        ]
    }

    fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        Ok(Self {
            robot_file: crate::robot_file_param(p)?,
            method: p.string("method")?,
            objective: p.string("objective")?,
            frame_id: p.string("frame_id")?,
            rail_model: p.string("rail_model")?,
            rate_hz: p.double("rate_hz")?,
        })
    }
}

fn method(name: &str) -> Method {
    match name {
        "qp" => Method::Qp,
        "lp" => Method::Lp,
        _ => Method::Fast,
    }
}

/// Runs the node: one `tensions` per tick from `pose_cmd(k)` and `rail_cmd(k)`.
pub async fn serve(node: &mut RosNode<TensionConfig>) -> Result<(), String> {
    let config = node.config();
    let robot: Robot = crate::load_robot(&config.robot_file)?;
    let log = node.log().clone();
    let tensions = node.publisher::<CableTensions>(&names::TENSIONS)?;
    node.publishers_ready().await?;
    let poses = node.subscription::<PoseStamped>(&names::POSE_CMD)?;
    let rails = node.subscription::<RailCommand>(&names::RAIL_CMD)?;
    let states = node.subscription::<JointState>(&names::JOINT_STATES)?;
    let prediction =
        CarriagePrediction::new(RailModel::named(&config.rail_model, &robot), config.rate_hz);
    let updates = node.config_updates();
    let objective = if config.objective == "centered" {
        Objective::Centered
    } else {
        Objective::MinimumNorm
    };
    let mut allocator = TensionAllocator::new(&robot, objective);
    let mut geometry = CableGeometry::new(&robot);
    let cable_names: Vec<String> = robot.cables.iter().map(|c| c.name.clone()).collect();
    let mut infeasible = 0_u64;
    let mut ticks_stream = std::pin::pin!(crate::pairing::matched3(
        &poses,
        &rails,
        &states,
        log.clone()
    ));
    while let Some((stamp, pose, rail, state)) = ticks_stream.next().await {
        let t = crate::stamp::seconds(stamp);
        let pose = match crate::pose_from_msg(&pose.pose) {
            Ok(pose) => pose,
            Err(e) => {
                log.warn(format!("pose_cmd at {t} s dropped: {e}"));
                continue;
            }
        };
        let heights = match prediction.for_tick(&robot, &rail, &state) {
            Ok(heights) => heights,
            Err(e) => {
                log.warn(format!("tick at {t} s skipped: {e}"));
                continue;
            }
        };
        geometry.update(&robot, &pose, &heights);
        let chosen = method(&updates.borrow().method);
        let allocation = allocator.solve(&geometry.structure, chosen);
        infeasible += u64::from(!allocation.feasible);
        let message = CableTensions {
            header: Header::new(stamp, config.frame_id.clone()),
            name: cable_names.clone(),
            tension: allocation.tensions.clone(),
            feasible: allocation.feasible,
            margin: allocation.margin,
            method: updates.borrow().method.clone(),
        };
        let level = if allocation.feasible {
            Level::Ok
        } else {
            Level::Warn
        };
        node.diagnostics().update(
            level,
            format!("margin {:.2} N", allocation.margin),
            vec![
                KeyValue::new("margin_n", allocation.margin),
                KeyValue::new("infeasible_ticks", infeasible),
            ],
        );
        crate::publish(&tensions, "tensions", message, &log);
    }
    Ok(())
}
