//! A transform buffer, as tf2's for the runtime (ros2-client has none): `/tf` and `/tf_static`
//! in, the transform between two frames at a stamp out. No DDS.
//!
//! Each frame has one parent (the last message naming it sets it). A static transform holds at
//! every stamp; a dynamic one is interpolated between the two samples around the stamp (linear
//! in translation, spherical in rotation) and never extrapolated: a stamp outside a dynamic
//! link's samples has no transform, as in tf2. Memory is bounded: at most [`MAX_FRAMES`]
//! frames, and per dynamic link the samples of the last `history` (at most [`MAX_SAMPLES`]).
//! When the frames are full, a dynamic link not heard from for longer than the history (a
//! tracked body that left: ROS4HRI names each body's frames anew) makes room for a new one.

use std::collections::{HashMap, VecDeque};

use cdpm_msgs::tf2_msgs::TFMessage;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

/// Most frames a buffer knows: a robot with its cameras and people has a few hundred.
pub const MAX_FRAMES: usize = 1000;
/// Most samples kept per dynamic link.
pub const MAX_SAMPLES: usize = 1000;
/// Longest chain from a frame to its root: deeper is a loop.
const MAX_DEPTH: usize = 100;

/// How one frame hangs from its parent.
#[derive(Debug, Clone)]
struct Link {
    parent: String,
    fixed: Option<Isometry3<f64>>,
    /// Stamp (ns) and pose of the frame in its parent, oldest first.
    samples: VecDeque<(i64, Isometry3<f64>)>,
}

/// The buffer.
#[derive(Debug, Clone)]
pub struct TfBuffer {
    links: HashMap<String, Link>,
    history_ns: i64,
}

impl Default for TfBuffer {
    /// A buffer keeping 10 s of each dynamic link, as tf2's default cache.
    fn default() -> Self {
        Self::new(10_000_000_000)
    }
}

impl TfBuffer {
    /// A buffer keeping `history_ns` of each dynamic link.
    pub fn new(history_ns: i64) -> Self {
        Self {
            links: HashMap::new(),
            history_ns,
        }
    }

    /// Takes in a `/tf` (`fixed` false) or `/tf_static` message; each transform that is not a
    /// pose (a frame name empty or its own parent, a translation not finite, a quaternion far
    /// from unit length) is left out and named in the error, the others are kept.
    pub fn insert(&mut self, message: &TFMessage, fixed: bool) -> Result<(), String> {
        let mut refused = Vec::new();
        for (k, t) in message.transforms.iter().enumerate() {
            let (parent, child) = (&t.header.frame_id, &t.child_frame_id);
            let pose = pose_of(&t.transform);
            let why = if parent.is_empty() || child.is_empty() || parent == child {
                Some(format!("frames {parent:?} → {child:?}"))
            } else if pose.is_none() {
                Some(format!("{parent} → {child}: not a pose"))
            } else if !self.links.contains_key(child)
                && self.links.len() >= MAX_FRAMES
                && !self.forget_stalest((!fixed).then(|| t.header.stamp.to_nanos()))
            {
                Some(format!("{child}: more than {MAX_FRAMES} frames"))
            } else {
                None
            };
            if let Some(why) = why {
                refused.push(format!("transforms[{k}]: {why}"));
                continue;
            }
            let pose = pose.expect("checked");
            let link = self.links.entry(child.clone()).or_insert_with(|| Link {
                parent: parent.clone(),
                fixed: None,
                samples: VecDeque::new(),
            });
            if link.parent != *parent {
                *link = Link {
                    parent: parent.clone(),
                    fixed: None,
                    samples: VecDeque::new(),
                };
            }
            if fixed {
                link.fixed = Some(pose);
                link.samples.clear();
            } else {
                link.fixed = None;
                let stamp = t.header.stamp.to_nanos();
                // Time went back past the history (a replayed bag, or one sample stamped far
                // ahead): start the link again rather than drop every sample from now on.
                if link
                    .samples
                    .back()
                    .is_some_and(|(newest, _)| stamp < newest - self.history_ns)
                {
                    link.samples.clear();
                }
                let at = link.samples.partition_point(|(s, _)| *s <= stamp);
                if at > 0 && link.samples[at - 1].0 == stamp {
                    link.samples[at - 1].1 = pose;
                } else {
                    link.samples.insert(at, (stamp, pose));
                }
                let newest = link.samples.back().map_or(stamp, |(s, _)| *s);
                while link.samples.len() > MAX_SAMPLES
                    || link
                        .samples
                        .front()
                        .is_some_and(|(s, _)| newest - s > self.history_ns)
                {
                    link.samples.pop_front();
                }
            }
        }
        if refused.is_empty() {
            Ok(())
        } else {
            Err(refused.join("; "))
        }
    }

    /// Forgets the dynamic link heard from longest ago if that is more than the history before
    /// the newest sample of any, or `incoming_ns` (a dynamic sample's stamp); whether it did.
    fn forget_stalest(&mut self, incoming_ns: Option<i64>) -> bool {
        let newest_of = |link: &Link| link.samples.back().map(|(s, _)| *s);
        let newest = self
            .links
            .values()
            .filter_map(newest_of)
            .chain(incoming_ns)
            .max();
        let stalest = self
            .links
            .iter()
            .filter(|(_, link)| link.fixed.is_none())
            .filter_map(|(frame, link)| Some((newest_of(link)?, frame)))
            .min();
        match (newest, stalest) {
            (Some(newest), Some((heard, frame))) if newest - heard > self.history_ns => {
                let frame = frame.clone();
                self.links.remove(&frame);
                true
            }
            _ => false,
        }
    }

    /// The pose of frame `source` in frame `target` at `stamp_ns`: what takes a point given in
    /// `source` to `target`.
    pub fn lookup(
        &self,
        target: &str,
        source: &str,
        stamp_ns: i64,
    ) -> Result<Isometry3<f64>, String> {
        let up_from_source = self.chain(source)?;
        let up_from_target = self.chain(target)?;
        // The first frame on the source's way up that is on the target's too.
        let Some((s, t)) = up_from_source.iter().enumerate().find_map(|(s, frame)| {
            up_from_target
                .iter()
                .position(|f| f == frame)
                .map(|t| (s, t))
        }) else {
            return Err(format!("{source} and {target} are not in one TF tree"));
        };
        let source_in_common = self.compose(&up_from_source[..=s], stamp_ns)?;
        let target_in_common = self.compose(&up_from_target[..=t], stamp_ns)?;
        Ok(target_in_common.inverse() * source_in_common)
    }

    /// `frame`, its parent, its parent's parent … to its root.
    fn chain(&self, frame: &str) -> Result<Vec<String>, String> {
        let mut chain = vec![frame.to_owned()];
        while let Some(link) = self.links.get(chain.last().expect("not empty")) {
            if chain.contains(&link.parent) {
                return Err(format!("the TF tree above {frame} loops"));
            }
            if chain.len() > MAX_DEPTH {
                return Err(format!(
                    "{frame} is more than {MAX_DEPTH} links from its root"
                ));
            }
            chain.push(link.parent.clone());
        }
        Ok(chain)
    }

    /// The pose of `chain[0]` in the last frame of `chain` at `stamp_ns`.
    fn compose(&self, chain: &[String], stamp_ns: i64) -> Result<Isometry3<f64>, String> {
        let mut pose = Isometry3::identity();
        for child in &chain[..chain.len() - 1] {
            let link = &self.links[child];
            pose = link_pose(link, child, stamp_ns)? * pose;
        }
        Ok(pose)
    }
}

/// The pose of `child` in its parent at `stamp_ns`.
fn link_pose(link: &Link, child: &str, stamp_ns: i64) -> Result<Isometry3<f64>, String> {
    if let Some(fixed) = link.fixed {
        return Ok(fixed);
    }
    let samples = &link.samples;
    let at = samples.partition_point(|(s, _)| *s < stamp_ns);
    let range = || {
        let (first, last) = (samples.front().map(|s| s.0), samples.back().map(|s| s.0));
        format!(
            "no transform {} → {child} at {stamp_ns} ns (it has {first:?} … {last:?})",
            link.parent
        )
    };
    match (at.checked_sub(1).map(|k| samples[k]), samples.get(at)) {
        (_, Some((s, pose))) if *s == stamp_ns => Ok(*pose),
        (Some((s0, a)), Some((s1, b))) => {
            let share = (stamp_ns - s0) as f64 / (s1 - s0) as f64;
            let translation = a.translation.vector.lerp(&b.translation.vector, share);
            let rotation = a.rotation.slerp(&b.rotation, share);
            Ok(Isometry3::from_parts(
                Translation3::from(translation),
                rotation,
            ))
        }
        _ => Err(range()),
    }
}

/// The pose of a transform, if it is one: finite, with a quaternion within 1e-3 of unit
/// length (normalised), as tf2 requires.
fn pose_of(t: &cdpm_msgs::geometry_msgs::Transform) -> Option<Isometry3<f64>> {
    let (v, q) = (&t.translation, &t.rotation);
    let values = [v.x, v.y, v.z, q.x, q.y, q.z, q.w];
    if !values.iter().all(|x| x.is_finite()) {
        return None;
    }
    let quaternion = Quaternion::new(q.w, q.x, q.y, q.z);
    if (quaternion.norm() - 1.0).abs() > 1e-3 {
        return None;
    }
    Some(Isometry3::from_parts(
        Translation3::new(v.x, v.y, v.z),
        UnitQuaternion::from_quaternion(quaternion),
    ))
}

/// A transform of `child` in `parent` at `stamp_ns`: moved by `xyz`, turned by `yaw` about z.
pub(crate) fn transform(
    parent: &str,
    child: &str,
    stamp_ns: i64,
    xyz: [f64; 3],
    yaw: f64,
) -> cdpm_msgs::geometry_msgs::TransformStamped {
    let q = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
    cdpm_msgs::geometry_msgs::TransformStamped {
        header: cdpm_msgs::std_msgs::Header::new(
            cdpm_msgs::builtin_interfaces::Time::from_nanos(stamp_ns),
            parent,
        ),
        child_frame_id: child.into(),
        transform: cdpm_msgs::geometry_msgs::Transform {
            translation: cdpm_msgs::geometry_msgs::Vector3 {
                x: xyz[0],
                y: xyz[1],
                z: xyz[2],
            },
            rotation: cdpm_msgs::geometry_msgs::Quaternion {
                x: q.i,
                y: q.j,
                z: q.k,
                w: q.w,
            },
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cdpm_msgs::builtin_interfaces::Time;
    use cdpm_msgs::geometry_msgs::TransformStamped;
    use nalgebra::{Point3, Vector3 as V};

    fn message(transforms: Vec<TransformStamped>) -> TFMessage {
        TFMessage { transforms }
    }

    #[test]
    fn a_chain_of_static_and_dynamic_links_places_a_point_as_composed_by_hand() {
        // world → base (static, 1 m along x, turned 90° about z) → camera (dynamic, rising
        // from 1 m to 2 m over a second); and a person frame under the camera.
        let quarter = std::f64::consts::FRAC_PI_2;
        let mut tf = TfBuffer::default();
        tf.insert(
            &message(vec![transform(
                "world",
                "base",
                0,
                [1.0, 0.0, 0.0],
                quarter,
            )]),
            true,
        )
        .unwrap();
        tf.insert(
            &message(vec![transform("base", "camera", 0, [0.0, 0.0, 1.0], 0.0)]),
            false,
        )
        .unwrap();
        tf.insert(
            &message(vec![transform(
                "base",
                "camera",
                1_000_000_000,
                [0.0, 0.0, 2.0],
                0.0,
            )]),
            false,
        )
        .unwrap();
        // Half way: camera 1.5 m up; a point 1 m ahead of the camera (its x) is, after the
        // base's quarter turn, at world (1, 1, 1.5).
        let pose = tf.lookup("world", "camera", 500_000_000).unwrap();
        let p = pose * Point3::new(1.0, 0.0, 0.0);
        assert!((p - Point3::new(1.0, 1.0, 1.5)).norm() < 1e-12, "{p}");
        // And back: the world origin seen from the camera.
        let back = tf.lookup("camera", "world", 500_000_000).unwrap() * Point3::origin();
        assert!((pose * back - Point3::origin()).norm() < 1e-12);
        // Between two frames under one parent.
        tf.insert(
            &message(vec![transform("base", "person_1", 0, [0.0, 2.0, 0.0], 0.0)]),
            true,
        )
        .unwrap();
        let seen = tf.lookup("camera", "person_1", 0).unwrap() * Point3::origin();
        assert!(
            (seen.coords - V::new(0.0, 2.0, -1.0)).norm() < 1e-12,
            "{seen}"
        );
    }

    #[test]
    fn no_transform_is_guessed() {
        let mut tf = TfBuffer::default();
        tf.insert(
            &message(vec![transform("world", "camera", 1_000, [0.0; 3], 0.0)]),
            false,
        )
        .unwrap();
        tf.insert(
            &message(vec![transform("world", "camera", 2_000, [0.0; 3], 0.0)]),
            false,
        )
        .unwrap();
        assert!(tf.lookup("world", "camera", 1_500).is_ok());
        // Outside the samples: no extrapolation, before or after.
        let why = tf.lookup("world", "camera", 2_001).unwrap_err();
        assert!(
            why.contains("no transform world → camera at 2001 ns"),
            "{why}"
        );
        assert!(tf.lookup("world", "camera", 999).is_err());
        // A frame nobody published, and one in another tree.
        assert!(
            tf.lookup("world", "depth_camera_link", 1_500)
                .unwrap_err()
                .contains("not in one TF tree")
        );
        tf.insert(
            &message(vec![transform("map", "odom", 0, [0.0; 3], 0.0)]),
            true,
        )
        .unwrap();
        assert!(tf.lookup("world", "odom", 1_500).is_err());
    }

    #[test]
    fn bad_transforms_are_refused_by_name_and_memory_stays_bounded() {
        let mut tf = TfBuffer::new(1_000);
        let mut bad = transform("world", "camera", 0, [f64::NAN, 0.0, 0.0], 0.0);
        let mut unnormal = transform("world", "camera", 0, [0.0; 3], 0.0);
        unnormal.transform.rotation.w = 2.0;
        let own_parent = transform("camera", "camera", 0, [0.0; 3], 0.0);
        let why = tf
            .insert(&message(vec![bad.clone(), unnormal, own_parent]), false)
            .unwrap_err();
        assert!(
            why.starts_with("transforms[0]: world → camera: not a pose"),
            "{why}"
        );
        assert!(
            why.contains("transforms[2]: frames \"camera\" → \"camera\""),
            "{why}"
        );
        assert!(tf.lookup("world", "camera", 0).is_err(), "nothing kept");
        // A loop is found, not followed.
        tf.insert(&message(vec![transform("a", "b", 0, [0.0; 3], 0.0)]), true)
            .unwrap();
        tf.insert(&message(vec![transform("b", "a", 0, [0.0; 3], 0.0)]), true)
            .unwrap();
        assert!(tf.lookup("world", "a", 0).unwrap_err().contains("loops"));
        // History: only the last microsecond of samples, and at most MAX_SAMPLES of them.
        bad.transform.translation.x = 0.0;
        for k in 0..3_000 {
            bad.header.stamp = Time::from_nanos(k);
            tf.insert(&message(vec![bad.clone()]), false).unwrap();
        }
        assert!(tf.links["camera"].samples.len() <= MAX_SAMPLES);
        assert!(
            tf.lookup("world", "camera", 1_000).is_err(),
            "older than the history"
        );
        // Frames: at most MAX_FRAMES.
        let many: Vec<_> = (0..MAX_FRAMES + 10)
            .map(|k| transform("world", &format!("f{k}"), 0, [0.0; 3], 0.0))
            .collect();
        assert!(
            tf.insert(&message(many), true)
                .unwrap_err()
                .contains("more than 1000 frames")
        );
        assert!(tf.links.len() <= MAX_FRAMES);
    }

    #[test]
    fn the_frames_of_a_body_long_gone_make_room_for_new_ones() {
        let mut tf = TfBuffer::new(1_000);
        let body =
            |k: usize, stamp| transform("world", &format!("l_wrist_{k}"), stamp, [0.0; 3], 0.0);
        let fill: Vec<_> = (0..MAX_FRAMES).map(|k| body(k, 0)).collect();
        tf.insert(&message(fill), false).unwrap();
        // Within the history: every frame may still be needed, the new one is refused.
        let why = tf.insert(&message(vec![body(MAX_FRAMES, 1_000)]), false);
        assert!(why.unwrap_err().contains("more than 1000 frames"));
        // Past it: one gone body's frame makes room, and the newest frames stay.
        tf.insert(&message(vec![body(0, 2_000)]), false).unwrap();
        tf.insert(&message(vec![body(MAX_FRAMES, 2_001)]), false)
            .unwrap();
        assert_eq!(tf.links.len(), MAX_FRAMES);
        assert!(
            tf.lookup("world", &format!("l_wrist_{MAX_FRAMES}"), 2_001)
                .is_ok()
        );
        assert!(tf.lookup("world", "l_wrist_0", 2_000).is_ok());
        // A new body's first sample is enough to tell how old the others are.
        tf.insert(&message(vec![body(MAX_FRAMES + 1, 2_002)]), false)
            .unwrap();
        assert!(
            tf.links
                .contains_key(&format!("l_wrist_{}", MAX_FRAMES + 1))
        );
        // A static frame is never forgotten.
        let mut fixed = TfBuffer::new(1_000);
        let frames: Vec<_> = (0..MAX_FRAMES).map(|k| body(k, 0)).collect();
        fixed.insert(&message(frames), true).unwrap();
        let late = fixed.insert(&message(vec![body(MAX_FRAMES, 5_000)]), false);
        assert!(late.unwrap_err().contains("more than 1000 frames"));
    }
}
