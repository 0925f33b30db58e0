//! Skeleton input: what trackers publish, mapped onto the canonical joints and limbs
//! ([`cdpm_core::human`]) as one `cdpm_msgs/HumanSkeletonArray` (the Azure Kinect's in
//! [`super::kinect`], the ZED's in [`super::zed`], ROS4HRI's in [`super::ros4hri`], our native
//! one checked here), then placed in the world frame as the people the cables are measured
//! against. No DDS.
//!
//! A sample that cannot be read (wrong sizes, a joint not finite, an unknown joint, more
//! markers or people than any tracker sends) is refused with the reason, and the caller drops
//! it. A sample that reads but cannot be trusted (a person whose tracking is lost, a frame with
//! no transform to the world) is kept as *people unknown*: the platform holds until a fresh one
//! shows them.

use cdpm_core::Pose;
use cdpm_core::choice::Choice;
use cdpm_core::distance::{Capsule, Segment};
use cdpm_core::human::{Joint, LIMBS, Limb, Person};
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{HumanJoint, HumanLimb, HumanSkeleton, HumanSkeletonArray};
use cdpm_msgs::geometry_msgs::Point;

use crate::tf_buffer::TfBuffer;
use nalgebra::{Isometry3, Point3, Translation3};

/// Which tracker's messages the monitor reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SkeletonInput {
    /// None: no person is watched for.
    None,
    /// `cdpm_msgs/HumanSkeletonArray` (`cdpm_human_sim`, or any adapter of the user's).
    Native,
    /// Azure Kinect (and Orbbec's K4A wrapper) body tracking: `visualization_msgs/MarkerArray`.
    AzureKinect,
    /// Stereolabs ZED body tracking: `zed_msgs/ObjectsStamped` (wrapper 5.x).
    Zed,
    /// The same, under the ZED wrapper 4.x's package name `zed_interfaces`.
    ZedInterfaces,
    /// ROS4HRI (REP-155): `hri_msgs/IdsList` of the bodies tracked, their joints on `/tf`.
    Ros4Hri,
}

impl Choice for SkeletonInput {
    const ALL: &'static [Self] = &[
        Self::None,
        Self::Native,
        Self::AzureKinect,
        Self::Zed,
        Self::ZedInterfaces,
        Self::Ros4Hri,
    ];

    fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Native => "native",
            Self::AzureKinect => "azure_kinect",
            Self::Zed => "zed",
            Self::ZedInterfaces => "zed_interfaces",
            Self::Ros4Hri => "ros4hri",
        }
    }
}

/// Most people one sample may hold (the Azure Kinect SDK tracks up to 6 bodies; the ZED SDK, a
/// few tens).
pub const MAX_PEOPLE: usize = 32;
/// Most joints one person may have (ZED's largest body format has 70 keypoints).
const MAX_JOINTS: usize = 100;

/// Whether every coordinate of `p` is a finite number.
pub(super) fn finite(p: &Point) -> bool {
    p.x.is_finite() && p.y.is_finite() && p.z.is_finite()
}

/// Every canonical limb: a tracker's person lacking a joint of one is then known to be
/// incompletely seen (people unknown), never a person without that limb.
pub(super) fn canonical_limbs() -> Vec<HumanLimb> {
    LIMBS
        .iter()
        .map(|spec| HumanLimb {
            name: spec.name.to_owned(),
            joint_a: spec.from.name().to_owned(),
            joint_b: spec.to.name().to_owned(),
            radius: spec.radius_m,
        })
        .collect()
}

/// A native `HumanSkeletonArray`, checked: canonical joint names, finite positions, limbs
/// between joints the person has, radii finite and ≥ 0, ids distinct, sizes within bounds.
pub fn checked_native(message: &HumanSkeletonArray) -> Result<(), String> {
    if message.people.len() > MAX_PEOPLE {
        return Err(format!(
            "{} people, more than {MAX_PEOPLE}",
            message.people.len()
        ));
    }
    for (p, person) in message.people.iter().enumerate() {
        let what = format!("people[{p}] (id {:?})", person.id);
        if message.people[..p]
            .iter()
            .any(|other| other.id == person.id)
        {
            return Err(format!("{what}: id comes twice"));
        }
        if person.joints.len() > MAX_JOINTS || person.limbs.len() > MAX_JOINTS {
            return Err(format!(
                "{what}: {} joints and {} limbs, more than {MAX_JOINTS}",
                person.joints.len(),
                person.limbs.len()
            ));
        }
        for (j, joint) in person.joints.iter().enumerate() {
            if Joint::from_name(&joint.name).is_none() {
                return Err(format!(
                    "{what}.joints[{j}]: unknown joint {:?}",
                    joint.name
                ));
            }
            if !finite(&joint.position) {
                return Err(format!(
                    "{what}.joints[{j}] ({}): position not finite",
                    joint.name
                ));
            }
        }
        for (l, limb) in person.limbs.iter().enumerate() {
            let has = |name: &str| person.joints.iter().any(|j| j.name == name);
            if !has(&limb.joint_a) || !has(&limb.joint_b) {
                return Err(format!(
                    "{what}.limbs[{l}] ({}): joints {:?}–{:?} not both among the person's",
                    limb.name, limb.joint_a, limb.joint_b
                ));
            }
            if !(limb.radius.is_finite() && limb.radius >= 0.0) {
                return Err(format!(
                    "{what}.limbs[{l}] ({}): radius {}",
                    limb.name, limb.radius
                ));
            }
        }
    }
    Ok(())
}

/// A checked native `message` with every canonical limb on each person, at the larger of its
/// own radius and the sender's for a limb of that name, and the sender's other limbs kept: a
/// sender leaving a limb out, or making it thin, does not make it smaller than a body's.
pub fn with_canonical_limbs(message: &HumanSkeletonArray) -> HumanSkeletonArray {
    let mut message = message.clone();
    for person in &mut message.people {
        let mut limbs = canonical_limbs();
        for limb in &mut limbs {
            let sent = person.limbs.iter().filter(|l| l.name == limb.name);
            limb.radius = sent.fold(limb.radius, |r, l| r.max(l.radius));
        }
        let others = person
            .limbs
            .iter()
            .filter(|l| !limbs.iter().any(|c| c.name == l.name));
        let others: Vec<HumanLimb> = others.cloned().collect();
        limbs.extend(others);
        person.limbs = limbs;
    }
    message
}

/// The frames skeletons may come in: the world itself, one tracker frame with its fixed
/// placement in the world (a camera with no TF), and any frame the TF tree places.
#[derive(Debug, Clone, PartialEq)]
pub struct Frames {
    /// The world frame.
    pub world: String,
    /// The tracker's frame and its pose in the world (empty name: none).
    pub tracker: (String, Pose),
}

impl Frames {
    /// Where `frame` is in the world at `stamp_ns`, or why it cannot be placed.
    fn placement(
        &self,
        frame: &str,
        tf: &TfBuffer,
        stamp_ns: i64,
    ) -> Result<Isometry3<f64>, String> {
        if frame == self.world {
            return Ok(Isometry3::identity());
        }
        let (tracker, pose) = &self.tracker;
        if !tracker.is_empty() && frame == tracker {
            return Ok(Isometry3::from_parts(
                Translation3::from(pose.position),
                pose.orientation,
            ));
        }
        tf.lookup(&self.world, frame, stamp_ns).map_err(|why| {
            format!(
                "frame {frame:?} has no transform to {:?}: {why} (publish it on /tf or \
                 /tf_static, or set tracker_frame and tracker_pose)",
                self.world
            )
        })
    }
}

/// A checked `message` in the world frame: every joint placed, the header's frame the world's;
/// or why its frame cannot be placed (nobody in view is placed whatever the frame: an empty
/// MarkerArray has none).
pub fn in_world(
    message: &HumanSkeletonArray,
    frames: &Frames,
    tf: &TfBuffer,
) -> Result<HumanSkeletonArray, String> {
    let mut placed = message.clone();
    placed.header.frame_id.clone_from(&frames.world);
    if message.people.is_empty() {
        return Ok(placed);
    }
    let header = &message.header;
    let place = frames.placement(&header.frame_id, tf, header.stamp.to_nanos())?;
    for joint in placed.people.iter_mut().flat_map(|p| p.joints.iter_mut()) {
        let at = place * Point3::new(joint.position.x, joint.position.y, joint.position.z);
        joint.position = Point {
            x: at.x,
            y: at.y,
            z: at.z,
        };
    }
    Ok(placed)
}

/// The people of a checked `message` already [`in_world`], each limb swollen by
/// `uncertainty_m`; or why they are not known (a person not tracked).
pub fn people(message: &HumanSkeletonArray, uncertainty_m: f64) -> Result<Vec<Person>, String> {
    message
        .people
        .iter()
        .map(|person| {
            if person.tracking_state != HumanSkeleton::TRACKING_OK {
                return Err(format!(
                    "person {:?} ({}): tracking lost",
                    person.id, person.source
                ));
            }
            let joint = |name: &str| {
                let joint = person.joints.iter().find(|j| j.name == name);
                let joint =
                    joint.ok_or_else(|| format!("person {:?}: no joint {name}", person.id))?;
                let at = joint.position;
                Ok::<_, String>(Point3::new(at.x, at.y, at.z))
            };
            let limbs = person
                .limbs
                .iter()
                .map(|limb| {
                    Ok(Limb {
                        name: limb.name.clone(),
                        capsule: Capsule {
                            axis: Segment {
                                start: joint(&limb.joint_a)?,
                                end: joint(&limb.joint_b)?,
                            },
                            radius: limb.radius + uncertainty_m,
                        },
                    })
                })
                .collect::<Result<_, String>>()?;
            Ok(Person {
                id: person.id.clone(),
                limbs,
            })
        })
        .collect()
}

/// The people of a checked `message` and the message [`in_world`], as the collision monitor
/// measures a sample; or why its people are not known.
pub fn measure(
    message: &HumanSkeletonArray,
    frames: &Frames,
    tf: &TfBuffer,
    uncertainty_m: f64,
) -> Result<(Vec<Person>, HumanSkeletonArray), String> {
    let placed = in_world(message, frames, tf)?;
    Ok((people(&placed, uncertainty_m)?, placed))
}

/// A skeleton as the native message carries it, for `cdpm_human_sim`: the canonical joints
/// seen, and every canonical limb.
pub fn native_person(id: &str, skeleton: &cdpm_core::human::Skeleton) -> HumanSkeleton {
    let joints: Vec<HumanJoint> = Joint::ALL
        .iter()
        .filter_map(|&joint| {
            skeleton.joint(joint).map(|at| HumanJoint {
                name: joint.name().to_owned(),
                position: at.into(),
                confidence: 1.0,
            })
        })
        .collect();
    HumanSkeleton {
        id: id.to_owned(),
        source: SkeletonInput::Native.name().to_owned(),
        tracking_state: HumanSkeleton::TRACKING_OK,
        confidence: 1.0,
        limbs: canonical_limbs(),
        joints,
    }
}

/// The stamp of a sample that carries none (an empty `MarkerArray`): its arrival.
pub fn stamp_or(message: &HumanSkeletonArray, arrival: Time) -> Time {
    if message.header.stamp == Time::default() {
        arrival
    } else {
        message.header.stamp
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_files::{circular_operator, people, world_frames};
    use cdpm_msgs::std_msgs::Header;

    #[test]
    fn a_camera_frame_is_placed_by_the_tracker_pose_and_an_unknown_one_is_not_guessed() {
        let skeleton = circular_operator().skeleton_at(0.0);
        let header = Header::new(Time::from_nanos(1), "depth_camera_link");
        let message = HumanSkeletonArray {
            header,
            people: vec![native_person("1", &skeleton)],
        };
        assert_eq!(
            people(&message, &world_frames(), &TfBuffer::default(), 0.0).unwrap_err(),
            "frame \"depth_camera_link\" has no transform to \"world\": depth_camera_link and \
             world are not in one TF tree (publish it on /tf or /tf_static, or set tracker_frame \
             and tracker_pose)"
        );
        let placed = Frames {
            world: "world".into(),
            tracker: (
                "depth_camera_link".into(),
                Pose::from_xyz_rpy([1.0, 2.0, 3.0], [0.0, 0.0, std::f64::consts::FRAC_PI_2]),
            ),
        };
        let by_pose = people(&message, &placed, &TfBuffer::default(), 0.0).unwrap();
        let torso = &by_pose[0].limbs[0];
        let pelvis = skeleton.joint(Joint::Pelvis).unwrap();
        // Turned a quarter about z, then moved: (x, y, z) → (1 − y, 2 + x, 3 + z).
        let expected = Point3::new(1.0 - pelvis.y, 2.0 + pelvis.x, 3.0 + pelvis.z);
        assert!((torso.capsule.axis.start - expected).norm() < 1e-12);
        // What goes out on `skeletons`: every joint so placed, in the world frame.
        let out = in_world(&message, &placed, &TfBuffer::default()).unwrap();
        assert_eq!(out.header.frame_id, "world");
        for (seen, sent) in message.people[0].joints.iter().zip(&out.people[0].joints) {
            let (x, y, z) = (seen.position.x, seen.position.y, seen.position.z);
            assert_eq!(seen.name, sent.name);
            let at = Point3::new(sent.position.x, sent.position.y, sent.position.z);
            assert!((at - Point3::new(1.0 - y, 2.0 + x, 3.0 + z)).norm() < 1e-12);
        }
        // The same camera on /tf_static, two links deep (world → base → camera).
        let link =
            |parent, child, xyz, yaw| crate::tf_buffer::transform(parent, child, 0, xyz, yaw);
        let mut tf = TfBuffer::default();
        let tree = cdpm_msgs::tf2_msgs::TFMessage {
            transforms: vec![
                link("world", "base", [1.0, 0.0, 3.0], 0.0),
                link(
                    "base",
                    "depth_camera_link",
                    [0.0, 2.0, 0.0],
                    std::f64::consts::FRAC_PI_2,
                ),
            ],
        };
        tf.insert(&tree, true).unwrap();
        let by_tf = people(&message, &world_frames(), &tf, 0.0).unwrap();
        for (a, b) in by_tf[0].limbs.iter().zip(&by_pose[0].limbs) {
            assert!((a.capsule.axis.start - b.capsule.axis.start).norm() < 1e-12);
            assert!((a.capsule.axis.end - b.capsule.axis.end).norm() < 1e-12);
        }
    }

    #[test]
    fn a_person_whose_tracking_is_lost_leaves_the_people_unknown() {
        let skeleton = circular_operator().skeleton_at(0.0);
        let mut person = native_person("7", &skeleton);
        person.tracking_state = HumanSkeleton::TRACKING_SEARCHING;
        let message = HumanSkeletonArray {
            header: Header::new(Time::from_nanos(1), "world"),
            people: vec![person],
        };
        checked_native(&message).unwrap();
        assert_eq!(
            people(&message, &world_frames(), &TfBuffer::default(), 0.0).unwrap_err(),
            "person \"7\" (native): tracking lost"
        );
        let mut unknown = message.clone();
        unknown.people[0].tracking_state = HumanSkeleton::TRACKING_OK;
        unknown.people[0].joints[0].name = "left_pinky".into();
        assert_eq!(
            checked_native(&unknown).unwrap_err(),
            "people[0] (id \"7\").joints[0]: unknown joint \"left_pinky\""
        );
    }

    #[test]
    fn a_native_person_has_every_canonical_limb_at_least_as_thick_as_a_body() {
        let skeleton = circular_operator().skeleton_at(0.0);
        let mut person = native_person("1", &skeleton);
        person.limbs.retain(|l| l.name != "right_forearm");
        person.limbs[0].radius = 0.0;
        person.limbs.push(HumanLimb {
            name: "tool".into(),
            joint_a: "right_wrist".into(),
            joint_b: "right_elbow".into(),
            radius: 0.02,
        });
        let message = HumanSkeletonArray {
            header: Header::new(Time::from_nanos(1), "world"),
            people: vec![person],
        };
        checked_native(&message).unwrap();
        let read = with_canonical_limbs(&message);
        let limbs = &read.people[0].limbs;
        assert_eq!(limbs.len(), LIMBS.len() + 1);
        for (limb, spec) in limbs.iter().zip(&LIMBS) {
            assert_eq!(
                (limb.name.as_str(), limb.radius),
                (spec.name, spec.radius_m)
            );
        }
        assert_eq!(limbs.last().unwrap().name, "tool");
    }
}
