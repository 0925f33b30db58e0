//! `std_srvs`: Trigger, the request and response of a service that does one thing.

use serde::{Deserialize, Serialize};

/// `std_srvs/srv/Trigger` request: empty, which ROS 2 carries as one unused byte (an IDL
/// struct needs a member).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TriggerRequest {
    /// Always 0.
    pub structure_needs_at_least_one_member: u8,
}

/// `std_srvs/srv/Trigger` response.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TriggerResponse {
    /// Whether it was done.
    pub success: bool,
    /// What was done, or why not.
    pub message: std::string::String,
}

impl ros2_client::Message for TriggerRequest {}
impl ros2_client::Message for TriggerResponse {}

/// The service type's name, as ros2-client needs it.
pub fn trigger_type() -> ros2_client::ServiceTypeName {
    ros2_client::ServiceTypeName::new("std_srvs", "Trigger")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// rclcpp's encoding, by hand: a bool, padding to 4, the string's length with its
    /// terminating NUL, the bytes.
    #[test]
    fn trigger_is_encoded_as_ros_2_does() {
        let request =
            cdr_encoding::to_vec::<_, byteorder::LittleEndian>(&TriggerRequest::default()).unwrap();
        assert_eq!(request, [0]);
        let response = TriggerResponse {
            success: true,
            message: "ok".into(),
        };
        let bytes = cdr_encoding::to_vec::<_, byteorder::LittleEndian>(&response).unwrap();
        assert_eq!(bytes, [1, 0, 0, 0, 3, 0, 0, 0, b'o', b'k', 0]);
    }
}
