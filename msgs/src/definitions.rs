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
const DURATION: &str = "builtin_interfaces/msg/Duration";
const COLOR: &str = "std_msgs/msg/ColorRGBA";
const COMPRESSED_IMAGE: &str = "sensor_msgs/msg/CompressedImage";
const POINT_FIELD: &str = "sensor_msgs/msg/PointField";
const UV_COORDINATE: &str = "visualization_msgs/msg/UVCoordinate";
const MESH_FILE: &str = "visualization_msgs/msg/MeshFile";
const MARKER: &str = "visualization_msgs/msg/Marker";
const KEYPOINT_3D: &str = "zed_msgs/msg/Keypoint3D";
const KEYPOINT_2DF: &str = "zed_msgs/msg/Keypoint2Df";
const KEYPOINT_2DI: &str = "zed_msgs/msg/Keypoint2Di";
const BOX_2DI: &str = "zed_msgs/msg/BoundingBox2Di";
const BOX_2DF: &str = "zed_msgs/msg/BoundingBox2Df";
const BOX_3D: &str = "zed_msgs/msg/BoundingBox3D";
const SKELETON_2D: &str = "zed_msgs/msg/Skeleton2D";
const SKELETON_3D: &str = "zed_msgs/msg/Skeleton3D";
const ZED_OBJECT: &str = "zed_msgs/msg/Object";

const DEFINITIONS: &[Definition] = &[
    Definition {
        interface: TIME,
        text: "int32 sec\nuint32 nanosec\n",
        uses: &[],
    },
    Definition {
        interface: DURATION,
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
        interface: "std_msgs/msg/MultiArrayDimension",
        text: "string label\nuint32 size\nuint32 stride\n",
        uses: &[],
    },
    Definition {
        interface: "std_msgs/msg/MultiArrayLayout",
        text: "std_msgs/MultiArrayDimension[] dim\nuint32 data_offset\n",
        uses: &["std_msgs/msg/MultiArrayDimension"],
    },
    Definition {
        interface: "std_msgs/msg/Float64MultiArray",
        text: "std_msgs/MultiArrayLayout layout\nfloat64[] data\n",
        uses: &["std_msgs/msg/MultiArrayLayout"],
    },
    Definition {
        interface: "trajectory_msgs/msg/JointTrajectoryPoint",
        text: "float64[] positions\nfloat64[] velocities\nfloat64[] accelerations\nfloat64[] effort\n\
               builtin_interfaces/Duration time_from_start\n",
        uses: &[DURATION],
    },
    Definition {
        interface: "trajectory_msgs/msg/JointTrajectory",
        text: "std_msgs/Header header\nstring[] joint_names\n\
               trajectory_msgs/JointTrajectoryPoint[] points\n",
        uses: &[HEADER, "trajectory_msgs/msg/JointTrajectoryPoint"],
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
        interface: POINT_FIELD,
        text: "uint8 INT8=1\nuint8 UINT8=2\nuint8 INT16=3\nuint8 UINT16=4\nuint8 INT32=5\nuint8 UINT32=6\n\
               uint8 FLOAT32=7\nuint8 FLOAT64=8\nstring name\nuint32 offset\nuint8 datatype\nuint32 count\n",
        uses: &[],
    },
    Definition {
        interface: "sensor_msgs/msg/PointCloud2",
        text: "std_msgs/Header header\nuint32 height\nuint32 width\nsensor_msgs/PointField[] fields\n\
               bool is_bigendian\nuint32 point_step\nuint32 row_step\nuint8[] data\nbool is_dense\n",
        uses: &[HEADER, POINT_FIELD],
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
    Definition {
        interface: COLOR,
        text: "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n",
        uses: &[],
    },
    Definition {
        interface: COMPRESSED_IMAGE,
        text: "std_msgs/Header header\nstring format\nuint8[] data\n",
        uses: &[HEADER],
    },
    Definition {
        interface: UV_COORDINATE,
        text: "float32 u\nfloat32 v\n",
        uses: &[],
    },
    Definition {
        interface: MESH_FILE,
        text: "string filename\nuint8[] data\n",
        uses: &[],
    },
    Definition {
        interface: MARKER,
        text: "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\n\
               int32 LINE_LIST=5\nint32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\n\
               int32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\nint32 TRIANGLE_LIST=11\n\
               int32 ARROW_STRIP=12\nint32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\n\
               int32 DELETEALL=3\n\
               std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n\
               geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n\
               builtin_interfaces/Duration lifetime\nbool frame_locked\n\
               geometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\n\
               string texture_resource\nsensor_msgs/CompressedImage texture\n\
               visualization_msgs/UVCoordinate[] uv_coordinates\nstring text\n\
               string mesh_resource\nvisualization_msgs/MeshFile mesh_file\n\
               bool mesh_use_embedded_materials\n",
        uses: &[
            HEADER,
            POSE,
            VECTOR3,
            COLOR,
            DURATION,
            POINT,
            COMPRESSED_IMAGE,
            UV_COORDINATE,
            MESH_FILE,
        ],
    },
    Definition {
        interface: "visualization_msgs/msg/MarkerArray",
        text: "visualization_msgs/Marker[] markers\n",
        uses: &[MARKER],
    },
    Definition {
        interface: KEYPOINT_3D,
        text: include_str!("../zed_msgs/Keypoint3D.msg"),
        uses: &[],
    },
    Definition {
        interface: KEYPOINT_2DF,
        text: include_str!("../zed_msgs/Keypoint2Df.msg"),
        uses: &[],
    },
    Definition {
        interface: KEYPOINT_2DI,
        text: include_str!("../zed_msgs/Keypoint2Di.msg"),
        uses: &[],
    },
    Definition {
        interface: BOX_2DI,
        text: include_str!("../zed_msgs/BoundingBox2Di.msg"),
        uses: &[KEYPOINT_2DI],
    },
    Definition {
        interface: BOX_2DF,
        text: include_str!("../zed_msgs/BoundingBox2Df.msg"),
        uses: &[KEYPOINT_2DF],
    },
    Definition {
        interface: BOX_3D,
        text: include_str!("../zed_msgs/BoundingBox3D.msg"),
        uses: &[KEYPOINT_3D],
    },
    Definition {
        interface: SKELETON_2D,
        text: include_str!("../zed_msgs/Skeleton2D.msg"),
        uses: &[KEYPOINT_2DF],
    },
    Definition {
        interface: SKELETON_3D,
        text: include_str!("../zed_msgs/Skeleton3D.msg"),
        uses: &[KEYPOINT_3D],
    },
    Definition {
        interface: ZED_OBJECT,
        text: include_str!("../zed_msgs/Object.msg"),
        uses: &[BOX_2DI, BOX_3D, BOX_2DF, SKELETON_2D, SKELETON_3D],
    },
    Definition {
        interface: "zed_msgs/msg/ObjectsStamped",
        text: include_str!("../zed_msgs/ObjectsStamped.msg"),
        uses: &[HEADER, ZED_OBJECT],
    },
    Definition {
        interface: "hri_msgs/msg/IdsList",
        text: include_str!("../hri_msgs/IdsList.msg"),
        uses: &[HEADER],
    },
    Definition {
        interface: "zed_interfaces/msg/ObjectsStamped",
        text: include_str!("../zed_msgs/ObjectsStamped.msg"),
        uses: &[HEADER, ZED_OBJECT],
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
