//! Every message type against golden CDR bytes made by an independent serializer (`rosbags`,
//! ROS 2 Jazzy typestore, our `.msg` files, the ZED wrapper's `zed_msgs` and ROS4HRI's
//! `hri_msgs` fields): see `tests/scripts/make_cdr_golden.py`.
//!
//! For each type: the fixture's values, read into our struct, encode to exactly the golden bytes;
//! the golden bytes decode to exactly those values; and our struct holds every field the fixture
//! has (serialising it back to JSON gives the fixture's values).

use std::collections::BTreeSet;

use byteorder::LittleEndian;
use cdpm_msgs::{
    RosMessage, builtin_interfaces, cdpm, diagnostic_msgs, geometry_msgs, hri_msgs, lifecycle_msgs,
    rcl_interfaces, rosgraph_msgs, sensor_msgs, std_msgs, tf2_msgs, trajectory_msgs,
    visualization_msgs, zed_msgs,
};
use serde_json::Value;

/// The CDR encapsulation header ROS 2 uses: CDR, little endian, no options.
const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

struct Fixture {
    interface: String,
    value: Value,
    cdr: Vec<u8>,
}

fn fixtures() -> Vec<Fixture> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/fixtures/cdr_golden.json"
    );
    let file: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    file["messages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| Fixture {
            interface: m["type"].as_str().unwrap().to_owned(),
            value: m["value"].clone(),
            cdr: decode_hex(m["cdr_hex"].as_str().unwrap()),
        })
        .collect()
}

fn decode_hex(hex: &str) -> Vec<u8> {
    (0..hex.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap())
        .collect()
}

/// Checks `T` against its fixture and returns the interface name it covered.
fn check<T: RosMessage>(fixtures: &[Fixture]) -> String {
    check_as::<T>(fixtures, &T::interface_name())
}

/// Checks `T`, the type of the interface (or part of a service) `interface`, against its fixture.
fn check_as<T>(fixtures: &[Fixture], interface: &str) -> String
where
    T: serde::Serialize + serde::de::DeserializeOwned + PartialEq + std::fmt::Debug,
{
    let fixture = fixtures
        .iter()
        .find(|f| f.interface == interface)
        .unwrap_or_else(|| panic!("no golden bytes for {interface}"));
    let value: T = serde_json::from_value(fixture.value.clone())
        .unwrap_or_else(|e| panic!("{interface}: fixture values do not fit our struct: {e}"));
    assert_eq!(
        serde_json::to_value(&value).unwrap(),
        fixture.value,
        "{interface}: our struct drops or renames a field"
    );

    let (header, body) = fixture.cdr.split_at(4);
    assert_eq!(
        header, CDR_LE_HEADER,
        "{interface}: golden bytes are not CDR little endian"
    );
    let encoded = cdr_encoding::to_vec::<T, LittleEndian>(&value).unwrap();
    assert_eq!(
        encoded, body,
        "{interface}: our encoding differs from rosbags'"
    );

    let (decoded, consumed) = cdr_encoding::from_bytes::<T, LittleEndian>(body)
        .unwrap_or_else(|e| panic!("{interface}: golden bytes do not decode: {e}"));
    assert_eq!(
        decoded, value,
        "{interface}: decoding the golden bytes gives other values"
    );
    assert_eq!(
        consumed,
        body.len(),
        "{interface}: bytes left over after decoding"
    );
    interface.to_owned()
}

#[test]
fn every_message_matches_the_independent_serializer() {
    let fixtures = fixtures();
    let checked: BTreeSet<String> = [
        check::<builtin_interfaces::Time>(&fixtures),
        check::<builtin_interfaces::Duration>(&fixtures),
        check::<std_msgs::Header>(&fixtures),
        check::<std_msgs::ColorRGBA>(&fixtures),
        check::<std_msgs::Bool>(&fixtures),
        check::<std_msgs::String>(&fixtures),
        check::<std_msgs::MultiArrayDimension>(&fixtures),
        check::<std_msgs::MultiArrayLayout>(&fixtures),
        check::<std_msgs::Float64MultiArray>(&fixtures),
        check::<trajectory_msgs::JointTrajectoryPoint>(&fixtures),
        check::<trajectory_msgs::JointTrajectory>(&fixtures),
        check::<geometry_msgs::Point>(&fixtures),
        check::<geometry_msgs::Vector3>(&fixtures),
        check::<geometry_msgs::Quaternion>(&fixtures),
        check::<geometry_msgs::Pose>(&fixtures),
        check::<geometry_msgs::PoseStamped>(&fixtures),
        check::<geometry_msgs::Transform>(&fixtures),
        check::<geometry_msgs::TransformStamped>(&fixtures),
        check::<geometry_msgs::Wrench>(&fixtures),
        check::<geometry_msgs::WrenchStamped>(&fixtures),
        check::<sensor_msgs::JointState>(&fixtures),
        check::<sensor_msgs::PointField>(&fixtures),
        check::<sensor_msgs::PointCloud2>(&fixtures),
        check::<sensor_msgs::CompressedImage>(&fixtures),
        check::<visualization_msgs::Marker>(&fixtures),
        check::<visualization_msgs::MarkerArray>(&fixtures),
        check::<visualization_msgs::UVCoordinate>(&fixtures),
        check::<visualization_msgs::MeshFile>(&fixtures),
        check::<tf2_msgs::TFMessage>(&fixtures),
        check::<rosgraph_msgs::Clock>(&fixtures),
        check::<rcl_interfaces::Log>(&fixtures),
        check::<diagnostic_msgs::DiagnosticArray>(&fixtures),
        check::<diagnostic_msgs::DiagnosticStatus>(&fixtures),
        check::<diagnostic_msgs::KeyValue>(&fixtures),
        check::<cdpm::WinchCommand>(&fixtures),
        check::<cdpm::RailCommand>(&fixtures),
        check::<cdpm::CableTensions>(&fixtures),
        check::<cdpm::ClearancePair>(&fixtures),
        check::<cdpm::Clearance>(&fixtures),
        check::<cdpm::ReconfigurationEvent>(&fixtures),
        check::<cdpm::MotionHold>(&fixtures),
        check::<cdpm::HumanJoint>(&fixtures),
        check::<cdpm::HumanLimb>(&fixtures),
        check::<cdpm::HumanSkeleton>(&fixtures),
        check::<cdpm::HumanSkeletonArray>(&fixtures),
        check::<hri_msgs::IdsList>(&fixtures),
        check::<zed_msgs::Keypoint3D>(&fixtures),
        check::<zed_msgs::Keypoint2Df>(&fixtures),
        check::<zed_msgs::Keypoint2Di>(&fixtures),
        check::<zed_msgs::BoundingBox2Di>(&fixtures),
        check::<zed_msgs::BoundingBox2Df>(&fixtures),
        check::<zed_msgs::BoundingBox3D>(&fixtures),
        check::<zed_msgs::Skeleton2D>(&fixtures),
        check::<zed_msgs::Skeleton3D>(&fixtures),
        check::<zed_msgs::Object>(&fixtures),
        check::<zed_msgs::ObjectsStamped>(&fixtures),
        check::<lifecycle_msgs::State>(&fixtures),
        check::<lifecycle_msgs::Transition>(&fixtures),
        check::<lifecycle_msgs::TransitionDescription>(&fixtures),
        check::<lifecycle_msgs::TransitionEvent>(&fixtures),
        check_as::<lifecycle_msgs::EmptyRequest>(&fixtures, "lifecycle_msgs/srv/GetState_Request"),
        check_as::<lifecycle_msgs::ChangeStateRequest>(
            &fixtures,
            "lifecycle_msgs/srv/ChangeState_Request",
        ),
        check_as::<lifecycle_msgs::ChangeStateResponse>(
            &fixtures,
            "lifecycle_msgs/srv/ChangeState_Response",
        ),
        check_as::<lifecycle_msgs::GetStateResponse>(
            &fixtures,
            "lifecycle_msgs/srv/GetState_Response",
        ),
        check_as::<lifecycle_msgs::GetAvailableStatesResponse>(
            &fixtures,
            "lifecycle_msgs/srv/GetAvailableStates_Response",
        ),
        check_as::<lifecycle_msgs::GetAvailableTransitionsResponse>(
            &fixtures,
            "lifecycle_msgs/srv/GetAvailableTransitions_Response",
        ),
    ]
    .into_iter()
    .collect();
    let in_fixture: BTreeSet<String> = fixtures.iter().map(|f| f.interface.clone()).collect();
    assert_eq!(
        checked, in_fixture,
        "every fixture is checked, and every type has one"
    );
}

/// Our `.msg` files are the source of truth for `cdpm_msgs`; each one has a Rust type above
/// (and so golden bytes made from the file).
#[test]
fn every_msg_file_has_a_rust_type_with_golden_bytes() {
    let msg_dir = concat!(env!("CARGO_MANIFEST_DIR"), "/msg");
    let files: BTreeSet<String> = std::fs::read_dir(msg_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "msg"))
        .map(|p| format!("cdpm_msgs/msg/{}", p.file_stem().unwrap().to_str().unwrap()))
        .collect();
    let covered: BTreeSet<String> = fixtures()
        .into_iter()
        .map(|f| f.interface)
        .filter(|i| i.starts_with("cdpm_msgs/"))
        .collect();
    assert_eq!(files, covered);
    let cmake =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/CMakeLists.txt")).unwrap();
    for file in &files {
        let name = file.trim_start_matches("cdpm_msgs/");
        assert!(
            cmake.contains(&format!("\"{name}.msg\"")),
            "CMakeLists.txt misses {name}.msg"
        );
    }
}

/// The stored golden bytes are those `rosbags` makes from today's `.msg` files: a changed
/// message definition, or a changed sample, fails here until the fixture is made again.
#[test]
fn the_golden_bytes_are_what_rosbags_makes_from_todays_msg_files() {
    let repo = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let made = tempfile::tempdir().unwrap();
    let out = made.path().join("cdr_golden.json");
    let output = cdpm_test_harness::python::command()
        .arg(format!("{repo}/tests/scripts/make_cdr_golden.py"))
        .arg(&out)
        .output()
        .unwrap_or_else(|e| panic!("{} ({e})", cdpm_test_harness::python::hint()));
    assert!(
        output.status.success(),
        "make_cdr_golden.py failed: {}\n{}",
        String::from_utf8_lossy(&output.stderr),
        cdpm_test_harness::python::hint()
    );
    let stored = std::fs::read_to_string(format!("{repo}/tests/fixtures/cdr_golden.json")).unwrap();
    assert!(
        std::fs::read_to_string(&out).unwrap() == stored,
        "tests/fixtures/cdr_golden.json is not what rosbags makes today: run \
         .venv/bin/python3 tests/scripts/make_cdr_golden.py and review the change"
    );
}
