//! ROS4HRI (REP-155) body tracking: the ids of the bodies tracked, `hri_msgs/IdsList` on
//! `/humans/bodies/tracked`, and each body's joints as TF frames `<link>_<id>` (REP-155's
//! kinematic model, as `human_description` builds it for `robot_state_publisher`), read from
//! the TF buffer into one `HumanSkeletonArray` in the world frame; and back, for
//! `cdpm_human_sim`. No DDS.
//!
//! A list often comes before the frames of its stamp (they go through another node and
//! topic), so it waits in [`PendingBodies`] until the TF tree places every body at its stamp.
//! One that is never placed is given up and leaves the people unknown; nothing is guessed from
//! frames of another time.

use std::collections::VecDeque;

use cdpm_core::choice::Choice;
use cdpm_core::human::{Joint, Skeleton};
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{HumanJoint, HumanSkeleton, HumanSkeletonArray};
use cdpm_msgs::geometry_msgs::Point;
use cdpm_msgs::hri_msgs::IdsList;
use cdpm_msgs::std_msgs::Header;
use cdpm_msgs::tf2_msgs::TFMessage;

use super::skeletons::{MAX_PEOPLE, SkeletonInput, canonical_limbs};
use crate::tf_buffer::{TfBuffer, transform};

/// The canonical joints as REP-155 frames, `<prefix>_<id>`: `body_<id>` is at the middle of the
/// hips (REP-155's body frame), `torso_<id>` at the middle of the shoulders (human_description's
/// torso link), the canonical pelvis and neck; the others are the joints of their names.
pub const REP155: [(Joint, &str); 15] = [
    (Joint::Pelvis, "body"),
    (Joint::Neck, "torso"),
    (Joint::Head, "head"),
    (Joint::LeftShoulder, "l_shoulder"),
    (Joint::LeftElbow, "l_elbow"),
    (Joint::LeftWrist, "l_wrist"),
    (Joint::RightShoulder, "r_shoulder"),
    (Joint::RightElbow, "r_elbow"),
    (Joint::RightWrist, "r_wrist"),
    (Joint::LeftHip, "l_hip"),
    (Joint::LeftKnee, "l_knee"),
    (Joint::LeftAnkle, "l_ankle"),
    (Joint::RightHip, "r_hip"),
    (Joint::RightKnee, "r_knee"),
    (Joint::RightAnkle, "r_ankle"),
];

/// Longest body id read: REP-155 asks for short ones (its examples have 5 characters).
const MAX_ID_LEN: usize = 64;
/// Lists kept waiting for their frames: two seconds of a 30 Hz tracker.
const MAX_WAITING: usize = 64;

/// The TF frame of link `prefix` of body `id`.
pub fn frame(prefix: &str, id: &str) -> String {
    format!("{prefix}_{id}")
}

/// An `IdsList` that can be read: at most [`MAX_PEOPLE`] ids, each distinct and a frame-name
/// suffix (letters, digits, `_`, `-`; at most 64). Its stamp is when the frames are looked up
/// (zero is a time like any other: a lockstep run starts there).
pub fn checked_ids(list: &IdsList) -> Result<(), String> {
    if list.ids.len() > MAX_PEOPLE {
        return Err(format!("{} ids, more than {MAX_PEOPLE}", list.ids.len()));
    }
    for (k, id) in list.ids.iter().enumerate() {
        let fits = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-';
        if id.is_empty() || id.len() > MAX_ID_LEN || !id.chars().all(fits) {
            return Err(format!(
                "ids[{k}] {id:?}: not 1 to {MAX_ID_LEN} letters, digits, _ or -"
            ));
        }
        if list.ids[..k].contains(id) {
            return Err(format!("ids[{k}] {id:?}: comes twice"));
        }
    }
    Ok(())
}

/// The bodies of a checked `list`, in frame `world`, each joint where the TF tree has its frame
/// at the list's stamp; or why one is not placed.
pub fn skeletons_at(
    list: &IdsList,
    tf: &TfBuffer,
    world: &str,
) -> Result<HumanSkeletonArray, String> {
    let stamp_ns = list.header.stamp.to_nanos();
    let people = list
        .ids
        .iter()
        .map(|id| {
            let joints = REP155
                .iter()
                .map(|(joint, prefix)| {
                    let at = tf
                        .lookup(world, &frame(prefix, id), stamp_ns)
                        .map_err(|why| format!("body {id:?}: {why}"))?
                        .translation
                        .vector;
                    Ok(HumanJoint {
                        name: joint.name().to_owned(),
                        position: Point {
                            x: at.x,
                            y: at.y,
                            z: at.z,
                        },
                        confidence: 1.0,
                    })
                })
                .collect::<Result<_, String>>()?;
            Ok(HumanSkeleton {
                id: id.clone(),
                source: SkeletonInput::Ros4Hri.name().to_owned(),
                tracking_state: HumanSkeleton::TRACKING_OK,
                confidence: 1.0,
                joints,
                limbs: canonical_limbs(),
            })
        })
        .collect::<Result<_, String>>()?;
    Ok(HumanSkeletonArray {
        header: Header {
            stamp: list.header.stamp,
            frame_id: world.to_owned(),
        },
        people,
    })
}

/// What became of a list that waited.
#[derive(Debug, Clone, PartialEq)]
pub enum Placement {
    /// Its bodies, placed.
    Placed(HumanSkeletonArray),
    /// Its frames did not come (a newer list was placed first, or too many waited): the people
    /// at its stamp are unknown.
    GivenUp {
        /// The list's stamp.
        stamp: Time,
        /// Why.
        why: String,
    },
}

/// Lists waiting for their bodies' frames, oldest first.
#[derive(Debug, Default)]
pub struct PendingBodies {
    waiting: VecDeque<IdsList>,
    given_up: Vec<Placement>,
}

impl PendingBodies {
    /// A list heard, checked; it waits for [`Self::placed`].
    pub fn offer(&mut self, list: IdsList) -> Result<(), String> {
        checked_ids(&list)?;
        if self.waiting.len() == MAX_WAITING
            && let Some(oldest) = self.waiting.pop_front()
        {
            self.given_up.push(Placement::GivenUp {
                stamp: oldest.header.stamp,
                why: format!("its bodies' frames did not come while {MAX_WAITING} lists waited"),
            });
        }
        self.waiting.push_back(list);
        Ok(())
    }

    /// The lists done with, oldest first: those given up, and every one up to the newest the
    /// TF tree `tf` now places in `world`. The others wait on.
    pub fn placed(&mut self, tf: &TfBuffer, world: &str) -> Vec<Placement> {
        let mut done = std::mem::take(&mut self.given_up);
        let results: Vec<Result<HumanSkeletonArray, String>> = self
            .waiting
            .iter()
            .map(|list| skeletons_at(list, tf, world))
            .collect();
        let Some(newest) = results.iter().rposition(Result::is_ok) else {
            return done;
        };
        for (list, result) in self.waiting.drain(..=newest).zip(results) {
            done.push(match result {
                Ok(bodies) => Placement::Placed(bodies),
                Err(why) => Placement::GivenUp {
                    stamp: list.header.stamp,
                    why: format!("a newer list was placed first: {why}"),
                },
            });
        }
        done
    }
}

/// A skeleton as a ROS4HRI tracker publishes it, for `cdpm_human_sim`: the list with body `id`,
/// and its frames on `/tf` (`body_<id>` in the header's frame, every other link in `body_<id>`,
/// unturned), all at the header's stamp.
pub fn ros4hri_sample(header: &Header, id: &str, skeleton: &Skeleton) -> (TFMessage, IdsList) {
    let stamp_ns = header.stamp.to_nanos();
    let body = frame("body", id);
    let pelvis = skeleton.joint(Joint::Pelvis);
    let transforms = REP155
        .iter()
        .filter_map(|(joint, prefix)| {
            let (at, pelvis) = (skeleton.joint(*joint)?, pelvis?);
            Some(if *joint == Joint::Pelvis {
                transform(&header.frame_id, &body, stamp_ns, at.coords.into(), 0.0)
            } else {
                let offset = at - pelvis;
                transform(&body, &frame(prefix, id), stamp_ns, offset.into(), 0.0)
            })
        })
        .collect();
    let list = IdsList {
        header: header.clone(),
        ids: vec![id.to_owned()],
    };
    (TFMessage { transforms }, list)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision_monitor::skeletons::{checked_native, native_person};
    use crate::test_files::{circular_operator, people, world_frames};

    const STAMP_NS: i64 = 10_000_000_000;

    fn sample(id: &str) -> (TFMessage, IdsList) {
        let skeleton = circular_operator().skeleton_at(10.0);
        ros4hri_sample(
            &Header::new(Time::from_nanos(STAMP_NS), "world"),
            id,
            &skeleton,
        )
    }

    #[test]
    fn a_ros4hri_body_gives_the_same_people_as_the_native_message() {
        let skeleton = circular_operator().skeleton_at(10.0);
        let (frames, list) = sample("67dd1");
        let mut tf = TfBuffer::default();
        tf.insert(&frames, false).unwrap();
        let read = skeletons_at(&list, &tf, "world").unwrap();
        checked_native(&read).unwrap();
        let header = Header::new(Time::from_nanos(STAMP_NS), "world");
        let native = HumanSkeletonArray {
            header,
            people: vec![native_person("67dd1", &skeleton)],
        };
        let from_hri = people(&read, &world_frames(), &tf, 0.05).unwrap();
        let from_native = people(&native, &world_frames(), &tf, 0.05).unwrap();
        assert_eq!(from_hri[0].id, "67dd1");
        for (a, b) in from_hri[0].limbs.iter().zip(&from_native[0].limbs) {
            assert_eq!((&a.name, a.capsule.radius), (&b.name, b.capsule.radius));
            assert!((a.capsule.axis.start - b.capsule.axis.start).norm() < 1e-12);
            assert!((a.capsule.axis.end - b.capsule.axis.end).norm() < 1e-12);
        }
        assert_eq!(from_hri[0].limbs.len(), from_native[0].limbs.len());
    }

    #[test]
    fn a_list_waits_for_its_frames_and_is_placed_when_they_come() {
        let (frames, list) = sample("1");
        let mut pending = PendingBodies::default();
        pending.offer(list).unwrap();
        let mut tf = TfBuffer::default();
        assert_eq!(pending.placed(&tf, "world"), []);
        // Every frame but the right wrist: still waiting, nothing guessed.
        let mut partial = frames.clone();
        partial
            .transforms
            .retain(|t| t.child_frame_id != "r_wrist_1");
        tf.insert(&partial, false).unwrap();
        assert_eq!(pending.placed(&tf, "world"), []);
        tf.insert(&frames, false).unwrap();
        let done = pending.placed(&tf, "world");
        assert!(matches!(&done[..], [Placement::Placed(m)] if m.people[0].joints.len() == 15));
        assert_eq!(pending.placed(&tf, "world"), [], "each list once");
    }

    #[test]
    fn a_list_whose_frames_never_come_is_given_up_when_a_newer_one_is_placed() {
        let (_, old) = sample("1");
        let (frames, mut new) = sample("2");
        new.header.stamp = Time::from_nanos(STAMP_NS + 1);
        let mut frames = frames;
        for t in &mut frames.transforms {
            t.header.stamp = new.header.stamp;
        }
        let mut pending = PendingBodies::default();
        pending.offer(old).unwrap();
        pending.offer(new).unwrap();
        let mut tf = TfBuffer::default();
        tf.insert(&frames, false).unwrap();
        let done = pending.placed(&tf, "world");
        assert_eq!(done.len(), 2);
        assert!(matches!(&done[0], Placement::GivenUp { stamp, why }
                if stamp.to_nanos() == STAMP_NS && why.contains("body \"1\"")));
        assert!(matches!(&done[1], Placement::Placed(m) if m.people[0].id == "2"));
        // Too many waiting: the oldest is given up.
        let mut pending = PendingBodies::default();
        for k in 0..=MAX_WAITING {
            let (_, mut list) = sample("3");
            list.header.stamp = Time::from_nanos(STAMP_NS + k as i64);
            pending.offer(list).unwrap();
        }
        let done = pending.placed(&TfBuffer::default(), "world");
        assert!(
            matches!(&done[..], [Placement::GivenUp { stamp, .. }] if stamp.to_nanos() == STAMP_NS)
        );
    }

    #[test]
    fn malformed_lists_are_refused_with_the_id_named() {
        let (_, good) = sample("1");
        let refuse = |change: &dyn Fn(&mut IdsList)| {
            let mut list = good.clone();
            change(&mut list);
            PendingBodies::default().offer(list).unwrap_err()
        };
        assert_eq!(
            refuse(&|l| l.ids.push("1".into())),
            "ids[1] \"1\": comes twice"
        );
        assert_eq!(
            refuse(&|l| l.ids[0] = "../tf".into()),
            "ids[0] \"../tf\": not 1 to 64 letters, digits, _ or -"
        );
        assert!(refuse(&|l| l.ids[0] = "x".repeat(65)).contains("not 1 to 64"));
        assert_eq!(
            refuse(&|l| l.ids = (0..33).map(|k| k.to_string()).collect()),
            "33 ids, more than 32"
        );
        // Nobody tracked: known at once, without frames or a stamp.
        let empty = IdsList::default();
        let mut pending = PendingBodies::default();
        pending.offer(empty).unwrap();
        let done = pending.placed(&TfBuffer::default(), "world");
        assert!(matches!(&done[..], [Placement::Placed(m)] if m.people.is_empty()));
    }
}
