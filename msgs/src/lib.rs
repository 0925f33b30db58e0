//! ROS 2 messages for the cdpm nodes, as serde structs whose CDR encoding is byte-identical to
//! ROS 2's (proven against the `rosbags` serializer in `tests/golden_cdr.rs`).
//!
//! Field order is exactly that of each `.msg` file, because CDR has no field names. The standard
//! types are those of ROS 2 Jazzy; `cdpm` holds our own, defined by `msgs/msg/*.msg`. Conversions
//! to and from nalgebra live in [`convert`]; the math crate `cdpm_core` never sees these types.

pub mod builtin_interfaces;
pub mod cdpm;
pub mod convert;
pub mod definitions;
pub mod diagnostic_msgs;
pub mod geometry_msgs;
pub mod hri_msgs;
pub mod lifecycle_msgs;
pub mod rcl_interfaces;
pub mod rosgraph_msgs;
pub mod sensor_msgs;
pub mod std_msgs;
pub mod std_srvs;
pub mod tf2_msgs;
pub mod trajectory_msgs;
pub mod visualization_msgs;
pub mod zed_msgs;

pub use ros2_client::MessageTypeName;

/// A message type with its ROS 2 name.
pub trait RosMessage:
    ros2_client::Message + Clone + std::fmt::Debug + Default + PartialEq + Send + Sync + 'static
{
    /// ROS package, e.g. `sensor_msgs`.
    const PACKAGE: &'static str;
    /// Type name within the package, e.g. `JointState`.
    const NAME: &'static str;

    /// The name ros2-client needs to create a topic of this type.
    fn type_name() -> MessageTypeName {
        MessageTypeName::new(Self::PACKAGE, Self::NAME)
    }

    /// The ROS 2 interface name, e.g. `sensor_msgs/msg/JointState`.
    fn interface_name() -> String {
        format!("{}/msg/{}", Self::PACKAGE, Self::NAME)
    }
}

/// Declares `$type` as the ROS 2 message `$package/msg/$name`.
macro_rules! ros_message {
    ($type:ty, $package:literal, $name:literal) => {
        impl ros2_client::Message for $type {}
        impl $crate::RosMessage for $type {
            const PACKAGE: &'static str = $package;
            const NAME: &'static str = $name;
        }
    };
}
pub(crate) use ros_message;
