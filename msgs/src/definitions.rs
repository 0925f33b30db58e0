//! The `.msg` definitions of every message here, for self-describing recordings: an MCAP file's
//! `ros2msg` schema is the type's definition followed by each type it uses, in the format
//! `ros2 bag` writes (sections headed `MSG: package/Type`). Type names inside are fully
//! qualified, except in our own `.msg` files, where a name of the same package is resolved
//! against `cdpm_msgs`.

/// One message definition.
struct Definition {
    /// `package/msg/Type`.
    interface: &'static str,
    /// The `.msg` text.
    text: &'static str,
    /// The interfaces its fields use directly.
    uses: &'static [&'static str],
}

const TIME: &str = "builtin_interfaces/msg/Time";
const HEADER: &str = "std_msgs/msg/Header";
const POINT: &str = "geometry_msgs/msg/Point";
const VECTOR3: &str = "geometry_msgs/msg/Vector3";
const QUATERNION: &str = "geometry_msgs/msg/Quaternion";
const POSE: &str = "geometry_msgs/msg/Pose";
const TRANSFORM: &str = "geometry_msgs/msg/Transform";
const TRANSFORM_STAMPED: &str = "geometry_msgs/msg/TransformStamped";
const KEY_VALUE: &str = "diagnostic_msgs/msg/KeyValue";
const STATUS: &str = "diagnostic_msgs/msg/DiagnosticStatus";
const CLEARANCE_PAIR: &str = "cdpm_msgs/msg/ClearancePair";
const HUMAN_JOINT: &str = "cdpm_msgs/msg/HumanJoint";
const HUMAN_LIMB: &str = "cdpm_msgs/msg/HumanLimb";
const HUMAN_SKELETON: &str = "cdpm_msgs/msg/HumanSkeleton";

const DEFINITIONS: &[Definition] = &[
    Definition {
        interface: TIME,
        text: "int32 sec\nuint32 nanosec\n",
        uses: &[],
    },
    Definition {
        interface: "builtin_interfaces/msg/Duration",
        text: "int32 sec\nuint32 nanosec\n",
        uses: &[],
    },
    Definition {
        interface: HEADER,
        text: "builtin_interfaces/Time stamp\nstring frame_id\n",
        uses: &[TIME],
    },
    Definition {
        interface: "rcl_interfaces/msg/Log",
        text: "uint8 DEBUG=10\nuint8 INFO=20\nuint8 WARN=30\nuint8 ERROR=40\nuint8 FATAL=50\n\
               builtin_interfaces/Time stamp\nuint8 level\nstring name\nstring msg\nstring file\n\
               string function\nuint32 line\n",
        uses: &[TIME],
    },
    Definition {
        interface: "std_msgs/msg/Bool",
        text: "bool data\n",
        uses: &[],
    },
    Definition {
        interface: "std_msgs/msg/String",
        text: "string data\n",
        uses: &[],
    },
    Definition {
        interface: POINT,
        text: "float64 x\nfloat64 y\nfloat64 z\n",
        uses: &[],
    },
    Definition {
        interface: VECTOR3,
        text: "float64 x\nfloat64 y\nfloat64 z\n",
        uses: &[],
    },
    Definition {
        interface: QUATERNION,
        text: "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
        uses: &[],
    },
    Definition {
        interface: POSE,
        text: "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
        uses: &[POINT, QUATERNION],
    },
    Definition {
        interface: "geometry_msgs/msg/PoseStamped",
        text: "std_msgs/Header header\ngeometry_msgs/Pose pose\n",
        uses: &[HEADER, POSE],
    },
    Definition {
        interface: TRANSFORM,
        text: "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n",
        uses: &[VECTOR3, QUATERNION],
    },
    Definition {
        interface: TRANSFORM_STAMPED,
        text: "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n",
        uses: &[HEADER, TRANSFORM],
    },
    Definition {
        interface: "tf2_msgs/msg/TFMessage",
        text: "geometry_msgs/TransformStamped[] transforms\n",
        uses: &[TRANSFORM_STAMPED],
    },
    Definition {
        interface: "sensor_msgs/msg/JointState",
        text: "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
        uses: &[HEADER],
    },
    Definition {
        interface: "rosgraph_msgs/msg/Clock",
        text: "builtin_interfaces/Time clock\n",
        uses: &[TIME],
    },
    Definition {
        interface: KEY_VALUE,
        text: "string key\nstring value\n",
        uses: &[],
    },
    Definition {
        interface: STATUS,
        text: "byte OK=0\nbyte WARN=1\nbyte ERROR=2\nbyte STALE=3\nbyte level\nstring name\nstring message\n\
               string hardware_id\ndiagnostic_msgs/KeyValue[] values\n",
        uses: &[KEY_VALUE],
    },
    Definition {
        interface: "diagnostic_msgs/msg/DiagnosticArray",
        text: "std_msgs/Header header\ndiagnostic_msgs/DiagnosticStatus[] status\n",
        uses: &[HEADER, STATUS],
    },
    Definition {
        interface: "cdpm_msgs/msg/WinchCommand",
        text: include_str!("../msg/WinchCommand.msg"),
        uses: &[HEADER],
    },
    Definition {
        interface: "cdpm_msgs/msg/RailCommand",
        text: include_str!("../msg/RailCommand.msg"),
        uses: &[HEADER],
    },
    Definition {
        interface: "cdpm_msgs/msg/CableTensions",
        text: include_str!("../msg/CableTensions.msg"),
        uses: &[HEADER],
    },
    Definition {
        interface: CLEARANCE_PAIR,
        text: include_str!("../msg/ClearancePair.msg"),
        uses: &[POINT],
    },
    Definition {
        interface: "cdpm_msgs/msg/Clearance",
        text: include_str!("../msg/Clearance.msg"),
        uses: &[HEADER, CLEARANCE_PAIR],
    },
    Definition {
        interface: "cdpm_msgs/msg/ReconfigurationEvent",
        text: include_str!("../msg/ReconfigurationEvent.msg"),
        uses: &[HEADER],
    },
    Definition {
        interface: "cdpm_msgs/msg/MotionHold",
        text: include_str!("../msg/MotionHold.msg"),
        uses: &[HEADER],
    },
    Definition {
        interface: HUMAN_JOINT,
        text: include_str!("../msg/HumanJoint.msg"),
        uses: &[POINT],
    },
    Definition {
        interface: HUMAN_LIMB,
        text: include_str!("../msg/HumanLimb.msg"),
        uses: &[],
    },
    Definition {
        interface: HUMAN_SKELETON,
        text: include_str!("../msg/HumanSkeleton.msg"),
        uses: &[HUMAN_JOINT, HUMAN_LIMB],
    },
    Definition {
        interface: "cdpm_msgs/msg/HumanSkeletonArray",
        text: include_str!("../msg/HumanSkeletonArray.msg"),
        uses: &[HEADER, HUMAN_SKELETON],
    },
];

fn find(interface: &str) -> Option<&'static Definition> {
    DEFINITIONS.iter().find(|d| d.interface == interface)
}

/// The `ros2msg` schema of `interface` (`package/msg/Type`): its definition, then every type it
/// uses, directly or not, each once.
pub fn ros2msg_schema(interface: &str) -> Option<String> {
    let root = find(interface)?;
    let mut order: Vec<&'static str> = Vec::new();
    let mut pending: Vec<&'static str> = root.uses.iter().rev().copied().collect();
    while let Some(next) = pending.pop() {
        if order.contains(&next) {
            continue;
        }
        order.push(next);
        pending.extend(find(next)?.uses.iter().rev().copied());
    }
    let mut schema = root.text.trim_end().to_owned();
    for dependency in order {
        let definition = find(dependency)?;
        schema.push_str("\n================================================================================\nMSG: ");
        schema.push_str(&dependency.replace("/msg/", "/"));
        schema.push('\n');
        schema.push_str(definition.text.trim_end());
    }
    schema.push('\n');
    Some(schema)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_type_a_definition_uses_is_defined_and_every_schema_closes() {
        for definition in DEFINITIONS {
            for used in definition.uses {
                assert!(
                    find(used).is_some(),
                    "{} uses undefined {used}",
                    definition.interface
                );
            }
            assert!(ros2msg_schema(definition.interface).is_some());
        }
    }

    #[test]
    fn a_schema_lists_each_dependency_once_after_the_type() {
        let schema = ros2msg_schema("geometry_msgs/msg/PoseStamped").unwrap();
        let sections: Vec<&str> = schema
            .lines()
            .filter_map(|l| l.strip_prefix("MSG: "))
            .collect();
        assert_eq!(
            sections,
            [
                "std_msgs/Header",
                "builtin_interfaces/Time",
                "geometry_msgs/Pose",
                "geometry_msgs/Point",
                "geometry_msgs/Quaternion"
            ]
        );
        assert!(schema.starts_with("std_msgs/Header header\ngeometry_msgs/Pose pose\n===="));
    }
}
