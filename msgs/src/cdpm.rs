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
    /// The pair that came too close.
    pub cable_b: String,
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

ros_message!(WinchCommand, "cdpm_msgs", "WinchCommand");
ros_message!(RailCommand, "cdpm_msgs", "RailCommand");
ros_message!(CableTensions, "cdpm_msgs", "CableTensions");
ros_message!(ClearancePair, "cdpm_msgs", "ClearancePair");
ros_message!(Clearance, "cdpm_msgs", "Clearance");
ros_message!(ReconfigurationEvent, "cdpm_msgs", "ReconfigurationEvent");
ros_message!(MotionHold, "cdpm_msgs", "MotionHold");
