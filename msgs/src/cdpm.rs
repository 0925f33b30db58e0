//! Our own messages, `cdpm_msgs/msg/*`, defined by `msgs/msg/*.msg` (the files a ROS 2 user
//! builds with colcon). Units and meanings are documented in those files.

use serde::{Deserialize, Serialize};

use crate::geometry_msgs::Point;
use crate::ros_message;
use crate::std_msgs::Header;

/// `cdpm_msgs/msg/WinchCommand`: commanded cable lengths (m) and rates (m/s).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WinchCommand {
    /// Stamp of the tick the command belongs to.
    pub header: Header,
    /// Cable names.
    pub name: Vec<String>,
    /// Lengths, m.
    pub length: Vec<f64>,
    /// Rates of change of length, m/s.
    pub velocity: Vec<f64>,
}

/// `cdpm_msgs/msg/RailCommand`: commanded carriage heights (m).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RailCommand {
    /// Stamp of the tick the command belongs to.
    pub header: Header,
    /// Cable names.
    pub name: Vec<String>,
    /// Carriage heights, m.
    pub height: Vec<f64>,
}

/// `cdpm_msgs/msg/CableTensions`: the tension allocation for the commanded pose.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CableTensions {
    /// Stamp of the tick.
    pub header: Header,
    /// Cable names.
    pub name: Vec<String>,
    /// Tensions, N.
    pub tension: Vec<f64>,
    /// Whether every tension is within its limits.
    pub feasible: bool,
    /// Smallest distance of a tension to its nearest limit, N (−∞: no solution at all).
    pub margin: f64,
    /// `fast`, `qp` or `lp`.
    pub method: String,
}

/// `cdpm_msgs/msg/ClearancePair`: one monitored pair.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ClearancePair {
    /// `ClearancePair::CABLE_CABLE` or `CABLE_HUMAN`.
    pub kind: u8,
    /// First cable.
    pub cable_a: String,
    /// Second cable (empty for cable–human).
    pub cable_b: String,
    /// Tracked person (empty for cable–cable).
    pub person: String,
    /// Limb (empty for cable–cable).
    pub limb: String,
    /// Shortest distance, m.
    pub distance: f64,
    /// Threshold, m.
    pub threshold: f64,
    /// Closest point on `cable_a`, world frame.
    pub point_a: Point,
    /// Closest point on `cable_b` or the limb, world frame.
    pub point_b: Point,
}

impl ClearancePair {
    /// Two cables.
    pub const CABLE_CABLE: u8 = 0;
    /// A cable and a person's limb.
    pub const CABLE_HUMAN: u8 = 1;
}

/// `cdpm_msgs/msg/Clearance`: every monitored pair at one instant.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Clearance {
    /// Stamp of the tick.
    pub header: Header,
    /// The pairs.
    pub pairs: Vec<ClearancePair>,
    /// Why the people beside the robot are not known now (empty: they are, or no tracker is
    /// read); the platform holds while it is not empty.
    pub people_unknown: String,
}

/// `cdpm_msgs/msg/ReconfigurationEvent`: one decision of the reconfiguration rule.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ReconfigurationEvent {
    /// Stamp of the tick.
    pub header: Header,
    /// `ReconfigurationEvent::MOVED` or `AT_LIMIT`.
    pub kind: u8,
    /// The pair that came too close.
    pub cable_a: String,
    /// The pair that came too close (empty for a limb).
    pub cable_b: String,
    /// The person whose limb came too close (empty for two cables).
    pub person: String,
    /// That limb (empty for two cables).
    pub limb: String,
    /// Their distance when the rule fired, m.
    pub distance: f64,
    /// The cable whose carriage moved (or would have).
    pub moved: String,
    /// That carriage's new (or held) height, m.
    pub height: f64,
}

impl ReconfigurationEvent {
    /// A carriage moved.
    pub const MOVED: u8 = 0;
    /// The carriage that should move is at its limit.
    pub const AT_LIMIT: u8 = 1;
}

/// `cdpm_msgs/msg/MotionHold`: pause the trajectory (time-scaled, path unchanged).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MotionHold {
    /// Stamp of the tick.
    pub header: Header,
    /// Hold (true) or go on.
    pub hold: bool,
    /// Why.
    pub reason: String,
}

/// `cdpm_msgs/msg/HumanJoint`: one tracked joint.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct HumanJoint {
    /// Canonical joint name.
    pub name: String,
    /// Position, m, in the array's frame.
    pub position: Point,
    /// 0 … 1.
    pub confidence: f64,
}

/// `cdpm_msgs/msg/HumanLimb`: a capsule between two joints.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct HumanLimb {
    /// Limb name.
    pub name: String,
    /// One end.
    pub joint_a: String,
    /// The other end.
    pub joint_b: String,
    /// Radius, m, before the tracker's uncertainty.
    pub radius: f64,
}

/// `cdpm_msgs/msg/HumanSkeleton`: one person.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct HumanSkeleton {
    /// The tracker's id.
    pub id: String,
    /// The adapter that read it.
    pub source: String,
    /// `HumanSkeleton::TRACKING_OFF`, `TRACKING_OK` or `TRACKING_SEARCHING`.
    pub tracking_state: u8,
    /// 0 … 1.
    pub confidence: f64,
    /// The joints seen.
    pub joints: Vec<HumanJoint>,
    /// The limbs between them.
    pub limbs: Vec<HumanLimb>,
}

impl HumanSkeleton {
    /// Not tracked.
    pub const TRACKING_OFF: u8 = 0;
    /// Tracked.
    pub const TRACKING_OK: u8 = 1;
    /// Lost, being searched for.
    pub const TRACKING_SEARCHING: u8 = 2;
}

/// `cdpm_msgs/msg/HumanSkeletonArray`: every person a tracker saw at one instant.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct HumanSkeletonArray {
    /// When the tracker saw them, and their frame.
    pub header: Header,
    /// The people.
    pub people: Vec<HumanSkeleton>,
}

ros_message!(WinchCommand, "cdpm_msgs", "WinchCommand");
ros_message!(RailCommand, "cdpm_msgs", "RailCommand");
ros_message!(CableTensions, "cdpm_msgs", "CableTensions");
ros_message!(ClearancePair, "cdpm_msgs", "ClearancePair");
ros_message!(Clearance, "cdpm_msgs", "Clearance");
ros_message!(ReconfigurationEvent, "cdpm_msgs", "ReconfigurationEvent");
ros_message!(MotionHold, "cdpm_msgs", "MotionHold");
ros_message!(HumanJoint, "cdpm_msgs", "HumanJoint");
ros_message!(HumanLimb, "cdpm_msgs", "HumanLimb");
ros_message!(HumanSkeleton, "cdpm_msgs", "HumanSkeleton");
ros_message!(HumanSkeletonArray, "cdpm_msgs", "HumanSkeletonArray");
