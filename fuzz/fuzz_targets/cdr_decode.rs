//! CDR bytes as a node receives them: the first byte picks the type, the rest is decoded, and
//! what decodes goes through the tick of the node that subscribes to it (joint_states through
//! the collision monitor, poses through the kinematics' command checks, winch and rail commands
//! through the plant's step, clearances through the reconfiguration rule, pause requests and
//! stop notices through the trajectory, transforms through the TF buffer, Azure Kinect markers,
//! ZED objects, ROS4HRI body lists with their frames and native skeletons through the collision
//! monitor's adapters and its tick, lifecycle requests through the lifecycle machine). Nothing
//! may panic.
#![no_main]

use std::sync::OnceLock;

use byteorder::LittleEndian;
use cdpm_core::Robot;
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{
    CableTensions, Clearance, HumanSkeletonArray, MotionHold, RailCommand, ReconfigurationEvent,
    WinchCommand,
};
use cdpm_msgs::diagnostic_msgs::DiagnosticArray;
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::hri_msgs::IdsList;
use cdpm_msgs::lifecycle_msgs::ChangeStateRequest;
use cdpm_msgs::rcl_interfaces::Log;
use cdpm_msgs::rosgraph_msgs::Clock;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs;
use cdpm_msgs::tf2_msgs::TFMessage;
use cdpm_msgs::visualization_msgs::MarkerArray;
use cdpm_msgs::zed_msgs::ObjectsStamped;
use cdpm_core::Pose;
use cdpm_core::carriages::RailModelKind;
use cdpm_core::simulate::Policy;
use cdpm_core::reconfig::ThesisRuleConfig;
use cdpm_msgs::std_msgs::Header;
use cdpm_nodes::collision_monitor::kinect::from_azure_kinect;
use cdpm_nodes::collision_monitor::ros4hri::{PendingBodies, Placement};
use cdpm_nodes::collision_monitor::skeletons::{self, checked_native};
use cdpm_nodes::collision_monitor::zed::from_zed;
use cdpm_nodes::collision_monitor::{CollisionConfig, CollisionTick};
use cdpm_nodes::kinematics::Winches;
use cdpm_nodes::plant::{PlantConfig, PlantTick};
use cdpm_nodes::tf_buffer::TfBuffer;
use cdpm_nodes::reconfiguration::{MotionAhead, ReconfigurationTick, Reconfigurator};
use cdpm_nodes::trajectory::{Source, TrajectoryConfig, TrajectoryTick};
use cdpm_ros::lifecycle::Machine;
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

/// Tick 0's commanded pose, at the box centre, and the robot at rest there.
fn at_rest(robot: &Robot) -> (PoseStamped, JointState) {
    let pose = Pose::from_position(robot.workspace_box.center());
    let header = Header::new(Time::default(), "");
    let state = cdpm_nodes::joints::at_rest(robot, header, &pose, &robot.home_heights());
    let pose = PoseStamped {
        header: Header::new(Time::default(), "world"),
        pose: cdpm_nodes::pose_to_msg(&pose),
    };
    (pose, state)
}

/// The people of a decoded skeleton message measured against the robot at rest, as the
/// collision monitor does when it arrives.
fn measure(robot: &Robot, message: &HumanSkeletonArray) {
    let config = CollisionConfig::default();
    let people = checked_native(message)
        .and_then(|()| skeletons::measure(message, &config.frames(), &TfBuffer::default(), config.tracker_uncertainty_m))
        .map(|(people, _)| people);
    let (pose, state) = at_rest(robot);
    let mut monitor = CollisionTick::new(robot.clone(), &config);
    let _ = monitor.tick(state.header.stamp, &pose, &state, people.as_deref().map_err(Clone::clone));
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
    match kind % 19 {
        0 => {
            if let Some(state) = decode::<JointState>(bytes) {
                let (pose, _) = at_rest(robot);
                let mut monitor = CollisionTick::new(robot.clone(), &CollisionConfig::default());
                let _ = monitor.tick(state.header.stamp, &pose, &state, Ok(&[]));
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
        2 | 3 => {
            let config = PlantConfig {
                initial_pose: Pose::from_position(robot.workspace_box.center()),
                ..PlantConfig::default()
            };
            let mut plant = PlantTick::new(robot.clone(), &config, Time::default()).expect("the plant at rest");
            let now = std::time::Instant::now();
            plant.reset_estop(now).expect("nothing holds the e-stop");
            if kind % 19 == 2 {
                if let Some(rail) = decode::<RailCommand>(bytes) {
                    let _ = plant.rail(rail);
                }
            } else if let Some(winch) = decode::<WinchCommand>(bytes) {
                let _ = plant.winch(winch, now, 0);
            }
            let _ = plant.step(now, plant.next_on_schedule());
            let _ = plant.outputs();
        }
        4 => {
            let _ = decode::<std_msgs::Bool>(bytes);
        }
        5 => {
            let _ = decode::<Clock>(bytes);
        }
        6 => {
            if let Some(hold) = decode::<MotionHold>(bytes) {
                let config = TrajectoryConfig::default();
                let source = Source::of(&config).expect("an operator source");
                let mut trajectory = TrajectoryTick::new(source, &config);
                let now = std::time::Instant::now();
                trajectory.tick_heard(Time::default(), now);
                trajectory.plant_hold(&hold);
                trajectory.motion_hold(&hold);
                trajectory.tick_heard(Time::from_nanos(100_000_000), now);
                let _ = trajectory.commands(now);
            }
        }
        7 => {
            if let Some(clearance) = decode::<Clearance>(bytes) {
                let (pose, state) = at_rest(robot);
                let policy = Policy::Thesis(ThesisRuleConfig::new(0.132));
                let rails = RailModelKind::SecondOrder;
                let motion = MotionAhead::Velocity(None);
                let rule = Reconfigurator::new(&policy, rails, 0.01, motion, 0.1, 0.35);
                let mut node = ReconfigurationTick::new(robot.clone(), rule, "world");
                let _ = node.tick(clearance.header.stamp, &pose, &state, &clearance);
            }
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
            if let Some(transforms) = decode::<TFMessage>(bytes) {
                let mut tf = TfBuffer::default();
                let _ = tf.insert(&transforms, false);
                let _ = tf.insert(&transforms, true);
                for t in &transforms.transforms {
                    let _ = tf.lookup("world", &t.child_frame_id, t.header.stamp.to_nanos());
                }
            }
        }
        12 => {
            let _ = decode::<Log>(bytes);
        }
        13 => {
            if let Some(markers) = decode::<MarkerArray>(bytes)
                && let Ok(skeletons) = from_azure_kinect(&markers)
            {
                measure(robot, &skeletons);
            }
        }
        14 => {
            if let Some(skeletons) = decode::<HumanSkeletonArray>(bytes) {
                measure(robot, &skeletons);
            }
        }
        15 => {
            if let Some(objects) = decode::<ObjectsStamped>(bytes)
                && let Ok(skeletons) = from_zed(&objects)
            {
                measure(robot, &skeletons);
            }
        }
        16 => {
            if let Some((transforms, list)) = decode::<(TFMessage, IdsList)>(bytes) {
                let mut tf = TfBuffer::default();
                let _ = tf.insert(&transforms, false);
                let mut bodies = PendingBodies::default();
                if bodies.offer(list).is_ok() {
                    for placement in bodies.placed(&tf, "world") {
                        if let Placement::Placed(skeletons) = placement {
                            measure(robot, &skeletons);
                        }
                    }
                }
            }
        }
        17 => {
            // A lifecycle request, as a managed node's ~/change_state takes it, tried from each
            // primary state it leads to.
            if let Some(request) = decode::<ChangeStateRequest>(bytes) {
                let mut machine = Machine::default();
                for _ in 0..4 {
                    if machine.begin(&request.transition).is_ok() {
                        let _ = machine.finish(true);
                    }
                }
            }
        }
        _ => {
            let _ = decode::<std_msgs::String>(bytes);
            let _ = decode::<Time>(bytes);
        }
    }
});
