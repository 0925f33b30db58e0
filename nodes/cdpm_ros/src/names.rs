//! Every topic the cdpm graph uses, in one table, and how a node resolves a name: relative names
//! go under the node's namespace (`/cdpm` in our launch files), `~/x` under the node itself, then
//! the `-r from:=to` remaps apply (the first rule whose resolved `from` equals the name wins).

use ros2_client::Name;

use crate::args::{Remap, Scoped};
use crate::qos::Purpose;

/// One topic: its name as the code spells it, its type, its QoS purpose, what it carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TopicSpec {
    /// Name, relative unless it is one of the ROS-wide topics.
    pub name: &'static str,
    /// ROS 2 interface, e.g. `sensor_msgs/msg/JointState`.
    pub interface: &'static str,
    /// QoS.
    pub purpose: Purpose,
    /// What flows on it.
    pub description: &'static str,
}

const fn topic(
    name: &'static str,
    interface: &'static str,
    purpose: Purpose,
    description: &'static str,
) -> TopicSpec {
    TopicSpec {
        name,
        interface,
        purpose,
        description,
    }
}

/// The commanded platform pose.
pub const POSE_CMD: TopicSpec = topic(
    "pose_cmd",
    "geometry_msgs/msg/PoseStamped",
    Purpose::Lockstep,
    "commanded platform pose, one per tick (world frame)",
);
/// An operator's target pose, forwarded by the trajectory node while fresh. A stream where
/// only the newest counts, subscribed best effort so that any publisher matches (a tracker or
/// teleop device often publishes best effort).
pub const TARGET_POSE: TopicSpec = topic(
    "target_pose",
    "geometry_msgs/msg/PoseStamped",
    Purpose::Sensor,
    "operator's target pose (world frame)",
);
/// Measured cable lengths, rates and tensions, and carriage heights.
pub const JOINT_STATES: TopicSpec = topic(
    "joint_states",
    "sensor_msgs/msg/JointState",
    Purpose::Lockstep,
    "per cable: length (m), rate (m/s), tension (N); per carriage: height (m)",
);
/// Clearance of every monitored pair.
pub const CLEARANCE: TopicSpec = topic(
    "clearance",
    "cdpm_msgs/msg/Clearance",
    Purpose::Lockstep,
    "distance and closest points of every cable-cable and cable-human pair",
);
/// Skeletons in the native format, from a tracker adapter or `cdpm_human_sim`.
pub const TRACKER_SKELETONS: TopicSpec = topic(
    "tracker/skeletons",
    "cdpm_msgs/msg/HumanSkeletonArray",
    Purpose::Lockstep,
    "people a tracker sees (skeleton_input native), in any frame the monitor can place",
);
/// An Azure Kinect's bodies, as its ROS driver publishes them.
pub const BODY_TRACKING_DATA: TopicSpec = topic(
    "/body_tracking_data",
    "visualization_msgs/msg/MarkerArray",
    Purpose::Lockstep,
    "Azure Kinect body tracking: 32 spheres per body, id = body·100 + joint (skeleton_input azure_kinect)",
);
/// A ZED camera's bodies, as its ROS wrapper (5.x) publishes them for a camera named `zed`
/// (remap it for another name).
pub const ZED_SKELETONS: TopicSpec = topic(
    "/zed/zed_node/body_trk/skeletons",
    "zed_msgs/msg/ObjectsStamped",
    Purpose::Lockstep,
    "ZED body tracking: per person its tracking state and body-format keypoints (skeleton_input zed)",
);
/// The same topic as the ZED wrapper 4.x publishes it, under its package's old name; not in
/// [`TOPICS`], which names each topic once.
pub const ZED_INTERFACES_SKELETONS: TopicSpec = topic(
    "/zed/zed_node/body_trk/skeletons",
    "zed_interfaces/msg/ObjectsStamped",
    Purpose::Lockstep,
    "ZED body tracking, wrapper 4.x (skeleton_input zed_interfaces)",
);
/// The bodies a ROS4HRI (REP-155) tracker sees; their joints are TF frames `<link>_<id>`.
pub const HUMANS_BODIES_TRACKED: TopicSpec = topic(
    "/humans/bodies/tracked",
    "hri_msgs/msg/IdsList",
    Purpose::Lockstep,
    "ROS4HRI: ids of the bodies tracked, each placed by its TF frames (skeleton_input ros4hri)",
);
/// The people the collision monitor measures the cables against.
pub const SKELETONS: TopicSpec = topic(
    "skeletons",
    "cdpm_msgs/msg/HumanSkeletonArray",
    Purpose::Status,
    "every skeleton sample the monitor read, on the canonical joints and limbs",
);
/// Commanded carriage heights.
pub const RAIL_CMD: TopicSpec = topic(
    "rail_cmd",
    "cdpm_msgs/msg/RailCommand",
    Purpose::Lockstep,
    "commanded carriage heights (m)",
);
/// Reconfiguration decisions.
pub const EVENTS: TopicSpec = topic(
    "events",
    "cdpm_msgs/msg/ReconfigurationEvent",
    Purpose::Lockstep,
    "one message per reconfiguration decision",
);
/// Trajectory pause requests.
pub const MOTION_HOLD: TopicSpec = topic(
    "motion_hold",
    "cdpm_msgs/msg/MotionHold",
    Purpose::Lockstep,
    "asks the trajectory to time-scale to a stop while carriages move",
);
/// The plant's stops, for the trajectory to pause on.
pub const PLANT_HOLD: TopicSpec = topic(
    "plant_hold",
    "cdpm_msgs/msg/MotionHold",
    Purpose::Latched,
    "the plant becomes stopped or moves again (on change); while stopped, the stamp is the tick whose command the platform stands at",
);
/// Commanded cable lengths.
pub const WINCH_CMD: TopicSpec = topic(
    "winch_cmd",
    "cdpm_msgs/msg/WinchCommand",
    Purpose::Lockstep,
    "commanded cable lengths (m) and rates (m/s)",
);
/// The command guard's set-points for ros2_control's forward_command_controller.
pub const HARDWARE_COMMANDS: TopicSpec = topic(
    "hardware_commands",
    "std_msgs/msg/Float64MultiArray",
    Purpose::Command,
    "the guarded winch and carriage set-points, one per hardware joint (remap to <controller>/commands)",
);
/// The command guard's set-points for ros2_control's joint_trajectory_controller.
pub const HARDWARE_TRAJECTORY: TopicSpec = topic(
    "hardware_trajectory",
    "trajectory_msgs/msg/JointTrajectory",
    Purpose::Command,
    "the guarded set-points as one point a period ahead (remap to <controller>/joint_trajectory)",
);
/// Estimated platform pose.
pub const POSE: TopicSpec = topic(
    "pose",
    "geometry_msgs/msg/PoseStamped",
    Purpose::Lockstep,
    "platform pose estimated by forward kinematics from the measured lengths",
);
/// Tension allocation.
pub const TENSIONS: TopicSpec = topic(
    "tensions",
    "cdpm_msgs/msg/CableTensions",
    Purpose::Lockstep,
    "tension allocation for the commanded pose, with its margin",
);
/// Emergency stop.
pub const ESTOP: TopicSpec = topic(
    "estop",
    "std_msgs/msg/Bool",
    Purpose::Command,
    "true: the plant stops",
);
/// The frame, rails and carriages as URDF, for `robot_state_publisher` and RViz.
pub const ROBOT_DESCRIPTION: TopicSpec = topic(
    "robot_description",
    "std_msgs/msg/String",
    Purpose::Latched,
    "URDF of the frame, rails and carriages (a prismatic joint per carriage), transient-local",
);
/// The platform and its anchors as URDF: a second tree, placed by `world` → `platform`.
pub const PLATFORM_DESCRIPTION: TopicSpec = topic(
    "platform_description",
    "std_msgs/msg/String",
    Purpose::Latched,
    "URDF of the platform rooted at platform, an anchor_<i> frame per cable, transient-local",
);
/// The robot file, for late joiners.
pub const ROBOT_CONFIG: TopicSpec = topic(
    "robot_config",
    "std_msgs/msg/String",
    Purpose::Latched,
    "the robot file in use (YAML), transient-local",
);
/// Sim time.
pub const CLOCK: TopicSpec = topic(
    "/clock",
    "rosgraph_msgs/msg/Clock",
    Purpose::Clock,
    "simulation time, one per tick",
);
/// Moving frames.
pub const TF: TopicSpec = topic(
    "/tf",
    "tf2_msgs/msg/TFMessage",
    Purpose::Status,
    "platform and carriage frames",
);
/// The robot as RViz draws it.
pub const MARKERS: TopicSpec = topic(
    "markers",
    "visualization_msgs/msg/MarkerArray",
    Purpose::Status,
    "rails, carriages, cables coloured by tension, pairs below their threshold, people, platform",
);
/// The wrench-feasible workspace of the carriages as they stand.
pub const WORKSPACE: TopicSpec = topic(
    "workspace",
    "sensor_msgs/msg/PointCloud2",
    Purpose::Latched,
    "boundary shell of the wrench-feasible workspace (x, y, z, margin in N), after each rail change",
);
/// Fixed frames.
pub const TF_STATIC: TopicSpec = topic(
    "/tf_static",
    "tf2_msgs/msg/TFMessage",
    Purpose::Latched,
    "rail and frame geometry, transient-local",
);
/// Node health.
pub const DIAGNOSTICS: TopicSpec = topic(
    "/diagnostics",
    "diagnostic_msgs/msg/DiagnosticArray",
    Purpose::Status,
    "per node: OK/WARN/ERROR with key values",
);

/// Every node's log lines.
pub const ROSOUT: TopicSpec = topic(
    "/rosout",
    "rcl_interfaces/msg/Log",
    Purpose::Log,
    "log lines of every node (also on stderr), transient-local",
);

/// Every topic of the graph.
pub const TOPICS: &[TopicSpec] = &[
    POSE_CMD,
    TARGET_POSE,
    JOINT_STATES,
    CLEARANCE,
    TRACKER_SKELETONS,
    BODY_TRACKING_DATA,
    ZED_SKELETONS,
    HUMANS_BODIES_TRACKED,
    SKELETONS,
    RAIL_CMD,
    EVENTS,
    MOTION_HOLD,
    PLANT_HOLD,
    WINCH_CMD,
    HARDWARE_COMMANDS,
    HARDWARE_TRAJECTORY,
    POSE,
    TENSIONS,
    ESTOP,
    ROBOT_DESCRIPTION,
    PLATFORM_DESCRIPTION,
    ROBOT_CONFIG,
    CLOCK,
    TF,
    TF_STATIC,
    MARKERS,
    WORKSPACE,
    DIAGNOSTICS,
    ROSOUT,
];

/// The absolute names in the table: the ROS-wide topics, and the trackers' own.
pub const GLOBAL_TOPICS: &[&str] = &[
    "/clock",
    "/tf",
    "/tf_static",
    "/diagnostics",
    "/rosout",
    "/body_tracking_data",
    "/zed/zed_node/body_trk/skeletons",
    "/humans/bodies/tracked",
];

/// Resolves names for one node: namespace, private names and remaps.
#[derive(Clone, Debug)]
pub struct NameResolver {
    namespace: String,
    node_name: String,
    remaps: Vec<Remap>,
}

impl NameResolver {
    /// A resolver for node `node_name` in `namespace`, with the remaps that apply to it.
    pub fn new(namespace: &str, node_name: &str, remaps: &[Scoped<Remap>]) -> Self {
        let remaps = remaps
            .iter()
            .filter(|r| r.node.as_deref().is_none_or(|n| n == node_name))
            .map(|r| r.rule.clone())
            .collect();
        Self {
            namespace: namespace.to_owned(),
            node_name: node_name.to_owned(),
            remaps,
        }
    }

    /// The fully qualified name `name` stands for before remapping.
    pub fn expand(&self, name: &str) -> String {
        let namespace = self.namespace.trim_end_matches('/');
        if name.starts_with('/') {
            name.to_owned()
        } else if let Some(private) = name.strip_prefix("~/") {
            format!("{namespace}/{}/{private}", self.node_name)
        } else {
            format!("{namespace}/{name}")
        }
    }

    /// The fully qualified name `name` resolves to, remaps applied.
    pub fn resolve(&self, name: &str) -> String {
        let expanded = self.expand(name);
        self.remaps
            .iter()
            .find(|r| self.expand(&r.from) == expanded)
            .map_or(expanded, |r| self.expand(&r.to))
    }

    /// The resolved name as ros2-client's `Name`.
    pub fn resolve_name(&self, name: &str) -> Result<Name, String> {
        let resolved = self.resolve(name);
        Name::parse(&resolved).map_err(|e| {
            format!(
                "topic {name} resolves to {resolved}: {}",
                crate::args::describe_name_error(&e)
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_topic_name_is_a_valid_ros_name_relative_unless_global() {
        for spec in TOPICS {
            Name::parse(spec.name).unwrap_or_else(|e| panic!("{}: {e:?}", spec.name));
            let global = GLOBAL_TOPICS.contains(&spec.name);
            assert_eq!(spec.name.starts_with('/'), global, "{}", spec.name);
            assert!(spec.interface.contains("/msg/"), "{}", spec.interface);
        }
        let mut names: Vec<&str> = TOPICS.iter().map(|t| t.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), TOPICS.len(), "topic names are unique");
    }

    #[test]
    fn every_topic_type_has_a_definition_for_recordings() {
        for spec in TOPICS {
            assert!(
                cdpm_msgs::definitions::ros2msg_schema(spec.interface).is_some(),
                "{} ({}) has no ros2msg schema",
                spec.name,
                spec.interface
            );
        }
    }

    #[test]
    fn relative_private_and_absolute_names() {
        let r = NameResolver::new("/cdpm", "plant", &[]);
        assert_eq!(r.resolve("joint_states"), "/cdpm/joint_states");
        assert_eq!(r.resolve("~/debug"), "/cdpm/plant/debug");
        assert_eq!(r.resolve("/clock"), "/clock");
        assert_eq!(
            NameResolver::new("/", "plant", &[]).resolve("pose"),
            "/pose"
        );
    }

    #[test]
    fn remaps_match_resolved_names_and_respect_their_node() {
        let rule = |node: Option<&str>, from: &str, to: &str| Scoped {
            node: node.map(str::to_owned),
            rule: Remap {
                from: from.into(),
                to: to.into(),
            },
        };
        let remaps = [
            rule(None, "/cdpm/target_pose", "/operator/goal"),
            rule(Some("other"), "pose_cmd", "x"),
            rule(Some("plant"), "joint_states", "measured"),
        ];
        let r = NameResolver::new("/cdpm", "plant", &remaps);
        assert_eq!(r.resolve("target_pose"), "/operator/goal");
        assert_eq!(r.resolve("pose_cmd"), "/cdpm/pose_cmd");
        assert_eq!(r.resolve("joint_states"), "/cdpm/measured");
        assert!(r.resolve_name("joint_states").is_ok());
    }
}
