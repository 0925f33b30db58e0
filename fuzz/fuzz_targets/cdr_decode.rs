//! CDR bytes as a node receives them: the first byte picks the type, the rest is decoded, and
//! what decodes goes through the checks the subscribing node applies (joint_states read by name,
//! poses converted and validated, commands checked, winch lengths stepped through the plant).
//! Nothing may panic.
#![no_main]

use std::sync::OnceLock;

use byteorder::LittleEndian;
use cdpm_core::Robot;
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{
    CableTensions, Clearance, MotionHold, RailCommand, ReconfigurationEvent, WinchCommand,
};
use cdpm_msgs::diagnostic_msgs::DiagnosticArray;
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::rcl_interfaces::Log;
use cdpm_msgs::rosgraph_msgs::Clock;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs;
use cdpm_msgs::tf2_msgs::TFMessage;
use cdpm_nodes::kinematics::Winches;
use cdpm_nodes::plant::{Carriages, Plant};
use cdpm_nodes::rails::RailModel;
use libfuzzer_sys::fuzz_target;

fn robot() -> &'static Robot {
    static ROBOT: OnceLock<Robot> = OnceLock::new();
    ROBOT.get_or_init(|| {
        Robot::load(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../params/robots/thesis_8cable.yaml"
        ))
        .expect("the thesis robot file")
    })
}

fn decode<M: serde::de::DeserializeOwned>(bytes: &[u8]) -> Option<M> {
    cdr_encoding::from_bytes::<M, LittleEndian>(bytes)
        .ok()
        .map(|(message, _)| message)
}

fuzz_target!(|data: &[u8]| {
    let Some((&kind, bytes)) = data.split_first() else {
        return;
    };
    let robot = robot();
    match kind % 14 {
        0 => {
            if let Some(state) = decode::<JointState>(bytes) {
                let _ = cdpm_nodes::joints::measured(robot, &state);
            }
        }
        1 => {
            if let Some(pose) = decode::<PoseStamped>(bytes)
                && let Ok(pose) = cdpm_nodes::pose_from_msg(&pose.pose)
            {
                let mut winches = Winches::new(robot);
                let _ = winches.tick(robot, 0, &pose, &robot.home_heights());
                let _ = winches.tick(robot, 100_000_000, &pose, &robot.home_heights());
            }
        }
        2 => {
            if let Some(rail) = decode::<RailCommand>(bytes) {
                let _ = robot.check_heights(&rail.height);
            }
        }
        3 => {
            if let Some(winch) = decode::<WinchCommand>(bytes)
                && winch.length.len() == robot.cable_count()
            {
                let start = cdpm_core::Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]);
                let heights = robot.home_heights();
                if let Ok(mut plant) = Plant::new(robot, RailModel::Ideal, start, &heights) {
                    let _ = plant.step(0.1, &winch.length, Carriages::Follow(&heights));
                }
            }
        }
        4 => {
            let _ = decode::<std_msgs::Bool>(bytes);
        }
        5 => {
            let _ = decode::<Clock>(bytes);
        }
        6 => {
            let _ = decode::<MotionHold>(bytes);
        }
        7 => {
            let _ = decode::<Clearance>(bytes);
        }
        8 => {
            let _ = decode::<CableTensions>(bytes);
        }
        9 => {
            let _ = decode::<ReconfigurationEvent>(bytes);
        }
        10 => {
            let _ = decode::<DiagnosticArray>(bytes);
        }
        11 => {
            let _ = decode::<TFMessage>(bytes);
        }
        12 => {
            let _ = decode::<Log>(bytes);
        }
        _ => {
            let _ = decode::<std_msgs::String>(bytes);
            let _ = decode::<Time>(bytes);
        }
    }
});
