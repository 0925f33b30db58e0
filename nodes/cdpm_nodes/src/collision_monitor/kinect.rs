//! Azure Kinect body tracking (and Orbbec's K4A wrapper): `visualization_msgs/MarkerArray` on
//! `/body_tracking_data`, 32 SPHERE markers per body, id = body·100 + joint in k4abt order,
//! metres, no confidence and no DELETE, as one `HumanSkeletonArray`; and back for
//! `cdpm_human_sim`. No DDS.

use cdpm_core::human::Joint;
use cdpm_msgs::cdpm::{HumanJoint, HumanSkeleton, HumanSkeletonArray};
use cdpm_msgs::std_msgs::Header;
use cdpm_msgs::visualization_msgs::{Marker, MarkerArray};

use super::skeletons::{MAX_PEOPLE, SkeletonInput, canonical_limbs, finite};
use cdpm_core::choice::Choice;

/// Joints per body in the Azure Kinect body tracking SDK (k4abt).
const K4ABT_JOINTS: i32 = 32;

/// The canonical joints in k4abt's numbering (`k4abt_joint_id_t`), which the ZED SDK's
/// `BODY_34` shares.
pub(super) const K4ABT: [(i32, Joint); 15] = [
    (0, Joint::Pelvis),
    (3, Joint::Neck),
    (26, Joint::Head),
    (5, Joint::LeftShoulder),
    (6, Joint::LeftElbow),
    (7, Joint::LeftWrist),
    (12, Joint::RightShoulder),
    (13, Joint::RightElbow),
    (14, Joint::RightWrist),
    (18, Joint::LeftHip),
    (19, Joint::LeftKnee),
    (20, Joint::LeftAnkle),
    (22, Joint::RightHip),
    (23, Joint::RightKnee),
    (24, Joint::RightAnkle),
];

/// The k4abt joint number of `joint`.
pub fn k4abt_index(joint: Joint) -> i32 {
    K4ABT
        .iter()
        .find(|(_, j)| *j == joint)
        .map(|(k, _)| *k)
        .expect("every canonical joint has a k4abt number")
}

/// An Azure Kinect `MarkerArray` as people: 32 spheres per body, id = body·100 + joint (k4abt
/// numbering), metres, no confidence; a body is there while its markers come. Joints outside
/// the canonical set are read and left out.
pub fn from_azure_kinect(markers: &MarkerArray) -> Result<HumanSkeletonArray, String> {
    if markers.markers.len() > MAX_PEOPLE * K4ABT_JOINTS as usize {
        return Err(format!(
            "{} markers, more than {MAX_PEOPLE} bodies of {K4ABT_JOINTS} joints",
            markers.markers.len()
        ));
    }
    let Some(first) = markers.markers.first() else {
        // Nobody in view. The array carries no stamp then; the caller stamps it on arrival.
        return Ok(HumanSkeletonArray::default());
    };
    let header = first.header.clone();
    let mut people: Vec<HumanSkeleton> = Vec::new();
    let mut seen: Vec<i32> = Vec::new();
    for (k, marker) in markers.markers.iter().enumerate() {
        let what = format!("markers[{k}] (id {})", marker.id);
        if marker.r#type != Marker::SPHERE || marker.action != Marker::ADD {
            return Err(format!(
                "{what}: type {} action {}, not an added sphere",
                marker.r#type, marker.action
            ));
        }
        if marker.header != header {
            return Err(format!(
                "{what}: its header differs from the first marker's"
            ));
        }
        if marker.id < 0 || marker.id % 100 >= K4ABT_JOINTS {
            return Err(format!(
                "{what}: not body·100 + a joint below {K4ABT_JOINTS}"
            ));
        }
        if seen.contains(&marker.id) {
            return Err(format!("{what}: comes twice"));
        }
        seen.push(marker.id);
        let position = marker.pose.position;
        if !finite(&position) {
            return Err(format!("{what}: position not finite"));
        }
        let (body, joint) = ((marker.id / 100).to_string(), marker.id % 100);
        let Some((_, canonical)) = K4ABT.iter().find(|(n, _)| *n == joint) else {
            continue;
        };
        let person = match people.iter().position(|p| p.id == body) {
            Some(p) => p,
            None => {
                people.push(HumanSkeleton {
                    id: body,
                    source: SkeletonInput::AzureKinect.name().to_owned(),
                    tracking_state: HumanSkeleton::TRACKING_OK,
                    confidence: 1.0,
                    joints: Vec::new(),
                    limbs: Vec::new(),
                });
                people.len() - 1
            }
        };
        people[person].joints.push(HumanJoint {
            name: canonical.name().to_owned(),
            position,
            confidence: 1.0,
        });
    }
    if people.len() > MAX_PEOPLE {
        return Err(format!("{} bodies, more than {MAX_PEOPLE}", people.len()));
    }
    for person in &mut people {
        person.limbs = canonical_limbs();
    }
    Ok(HumanSkeletonArray { header, people })
}

/// A skeleton as an Azure Kinect publishes it, for `cdpm_human_sim`: one sphere per joint of
/// body `body` (the canonical joints only; a real tracker sends all 32).
pub fn azure_kinect_markers(
    header: &Header,
    body: i32,
    skeleton: &cdpm_core::human::Skeleton,
) -> Vec<Marker> {
    Joint::ALL
        .iter()
        .filter_map(|&joint| {
            let at = skeleton.joint(joint)?;
            let mut marker = Marker {
                header: header.clone(),
                id: body * 100 + k4abt_index(joint),
                r#type: Marker::SPHERE,
                action: Marker::ADD,
                ..Marker::default()
            };
            marker.pose.position = at.into();
            marker.pose.orientation.w = 1.0;
            Some(marker)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision_monitor::skeletons::{checked_native, native_person};
    use crate::test_files::{circular_operator, people, world_frames};
    use crate::tf_buffer::TfBuffer;
    use cdpm_msgs::builtin_interfaces::Time;

    #[test]
    fn kinect_markers_and_native_messages_give_the_same_people() {
        let skeleton = circular_operator().skeleton_at(10.0);
        let header = Header::new(Time::from_nanos(10_000_000_000), "world");
        let markers = MarkerArray {
            markers: azure_kinect_markers(&header, 3, &skeleton),
        };
        let from_kinect = from_azure_kinect(&markers).unwrap();
        let native = HumanSkeletonArray {
            header,
            people: vec![native_person("3", &skeleton)],
        };
        checked_native(&native).unwrap();
        let a = people(&from_kinect, &world_frames(), &TfBuffer::default(), 0.05).unwrap();
        let b = people(&native, &world_frames(), &TfBuffer::default(), 0.05).unwrap();
        assert_eq!(a[0].limbs, b[0].limbs);
        assert_eq!(a[0].id, "3");
        let expected = skeleton.limbs(0.05);
        assert_eq!(a[0].limbs, expected, "the canonical limbs, exactly");
    }

    #[test]
    fn several_bodies_are_several_people_and_a_body_missing_a_joint_leaves_them_unknown() {
        let (near, far) = (
            circular_operator().skeleton_at(10.0),
            circular_operator().skeleton_at(0.0),
        );
        let header = Header::new(Time::from_nanos(1), "world");
        let mut markers = azure_kinect_markers(&header, 1, &near);
        markers.extend(azure_kinect_markers(&header, 2, &far));
        let read = from_azure_kinect(&MarkerArray {
            markers: markers.clone(),
        })
        .unwrap();
        let seen = people(&read, &world_frames(), &TfBuffer::default(), 0.05).unwrap();
        let ids: Vec<&str> = seen.iter().map(|p| p.id.as_str()).collect();
        assert_eq!(ids, ["1", "2"]);
        assert_eq!(seen[0].limbs, near.limbs(0.05));
        assert_eq!(seen[1].limbs, far.limbs(0.05));
        // Body 2 without its right wrist (k4abt 14): not a body without a right forearm.
        markers.retain(|m| m.id != 214);
        let read = from_azure_kinect(&MarkerArray { markers }).unwrap();
        let why = people(&read, &world_frames(), &TfBuffer::default(), 0.05).unwrap_err();
        assert_eq!(why, "person \"2\": no joint right_wrist");
    }

    #[test]
    fn malformed_kinect_input_is_refused_with_the_marker_named() {
        let skeleton = circular_operator().skeleton_at(0.0);
        let header = Header::new(Time::from_nanos(1), "depth_camera_link");
        let good = azure_kinect_markers(&header, 0, &skeleton);
        let refuse = |change: &dyn Fn(&mut Vec<Marker>)| {
            let mut markers = good.clone();
            change(&mut markers);
            from_azure_kinect(&MarkerArray { markers }).unwrap_err()
        };
        assert_eq!(
            refuse(&|m| m[2].pose.position.z = f64::NAN),
            "markers[2] (id 26): position not finite"
        );
        assert_eq!(
            refuse(&|m| m[1].id = 45),
            "markers[1] (id 45): not body·100 + a joint below 32"
        );
        assert_eq!(
            refuse(&|m| m[1].id = m[0].id),
            "markers[1] (id 0): comes twice"
        );
        assert!(refuse(&|m| m[3].r#type = Marker::CUBE).contains("not an added sphere"));
        assert!(
            refuse(&|m| {
                let one = m[0].clone();
                m.resize(10_000, one);
            })
            .starts_with("10000 markers")
        );
        // A joint outside the canonical set (a hand tip) is read and left out.
        let mut markers = good.clone();
        let mut tip = markers[0].clone();
        tip.id = 16;
        markers.push(tip);
        let read = from_azure_kinect(&MarkerArray { markers }).unwrap();
        assert_eq!(read.people[0].joints.len(), 15);
    }
}
