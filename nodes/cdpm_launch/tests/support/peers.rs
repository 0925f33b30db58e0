//! Running an independent DDS peer beside a launched graph, and reading what it printed.

use std::process::Command;

use cdpm_core::Robot;
use cdpm_test_harness::python;
use serde_json::Value;

/// Runs `peer` beside the started `launcher` and returns the JSON lines it printed: both must
/// succeed (the nodes kept serving to the end of the scenario).
pub fn peer_lines(launcher: std::process::Child, peer: &mut Command) -> Vec<Value> {
    peer_lines_ending(launcher, peer, RunEnd::ByItself)
}

/// How the run of [`peer_lines_ending`] ends.
pub enum RunEnd {
    /// The scenario ends it (the plant's `ticks`): the launcher must succeed.
    ByItself,
    /// It runs until the peer has what it needs, then Ctrl-C ends it: the launcher must exit
    /// 130, as an interrupted command does, so that no run length races discovery.
    AfterThePeer,
}

/// The same, with the run ending as `end` says.
pub fn peer_lines_ending(
    launcher: std::process::Child,
    peer: &mut Command,
    end: RunEnd,
) -> Vec<Value> {
    let peer = peer.output().unwrap_or_else(|e| {
        panic!(
            "the peer did not start ({e}): {}; or tests/interop/fastdds/build.sh for Fast DDS",
            python::hint()
        )
    });
    if let RunEnd::AfterThePeer = end {
        let interrupted = Command::new("kill")
            .args(["-INT", &launcher.id().to_string()])
            .status()
            .unwrap();
        assert!(interrupted.success());
    }
    let launched = launcher.wait_with_output().unwrap();
    // The launcher's log says why a peer heard nothing (a graph that never ticked).
    assert!(
        peer.status.success(),
        "the peer failed: {}\nthe launcher ({}) said: {}",
        String::from_utf8_lossy(&peer.stderr),
        launched.status,
        String::from_utf8_lossy(&launched.stderr)
    );
    let expected = match end {
        RunEnd::ByItself => Some(0),
        RunEnd::AfterThePeer => Some(130),
    };
    assert_eq!(
        launched.status.code(),
        expected,
        "the launcher failed: {}",
        String::from_utf8_lossy(&launched.stderr)
    );
    String::from_utf8_lossy(&peer.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// The messages a peer printed it read on `topic`.
pub fn messages_on<'a>(lines: &'a [Value], topic: &str) -> Vec<&'a Value> {
    lines
        .iter()
        .filter(|l| l["topic"] == topic)
        .map(|l| &l["message"])
        .collect()
}

/// A good operator target: position and orientation as x, y, z, qx, qy, qz, qw.
pub type Target = [f64; 7];

pub fn pose_of(target: &Target) -> cdpm_core::Pose {
    let [x, y, z, qx, qy, qz, qw] = *target;
    cdpm_core::Pose {
        position: nalgebra::Vector3::new(x, y, z),
        orientation: nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            qw, qx, qy, qz,
        )),
    }
}

/// How far `lengths` are from the IK of `target` with carriages at `heights` (largest gap, m).
pub fn ik_error(robot: &Robot, target: &Target, heights: &[f64], lengths: &[f64]) -> f64 {
    cdpm_core::CableGeometry::compute(robot, &pose_of(target), heights)
        .lengths
        .iter()
        .zip(lengths)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

pub fn stamp_ns(message: &Value) -> i64 {
    let stamp = &message["header"]["stamp"];
    stamp["sec"].as_i64().unwrap() * 1_000_000_000 + stamp["nanosec"].as_i64().unwrap()
}

pub fn target_of(pose_cmd: &Value) -> Target {
    let (p, q) = (
        &pose_cmd["pose"]["position"],
        &pose_cmd["pose"]["orientation"],
    );
    [
        &p["x"], &p["y"], &p["z"], &q["x"], &q["y"], &q["z"], &q["w"],
    ]
    .map(|v| v.as_f64().unwrap())
}
