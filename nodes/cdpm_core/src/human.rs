//! Operators beside the robot (thesis chapter 5): a person is a set of limbs, capsules between
//! tracked joints, and every cable is measured against every limb.
//!
//! Trackers name and number their joints in their own ways; each adapter maps them onto the one
//! canonical joint set here ([`Joint`]), and the one canonical limb set ([`LIMBS`]) turns them
//! into capsules. A limb whose joints are not both seen is left out.

mod avoid;
mod operator;

pub use avoid::{HumanAction, HumanAvoidance, HumanConfig, HumanHold, HumanStep, too_close};
pub use operator::{OperatorError, ScriptedOperator};

use nalgebra::Point3;

use crate::CableGeometry;
use crate::distance::{Capsule, ClosestPoints, Segment, segment_capsule};

/// The canonical joints, as every adapter maps its tracker's onto them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Joint {
    /// Pelvis, between the hips.
    Pelvis,
    /// Neck, between the shoulders.
    Neck,
    /// Head centre.
    Head,
    /// Left shoulder.
    LeftShoulder,
    /// Left elbow.
    LeftElbow,
    /// Left wrist.
    LeftWrist,
    /// Right shoulder.
    RightShoulder,
    /// Right elbow.
    RightElbow,
    /// Right wrist.
    RightWrist,
    /// Left hip.
    LeftHip,
    /// Left knee.
    LeftKnee,
    /// Left ankle.
    LeftAnkle,
    /// Right hip.
    RightHip,
    /// Right knee.
    RightKnee,
    /// Right ankle.
    RightAnkle,
}

impl Joint {
    /// Every joint, in order.
    pub const ALL: [Self; 15] = [
        Self::Pelvis,
        Self::Neck,
        Self::Head,
        Self::LeftShoulder,
        Self::LeftElbow,
        Self::LeftWrist,
        Self::RightShoulder,
        Self::RightElbow,
        Self::RightWrist,
        Self::LeftHip,
        Self::LeftKnee,
        Self::LeftAnkle,
        Self::RightHip,
        Self::RightKnee,
        Self::RightAnkle,
    ];

    /// Its name in `skeletons` messages.
    pub fn name(self) -> &'static str {
        match self {
            Self::Pelvis => "pelvis",
            Self::Neck => "neck",
            Self::Head => "head",
            Self::LeftShoulder => "left_shoulder",
            Self::LeftElbow => "left_elbow",
            Self::LeftWrist => "left_wrist",
            Self::RightShoulder => "right_shoulder",
            Self::RightElbow => "right_elbow",
            Self::RightWrist => "right_wrist",
            Self::LeftHip => "left_hip",
            Self::LeftKnee => "left_knee",
            Self::LeftAnkle => "left_ankle",
            Self::RightHip => "right_hip",
            Self::RightKnee => "right_knee",
            Self::RightAnkle => "right_ankle",
        }
    }

    /// The joint of that name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|j| j.name() == name)
    }
}

/// A limb of the canonical set: a capsule from one joint to another.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimbSpec {
    /// Its name in `clearance` and `skeletons`.
    pub name: &'static str,
    /// One end.
    pub from: Joint,
    /// The other end.
    pub to: Joint,
    /// Its radius (m), before the tracker's uncertainty is added: a large adult's, so that the
    /// capsule holds the limb.
    pub radius_m: f64,
}

const fn limb(name: &'static str, from: Joint, to: Joint, radius_m: f64) -> LimbSpec {
    LimbSpec {
        name,
        from,
        to,
        radius_m,
    }
}

/// The canonical limbs.
pub const LIMBS: [LimbSpec; 14] = [
    limb("torso", Joint::Pelvis, Joint::Neck, 0.18),
    limb("head", Joint::Neck, Joint::Head, 0.13),
    limb("shoulders", Joint::LeftShoulder, Joint::RightShoulder, 0.08),
    limb("hips", Joint::LeftHip, Joint::RightHip, 0.10),
    limb(
        "left_upper_arm",
        Joint::LeftShoulder,
        Joint::LeftElbow,
        0.06,
    ),
    limb("left_forearm", Joint::LeftElbow, Joint::LeftWrist, 0.05),
    limb(
        "right_upper_arm",
        Joint::RightShoulder,
        Joint::RightElbow,
        0.06,
    ),
    limb("right_forearm", Joint::RightElbow, Joint::RightWrist, 0.05),
    limb("left_thigh", Joint::LeftHip, Joint::LeftKnee, 0.09),
    limb("left_shin", Joint::LeftKnee, Joint::LeftAnkle, 0.07),
    limb("right_thigh", Joint::RightHip, Joint::RightKnee, 0.09),
    limb("right_shin", Joint::RightKnee, Joint::RightAnkle, 0.07),
    limb("left_hand", Joint::LeftWrist, Joint::LeftWrist, 0.10),
    limb("right_hand", Joint::RightWrist, Joint::RightWrist, 0.10),
];

/// Where a tracker saw one person's joints (world frame, m); `None`: not seen.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Skeleton {
    /// Indexed as [`Joint::ALL`].
    pub joints: [Option<Point3<f64>>; 15],
}

impl Skeleton {
    /// Where `joint` is, if seen.
    pub fn joint(&self, joint: Joint) -> Option<Point3<f64>> {
        self.joints[joint as usize]
    }

    /// Sets where `joint` is.
    pub fn set(&mut self, joint: Joint, at: Point3<f64>) {
        self.joints[joint as usize] = Some(at);
    }

    /// The canonical limbs whose joints are both seen, each swollen by `uncertainty_m`.
    pub fn limbs(&self, uncertainty_m: f64) -> Vec<Limb> {
        LIMBS
            .iter()
            .filter_map(|spec| {
                Some(Limb {
                    name: spec.name.to_owned(),
                    capsule: Capsule {
                        axis: Segment {
                            start: self.joint(spec.from)?,
                            end: self.joint(spec.to)?,
                        },
                        radius: spec.radius_m + uncertainty_m,
                    },
                })
            })
            .collect()
    }
}

/// One limb of a person.
#[derive(Debug, Clone, PartialEq)]
pub struct Limb {
    /// Its name.
    pub name: String,
    /// Its capsule (world frame).
    pub capsule: Capsule,
}

/// A person the cables must keep clear of.
#[derive(Debug, Clone, PartialEq)]
pub struct Person {
    /// The tracker's id of the person.
    pub id: String,
    /// The limbs it sees.
    pub limbs: Vec<Limb>,
}

/// The distance of one cable to one limb.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanPair {
    /// The cable (0-based).
    pub cable: usize,
    /// The person, an index into the tick's people.
    pub person: usize,
    /// The limb, an index into that person's limbs.
    pub limb: usize,
    /// Closest points: `s` on the cable from its carriage, `t` on the limb's axis; the
    /// distance is to the limb's surface (negative inside it).
    pub closest: ClosestPoints,
}

impl HumanPair {
    /// A cable–limb pair as a monitor reports it: its distance (to the limb's surface) and
    /// closest points (m, world frame; on the limb: on its axis), with the parameter of the
    /// cable's point along the cable of `geometry`.
    pub fn reported(
        geometry: &CableGeometry,
        (cable, person, limb): (usize, usize, usize),
        distance: f64,
        on_cable: Point3<f64>,
        on_limb: Point3<f64>,
    ) -> Self {
        Self {
            cable,
            person,
            limb,
            closest: ClosestPoints {
                distance,
                s: geometry.parameter_of(cable, &on_cable),
                t: 0.0,
                on_first: on_cable,
                on_second: on_limb,
            },
        }
    }
}

/// Fills `out` with the distance of every cable of `geometry` to every limb of `people`, cable
/// by cable, then person by person, then limb by limb.
pub fn cable_limb_pairs(geometry: &CableGeometry, people: &[Person], out: &mut Vec<HumanPair>) {
    out.clear();
    for cable in 0..geometry.cable_count() {
        let segment = geometry.segment(cable);
        for (p, person) in people.iter().enumerate() {
            for (l, limb) in person.limbs.iter().enumerate() {
                out.push(HumanPair {
                    cable,
                    person: p,
                    limb: l,
                    closest: segment_capsule(&segment, &limb.capsule),
                });
            }
        }
    }
}

/// The closest of `pairs`.
pub fn closest(pairs: &[HumanPair]) -> Option<&HumanPair> {
    pairs
        .iter()
        .min_by(|a, b| a.closest.distance.total_cmp(&b.closest.distance))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Pose;
    use crate::test_robots::thesis;

    #[test]
    fn joint_names_round_trip_and_limbs_need_both_joints() {
        for joint in Joint::ALL {
            assert_eq!(Joint::from_name(joint.name()), Some(joint));
        }
        assert_eq!(Joint::from_name("left_pinky"), None);
        let mut skeleton = Skeleton::default();
        skeleton.set(Joint::RightElbow, Point3::new(0.0, 0.0, 1.0));
        assert!(skeleton.limbs(0.0).is_empty(), "an elbow alone is no limb");
        skeleton.set(Joint::RightWrist, Point3::new(0.3, 0.0, 1.0));
        let names: Vec<_> = skeleton.limbs(0.02).into_iter().map(|l| l.name).collect();
        assert_eq!(names, ["right_forearm", "right_hand"]);
        assert_eq!(skeleton.limbs(0.02)[0].capsule.radius, 0.05 + 0.02);
    }

    /// A forearm held level under cable 8, 0.3 m below its point above (6.25, 0.67): cable 8
    /// runs from its carriage (7, 0, 0.5) to the anchor (3.25, 3.35, 4.25) at the start pose,
    /// so it passes there at parameter 0.2, height 1.25 m.
    #[test]
    fn a_forearm_under_cable_8_is_measured_to_its_surface() {
        let robot = thesis();
        let pose = Pose::from_xyz_rpy([3.0, 3.5, 4.0], [0.0; 3]);
        let geometry = CableGeometry::compute(&robot, &pose, &robot.home_heights());
        let on_cable = Point3::new(7.0 - 0.2 * 3.75, 0.2 * 3.35, 0.5 + 0.2 * 3.75);
        // Level, across the cable's horizontal direction, centred below that point.
        let across = nalgebra::Vector3::new(3.35, 3.75, 0.0).normalize() * 0.2;
        let below = on_cable - nalgebra::Vector3::new(0.0, 0.0, 0.3);
        let mut skeleton = Skeleton::default();
        skeleton.set(Joint::RightElbow, below - across);
        skeleton.set(Joint::RightWrist, below + across);
        let person = Person {
            id: "1".into(),
            limbs: skeleton.limbs(0.0),
        };
        let mut pairs = Vec::new();
        cable_limb_pairs(&geometry, std::slice::from_ref(&person), &mut pairs);
        assert_eq!(pairs.len(), 8 * 2);
        let forearm = pairs
            .iter()
            .find(|p| p.cable == 7 && person.limbs[p.limb].name == "right_forearm")
            .unwrap();
        // The cable rises 3.75 m over a horizontal run of √(3.75² + 3.35²) = 5.0285 m: the
        // perpendicular from the forearm's midpoint to it is 0.3·cos(atan(3.75/5.0285)).
        let slope = (3.75f64).atan2((3.75f64 * 3.75 + 3.35 * 3.35).sqrt());
        let expected = 0.3 * slope.cos() - 0.05;
        assert!(
            (forearm.closest.distance - expected).abs() < 1e-12,
            "{} vs {expected}",
            forearm.closest.distance
        );
        assert_eq!(
            closest(&pairs).unwrap().closest.distance,
            forearm.closest.distance
        );
    }
}
