//! `std_msgs`: Header, ColorRGBA, Bool, String, Float64MultiArray (and its layout).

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

/// `std_msgs/msg/MultiArrayDimension`: one dimension of a multi-array's layout.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MultiArrayDimension {
    /// What the dimension indexes.
    pub label: std::string::String,
    /// Its length.
    pub size: u32,
    /// Elements spanned by one step of it.
    pub stride: u32,
}

/// `std_msgs/msg/MultiArrayLayout`: how `data` is laid out (empty `dim`: a flat array, as
/// ros2_control's forward_command_controller reads it).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MultiArrayLayout {
    /// The dimensions, outermost first.
    pub dim: Vec<MultiArrayDimension>,
    /// Elements before the first.
    pub data_offset: u32,
}

/// `std_msgs/msg/Float64MultiArray`: what ros2_control's forward_command_controller takes, one
/// value per joint in its `joints` order.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Float64MultiArray {
    /// The layout.
    pub layout: MultiArrayLayout,
    /// The values.
    pub data: Vec<f64>,
}

ros_message!(Header, "std_msgs", "Header");
ros_message!(MultiArrayDimension, "std_msgs", "MultiArrayDimension");
ros_message!(MultiArrayLayout, "std_msgs", "MultiArrayLayout");
ros_message!(Float64MultiArray, "std_msgs", "Float64MultiArray");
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
