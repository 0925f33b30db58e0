//! Stereolabs ZED body tracking (`zed_msgs/ObjectsStamped` on the wrapper's
//! `~/body_trk/skeletons`) as one `HumanSkeletonArray`, and back for `cdpm_human_sim`. No DDS.
//!
//! Per object: its tracking id (`label_id`), its tracking state (only OK is trusted), and, if
//! `skeleton_available`, the keypoints of its `body_format` (18, 34, 38 or 70) in the header's
//! frame, NaN where the camera did not see one. A canonical joint not seen leaves the person
//! incompletely known, and so the people unknown: a limb the camera cannot place could be
//! anywhere.

use cdpm_core::human::{Joint, Skeleton};
use cdpm_msgs::cdpm::{HumanJoint, HumanSkeleton, HumanSkeletonArray};
use cdpm_msgs::geometry_msgs::Point;
use cdpm_msgs::std_msgs::Header;
use cdpm_msgs::zed_msgs::{KEYPOINTS, Keypoint3D, Object, ObjectsStamped};

use super::kinect::K4ABT;
use super::skeletons::{MAX_PEOPLE, canonical_limbs, finite};

/// In `BODY_38_PARTS`, whose first 30 `BODY_70_PARTS` shares; the nose stands for the head.
const BODY_38: [(i32, Joint); 15] = [
    (0, Joint::Pelvis),
    (4, Joint::Neck),
    (5, Joint::Head),
    (12, Joint::LeftShoulder),
    (14, Joint::LeftElbow),
    (16, Joint::LeftWrist),
    (13, Joint::RightShoulder),
    (15, Joint::RightElbow),
    (17, Joint::RightWrist),
    (18, Joint::LeftHip),
    (20, Joint::LeftKnee),
    (22, Joint::LeftAnkle),
    (19, Joint::RightHip),
    (21, Joint::RightKnee),
    (23, Joint::RightAnkle),
];

/// In `BODY_18_PARTS` (COCO order), which has no pelvis: it is the middle of the hips.
const BODY_18: [(i32, Joint); 14] = [
    (1, Joint::Neck),
    (0, Joint::Head),
    (5, Joint::LeftShoulder),
    (6, Joint::LeftElbow),
    (7, Joint::LeftWrist),
    (2, Joint::RightShoulder),
    (3, Joint::RightElbow),
    (4, Joint::RightWrist),
    (11, Joint::LeftHip),
    (12, Joint::LeftKnee),
    (13, Joint::LeftAnkle),
    (8, Joint::RightHip),
    (9, Joint::RightKnee),
    (10, Joint::RightAnkle),
];

/// The keypoint numbering of `body_format` (`BODY_34` is k4abt's), or `None` for one this
/// reader does not know.
fn numbering(body_format: i8) -> Option<&'static [(i32, Joint)]> {
    match body_format {
        Object::BODY_18 => Some(&BODY_18),
        Object::BODY_34 => Some(&K4ABT),
        Object::BODY_38 | Object::BODY_70 => Some(&BODY_38),
        _ => None,
    }
}

/// Where keypoint `kp` is: `Ok(None)` when not seen (all NaN), an error when only partly a
/// number or infinite.
fn keypoint(kp: &Keypoint3D) -> Result<Option<Point>, String> {
    let [x, y, z] = kp.kp.map(f64::from);
    if kp.kp.iter().all(|v| v.is_nan()) {
        return Ok(None);
    }
    let point = Point { x, y, z };
    if finite(&point) {
        Ok(Some(point))
    } else {
        Err(format!(
            "keypoint {:?} is neither a point nor unseen",
            kp.kp
        ))
    }
}

/// ZED body tracking as people.
pub fn from_zed(message: &ObjectsStamped) -> Result<HumanSkeletonArray, String> {
    if message.objects.len() > MAX_PEOPLE {
        return Err(format!(
            "{} objects, more than {MAX_PEOPLE} people",
            message.objects.len()
        ));
    }
    let mut people: Vec<HumanSkeleton> = Vec::with_capacity(message.objects.len());
    for (k, object) in message.objects.iter().enumerate() {
        let what = format!("objects[{k}] (id {})", object.label_id);
        let id = object.label_id.to_string();
        if people.iter().any(|p| p.id == id) {
            return Err(format!("{what}: id comes twice"));
        }
        let confidence = f64::from(object.confidence);
        if !confidence.is_finite() {
            return Err(format!("{what}: confidence not finite"));
        }
        let mut joints = Vec::new();
        let mut tracking_state = match object.tracking_state {
            Object::OK => HumanSkeleton::TRACKING_OK,
            Object::SEARCHING => HumanSkeleton::TRACKING_SEARCHING,
            _ => HumanSkeleton::TRACKING_OFF,
        };
        if object.skeleton_available {
            let Some(numbering) = numbering(object.body_format) else {
                return Err(format!(
                    "{what}: body_format {} is none of 0 (18 keypoints), 1 (34), 2 (38), 3 (70)",
                    object.body_format
                ));
            };
            let keypoints = &object.skeleton_3d.keypoints;
            for &(index, joint) in numbering {
                let seen = keypoint(&keypoints[index as usize])
                    .map_err(|e| format!("{what}: {} ({index}): {e}", joint.name()))?;
                if let Some(position) = seen {
                    joints.push(HumanJoint {
                        name: joint.name().to_owned(),
                        position,
                        confidence: 1.0,
                    });
                }
            }
            if object.body_format == Object::BODY_18 {
                add_pelvis(&mut joints);
            }
        } else {
            // Tracked, but with no skeleton to measure: not to be trusted.
            tracking_state = HumanSkeleton::TRACKING_OFF;
        }
        people.push(HumanSkeleton {
            id,
            source: "zed".to_owned(),
            tracking_state,
            confidence: (confidence / 100.0).clamp(0.0, 1.0),
            joints,
            limbs: canonical_limbs(),
        });
    }
    Ok(HumanSkeletonArray {
        header: message.header.clone(),
        people,
    })
}

/// The pelvis of a body format without one: the middle of the hips, when both are seen.
fn add_pelvis(joints: &mut Vec<HumanJoint>) {
    let at = |joint: Joint| joints.iter().find(|j| j.name == joint.name());
    if let (Some(left), Some(right)) = (at(Joint::LeftHip), at(Joint::RightHip)) {
        let (l, r) = (left.position, right.position);
        let position = Point {
            x: (l.x + r.x) / 2.0,
            y: (l.y + r.y) / 2.0,
            z: (l.z + r.z) / 2.0,
        };
        joints.push(HumanJoint {
            name: Joint::Pelvis.name().to_owned(),
            position,
            confidence: 1.0,
        });
    }
}

/// A skeleton as the ZED wrapper publishes it, for `cdpm_human_sim`: one tracked object of id
/// `id` in `BODY_38`, the canonical joints at their keypoints and every other keypoint unseen.
pub fn zed_objects(header: &Header, id: i16, skeleton: &Skeleton) -> ObjectsStamped {
    let mut object = Object {
        label: "Person".into(),
        label_id: id,
        confidence: 99.0,
        tracking_available: true,
        tracking_state: Object::OK,
        skeleton_available: true,
        body_format: Object::BODY_38,
        ..Object::default()
    };
    let unseen = Keypoint3D { kp: [f32::NAN; 3] };
    object.skeleton_3d.keypoints = [unseen; KEYPOINTS];
    for &(index, joint) in &BODY_38 {
        if let Some(at) = skeleton.joint(joint) {
            // The wrapper's float32 keypoints: a tracker's own resolution, far below a millimetre.
            object.skeleton_3d.keypoints[index as usize].kp =
                [at.x as f32, at.y as f32, at.z as f32];
        }
    }
    ObjectsStamped {
        header: header.clone(),
        objects: vec![object],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision_monitor::skeletons::checked_native;
    use crate::test_files::{circular_operator, people, world_frames};
    use cdpm_msgs::builtin_interfaces::Time;

    fn header() -> Header {
        Header::new(Time::from_nanos(7), "world")
    }

    /// The golden `zed_msgs/ObjectsStamped` of `tests/fixtures/cdr_golden.json`, as `rosbags`
    /// serialised it: a BODY_38 person and a BODY_18 one, each 3-D keypoint k at
    /// (500 + 0.75·k, +0.25, +0.5).
    fn golden_objects() -> ObjectsStamped {
        let text =
            std::fs::read_to_string(crate::test_files::repo("tests/fixtures/cdr_golden.json"))
                .unwrap();
        let fixtures: serde_json::Value = serde_json::from_str(&text).unwrap();
        let fixture = fixtures["messages"]
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f["type"] == "zed_msgs/msg/ObjectsStamped")
            .unwrap();
        let hex = fixture["cdr_hex"].as_str().unwrap();
        let bytes: Vec<u8> = (0..hex.len())
            .step_by(2)
            .map(|k| u8::from_str_radix(&hex[k..k + 2], 16).unwrap())
            .collect();
        cdr_encoding::from_bytes::<ObjectsStamped, byteorder::LittleEndian>(&bytes[4..])
            .unwrap()
            .0
    }

    #[test]
    fn the_independent_serializers_zed_message_gives_each_body_formats_joints() {
        let read = from_zed(&golden_objects()).unwrap();
        assert_eq!(read.header.frame_id, "zed_left_camera_frame");
        let [body_38, body_18] = &read.people[..] else {
            panic!("two people: {read:?}")
        };
        assert_eq!((body_38.id.as_str(), body_18.id.as_str()), ("7", "8"));
        let at = |k: f64| Point {
            x: 500.0 + 0.75 * k,
            y: 500.25 + 0.75 * k,
            z: 500.5 + 0.75 * k,
        };
        let joint = |person: &HumanSkeleton, name: &str| {
            let joint = person.joints.iter().find(|j| j.name == name);
            joint
                .unwrap_or_else(|| panic!("{}: no {name}", person.id))
                .position
        };
        // BODY_38_PARTS: 0 pelvis, 4 neck, 5 nose (for the head), 12/13 shoulders, 17 right
        // wrist, 23 right ankle. BODY_18_PARTS (COCO): 0 nose, 1 neck, 2 right shoulder, 7 left
        // wrist, 8/11 right and left hip, whose middle is the pelvis.
        for (person, name, k) in [
            (body_38, "pelvis", 0.0),
            (body_38, "neck", 4.0),
            (body_38, "head", 5.0),
            (body_38, "left_shoulder", 12.0),
            (body_38, "right_shoulder", 13.0),
            (body_38, "right_wrist", 17.0),
            (body_38, "right_ankle", 23.0),
            (body_18, "head", 0.0),
            (body_18, "neck", 1.0),
            (body_18, "right_shoulder", 2.0),
            (body_18, "left_wrist", 7.0),
            (body_18, "right_hip", 8.0),
            (body_18, "pelvis", 9.5),
        ] {
            assert_eq!(joint(person, name), at(k), "{}: {name}", person.id);
        }
        for person in [body_38, body_18] {
            assert_eq!(
                person.joints.len(),
                15,
                "{}: every canonical joint",
                person.id
            );
        }
    }
    #[test]
    fn every_body_format_gives_the_canonical_joints_at_their_keypoints() {
        let skeleton = circular_operator().skeleton_at(10.0);
        for (format, numbering) in [
            (Object::BODY_34, &K4ABT[..]),
            (Object::BODY_38, &BODY_38[..]),
            (Object::BODY_70, &BODY_38[..]),
            (Object::BODY_18, &BODY_18[..]),
        ] {
            let mut message = zed_objects(&header(), 4, &skeleton);
            let object = &mut message.objects[0];
            object.body_format = format;
            object.skeleton_3d.keypoints = [Keypoint3D { kp: [f32::NAN; 3] }; KEYPOINTS];
            for &(index, joint) in numbering {
                let at = skeleton.joint(joint).unwrap();
                object.skeleton_3d.keypoints[index as usize].kp =
                    [at.x as f32, at.y as f32, at.z as f32];
            }
            let read = from_zed(&message).unwrap();
            checked_native(&read).unwrap();
            let person = &people(
                &read,
                &world_frames(),
                &crate::tf_buffer::TfBuffer::default(),
                0.05,
            )
            .unwrap()[0];
            assert_eq!(person.id, "4");
            assert_eq!(person.limbs.len(), cdpm_core::human::LIMBS.len());
            for limb in &person.limbs {
                let spec = cdpm_core::human::LIMBS
                    .iter()
                    .find(|s| s.name == limb.name)
                    .unwrap();
                let from = skeleton.joint(spec.from).unwrap();
                let gap = (limb.capsule.axis.start - from).norm();
                // float32 keypoints; BODY_18's pelvis is the middle of the hips.
                let tolerance = if format == Object::BODY_18 && spec.from == Joint::Pelvis {
                    0.2
                } else {
                    1e-6
                };
                assert!(gap < tolerance, "format {format}, {}: {gap} m", limb.name);
            }
        }
    }

    #[test]
    fn an_unseen_joint_or_a_lost_track_leaves_the_people_unknown() {
        let skeleton = circular_operator().skeleton_at(10.0);
        let mut message = zed_objects(&header(), 1, &skeleton);
        message.objects[0].skeleton_3d.keypoints[17].kp = [f32::NAN; 3];
        let read = from_zed(&message).unwrap();
        let why = people(
            &read,
            &world_frames(),
            &crate::tf_buffer::TfBuffer::default(),
            0.05,
        )
        .unwrap_err();
        assert!(why.contains("no joint right_wrist"), "{why}");
        for state in [Object::OFF, Object::SEARCHING, Object::TERMINATE] {
            let mut message = zed_objects(&header(), 1, &skeleton);
            message.objects[0].tracking_state = state;
            let why = people(
                &from_zed(&message).unwrap(),
                &world_frames(),
                &crate::tf_buffer::TfBuffer::default(),
                0.05,
            )
            .unwrap_err();
            assert!(why.contains("tracking lost"), "state {state}: {why}");
        }
        let mut message = zed_objects(&header(), 1, &skeleton);
        message.objects[0].skeleton_available = false;
        assert!(
            people(
                &from_zed(&message).unwrap(),
                &world_frames(),
                &crate::tf_buffer::TfBuffer::default(),
                0.05
            )
            .is_err()
        );
    }

    #[test]
    fn malformed_zed_input_is_refused_with_the_object_named() {
        let skeleton = circular_operator().skeleton_at(10.0);
        let good = zed_objects(&header(), 1, &skeleton);
        let refuse = |change: &dyn Fn(&mut ObjectsStamped)| {
            let mut message = good.clone();
            change(&mut message);
            from_zed(&message).unwrap_err()
        };
        assert_eq!(
            refuse(&|m| m.objects[0].body_format = 9),
            "objects[0] (id 1): body_format 9 is none of 0 (18 keypoints), 1 (34), 2 (38), 3 (70)"
        );
        assert!(
            refuse(&|m| m.objects[0].skeleton_3d.keypoints[17].kp[1] = f32::NAN)
                .starts_with("objects[0] (id 1): right_wrist (17): keypoint")
        );
        assert!(
            refuse(&|m| m.objects[0].skeleton_3d.keypoints[4].kp[0] = f32::INFINITY)
                .contains("neck (4)")
        );
        assert!(
            refuse(&|m| {
                let one = m.objects[0].clone();
                m.objects.push(one);
            })
            .ends_with("id comes twice")
        );
        assert!(
            refuse(&|m| {
                let one = m.objects[0].clone();
                m.objects = (0..10_000).map(|_| one.clone()).collect();
            })
            .starts_with("10000 objects")
        );
    }
}
