//! `std_msgs`: Header, ColorRGBA, Bool, String.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Time;
use crate::ros_message;

/// `std_msgs/msg/Header`: when and in which frame the data holds.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Time the data refers to (sim time under `use_sim_time`).
    pub stamp: Time,
    /// Coordinate frame (tf) the data is expressed in.
    pub frame_id: std::string::String,
}

/// `std_msgs/msg/ColorRGBA`, each channel in `[0, 1]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ColorRGBA {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
    /// Opacity (0 is invisible in RViz).
    pub a: f32,
}

/// `std_msgs/msg/Bool`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Bool {
    /// The value.
    pub data: bool,
}

/// `std_msgs/msg/String` (named as in ROS; `std::string::String` is the Rust one).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct String {
    /// The text.
    pub data: std::string::String,
}

ros_message!(Header, "std_msgs", "Header");
ros_message!(String, "std_msgs", "String");
ros_message!(ColorRGBA, "std_msgs", "ColorRGBA");
ros_message!(Bool, "std_msgs", "Bool");

impl Header {
    /// A header stamped `stamp` in `frame_id`.
    pub fn new(stamp: Time, frame_id: impl Into<std::string::String>) -> Self {
        Self {
            stamp,
            frame_id: frame_id.into(),
        }
    }
}
