//! One tick of the markers: the tick's pose, carriages, tensions and clearances in, the
//! `MarkerArray` out, no DDS.

use cdpm_core::robot::Interval;
use cdpm_core::{CableGeometry, Robot};
use cdpm_description::urdf::{CARRIAGE_SIZE_M, RAIL_WIDTH_M};
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{CableTensions, Clearance, HumanSkeletonArray};
use cdpm_msgs::geometry_msgs::{Point, PoseStamped, Vector3};
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs::{ColorRGBA, Header};
use cdpm_msgs::visualization_msgs::{Marker, MarkerArray};
use nalgebra::{Isometry3, Point3, UnitQuaternion};

/// How long a skeleton sample is drawn after its stamp, s: a tracker gone quiet leaves no
/// person standing in the view.
const PEOPLE_SHOWN_S: f64 = 1.0;
/// Line widths, m; rails and carriages as the URDF draws them.
const CABLE_WIDTH_M: f64 = 0.015;
const CLOSEST_WIDTH_M: f64 = 0.02;

const GREY: ColorRGBA = colour(0.6, 0.6, 0.6, 1.0);
const BLUE: ColorRGBA = colour(0.1, 0.4, 0.8, 1.0);
const RED: ColorRGBA = colour(1.0, 0.0, 0.0, 1.0);
const ORANGE: ColorRGBA = colour(0.9, 0.6, 0.1, 0.8);
const SKIN: ColorRGBA = colour(1.0, 0.7, 0.0, 0.6);
/// A cable whose tension is mid-range, and one at a limit.
const COOL: ColorRGBA = colour(0.1, 0.6, 1.0, 1.0);
const WARM: ColorRGBA = colour(1.0, 0.25, 0.0, 1.0);

const fn colour(r: f32, g: f32, b: f32, a: f32) -> ColorRGBA {
    ColorRGBA { r, g, b, a }
}

/// The markers' state: the robot, its cables' geometry, and the newest skeletons.
#[derive(Debug)]
pub struct MarkersTick {
    robot: Robot,
    geometry: CableGeometry,
    people: Option<HumanSkeletonArray>,
}

impl MarkersTick {
    /// For `robot`, nobody seen yet.
    pub fn new(robot: Robot) -> Self {
        Self {
            geometry: CableGeometry::new(&robot),
            robot,
            people: None,
        }
    }

    /// The newest `skeletons`.
    pub fn people(&mut self, message: HumanSkeletonArray) {
        self.people = Some(message);
    }

    /// The markers of tick `stamp`: the platform at `pose`, the carriages of `state`, each
    /// cable coloured by its tension in `tensions`, and the pairs of `clearance` below their
    /// threshold; or why they cannot be drawn.
    pub fn tick(
        &mut self,
        stamp: Time,
        pose: &PoseStamped,
        state: &JointState,
        tensions: &CableTensions,
        clearance: &Clearance,
    ) -> Result<MarkerArray, String> {
        let robot = &self.robot;
        let platform = crate::pose_from_msg(&pose.pose).map_err(|e| format!("pose_cmd: {e}"))?;
        let heights = crate::joints::measured(robot, state)?.heights;
        self.geometry.update(robot, &platform, &heights);
        let header = Header::new(stamp, robot.frame_id.clone());
        let marker = |ns: &str, id: i32, kind: i32| Marker {
            header: header.clone(),
            ns: ns.to_owned(),
            id,
            r#type: kind,
            action: Marker::ADD,
            ..Marker::default()
        };
        let point = |p: nalgebra::VectorView3<f64>| Point {
            x: p[0],
            y: p[1],
            z: p[2],
        };
        // Last tick's markers go: a pair no longer too close, a person who left.
        let mut markers = vec![Marker {
            action: Marker::DELETEALL,
            ..marker("", 0, Marker::CUBE)
        }];

        let mut rails = marker("rails", 0, Marker::LINE_LIST);
        rails.scale.x = RAIL_WIDTH_M;
        rails.color = GREY;
        for (index, rail) in robot.rails.iter().enumerate() {
            let span = robot.rail_span(index);
            for z in [span.min, span.max] {
                rails.points.push(Point {
                    x: rail.xy.x,
                    y: rail.xy.y,
                    z,
                });
            }
        }
        markers.push(rails);

        let mut carriages = marker("carriages", 0, Marker::CUBE_LIST);
        carriages.scale = size(CARRIAGE_SIZE_M);
        carriages.color = BLUE;
        carriages.points = self.geometry.carriages.column_iter().map(point).collect();
        markers.push(carriages);

        let mut cables = marker("cables", 0, Marker::LINE_LIST);
        cables.scale.x = CABLE_WIDTH_M;
        cables.color = COOL;
        for (index, cable) in robot.cables.iter().enumerate() {
            let tension = tensions
                .name
                .iter()
                .position(|n| *n == cable.name)
                .and_then(|k| tensions.tension.get(k).copied());
            let shade = tension_colour(tension, cable.tension_limits);
            cables
                .points
                .push(point(self.geometry.carriages.column(index)));
            cables
                .points
                .push(point(self.geometry.anchors.column(index)));
            cables.colors.extend([shade, shade]);
        }
        markers.push(cables);

        let mut closest = marker("closest", 0, Marker::LINE_LIST);
        closest.scale.x = CLOSEST_WIDTH_M;
        closest.color = RED;
        for pair in clearance.pairs.iter().filter(|p| p.distance < p.threshold) {
            closest.points.extend([pair.point_a, pair.point_b]);
        }
        if !closest.points.is_empty() {
            markers.push(closest);
        }

        let bounds = robot.platform_box();
        let mut body = marker("platform", 0, Marker::CUBE);
        let placed = Isometry3::from_parts(platform.position.into(), platform.orientation);
        body.pose.position = (placed * Point3::from(bounds.center())).into();
        body.pose.orientation = platform.orientation.into();
        body.scale = size((bounds.max - bounds.min).into());
        body.color = ORANGE;
        markers.push(body);

        let fresh = self.people.as_ref().filter(|people| {
            let age = stamp.to_nanos() - people.header.stamp.to_nanos();
            (age as f64 / 1e9).abs() <= PEOPLE_SHOWN_S
        });
        let mut id = 0;
        for person in fresh.iter().flat_map(|people| &people.people) {
            for limb in &person.limbs {
                let at = |name: &str| person.joints.iter().find(|j| j.name == name);
                let (Some(a), Some(b)) = (at(&limb.joint_a), at(&limb.joint_b)) else {
                    continue;
                };
                let (a, b) = (Point3::from(a.position), Point3::from(b.position));
                let axis = b - a;
                // A limb of no length (a hand) is a ball.
                let kind = if axis.norm() > 1e-9 {
                    Marker::CYLINDER
                } else {
                    Marker::SPHERE
                };
                let mut capsule = marker("people", id, kind);
                id += 1;
                let turn = UnitQuaternion::rotation_between(&nalgebra::Vector3::z(), &axis)
                    .unwrap_or_else(|| {
                        UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0)
                    });
                capsule.pose.position = nalgebra::center(&a, &b).into();
                capsule.pose.orientation = turn.into();
                let diameter = 2.0 * limb.radius;
                let long = if kind == Marker::SPHERE {
                    diameter
                } else {
                    axis.norm()
                };
                capsule.scale = size([diameter, diameter, long]);
                capsule.color = SKIN;
                markers.push(capsule);
            }
        }
        Ok(MarkerArray { markers })
    }
}

fn size(v: [f64; 3]) -> Vector3 {
    Vector3 {
        x: v[0],
        y: v[1],
        z: v[2],
    }
}

/// A cable's colour: cool at mid-range, warm near either limit of `limits`, grey when its
/// tension is not known.
fn tension_colour(tension: Option<f64>, limits: Interval) -> ColorRGBA {
    let Some(t) = tension.filter(|t| t.is_finite()) else {
        return GREY;
    };
    let half = (limits.max - limits.min) / 2.0;
    let share = ((t - limits.min).min(limits.max - t) / half).clamp(0.0, 1.0) as f32;
    let mix = |warm: f32, cool: f32| warm + share * (cool - warm);
    colour(
        mix(WARM.r, COOL.r),
        mix(WARM.g, COOL.g),
        mix(WARM.b, COOL.b),
        1.0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision_monitor::skeletons::native_person;
    use crate::test_files::{circular_operator, thesis};
    use cdpm_core::Pose;
    use cdpm_msgs::cdpm::ClearancePair;

    const STAMP: i64 = 3_000_000_000;

    /// The markers at a turned pose with carriages off home, cable 1 at its lower tension limit,
    /// cable 2 mid-range, cable 3 not allocated, one pair below its threshold, and the
    /// circular operator seen `people_age_s` before the tick.
    fn drawn(people_age_s: f64) -> (Robot, Pose, Vec<f64>, MarkerArray) {
        let robot = thesis();
        let pose = Pose::from_xyz_rpy([3.2, 3.4, 4.1], [0.05, -0.08, 0.3]);
        let heights: Vec<f64> = robot.home_heights().iter().map(|h| h + 0.2).collect();
        let stamp = Time::from_nanos(STAMP);
        let state = crate::joints::at_rest(&robot, Header::new(stamp, ""), &pose, &heights);
        let command = PoseStamped {
            header: Header::new(stamp, "world"),
            pose: crate::pose_to_msg(&pose),
        };
        let mut names: Vec<String> = robot.cables.iter().map(|c| c.name.clone()).collect();
        names.remove(2);
        let mut tension = vec![70.0; names.len()];
        tension[0] = 20.0;
        let tensions = CableTensions {
            name: names,
            tension,
            ..CableTensions::default()
        };
        let pair = |distance| ClearancePair {
            kind: ClearancePair::CABLE_CABLE,
            cable_a: "cable_1".into(),
            cable_b: "cable_2".into(),
            distance,
            threshold: 0.132,
            point_a: Point {
                x: 1.0,
                y: 2.0,
                z: 3.0,
            },
            point_b: Point {
                x: 1.1,
                y: 2.0,
                z: 3.0,
            },
            ..ClearancePair::default()
        };
        let clearance = Clearance {
            pairs: vec![pair(0.1), pair(0.2)],
            ..Clearance::default()
        };
        let mut tick = MarkersTick::new(robot.clone());
        let seen = Time::from_nanos(STAMP - (people_age_s * 1e9) as i64);
        tick.people(HumanSkeletonArray {
            header: Header::new(seen, "world"),
            people: vec![native_person("1", &circular_operator().skeleton_at(10.0))],
        });
        let markers = tick
            .tick(stamp, &command, &state, &tensions, &clearance)
            .unwrap();
        (robot, pose, heights, markers)
    }

    fn find<'a>(markers: &'a MarkerArray, ns: &str) -> Vec<&'a Marker> {
        markers.markers.iter().filter(|m| m.ns == ns).collect()
    }

    #[test]
    fn each_cable_runs_from_its_carriage_to_its_anchor_coloured_by_its_tension() {
        let (robot, pose, heights, markers) = drawn(0.0);
        assert_eq!(markers.markers[0].action, Marker::DELETEALL);
        let cables = find(&markers, "cables")[0];
        let placed = Isometry3::from_parts(pose.position.into(), pose.orientation);
        for (k, cable) in robot.cables.iter().enumerate() {
            let exit = Point3::new(cable.rail_xy.x, cable.rail_xy.y, heights[k]);
            let anchor = placed * Point3::from(cable.anchor);
            let (a, b) = (&cables.points[2 * k], &cables.points[2 * k + 1]);
            assert!(
                (Point3::new(a.x, a.y, a.z) - exit).norm() < 1e-12,
                "{}",
                cable.name
            );
            assert!(
                (Point3::new(b.x, b.y, b.z) - anchor).norm() < 1e-12,
                "{}",
                cable.name
            );
        }
        // At its lower limit: warm; mid-range (70 N of 20–120 N): cool; not allocated: grey.
        let near = |a: &ColorRGBA, b: ColorRGBA| {
            [a.r - b.r, a.g - b.g, a.b - b.b, a.a - b.a]
                .iter()
                .all(|d| d.abs() < 1e-6)
        };
        assert!(near(&cables.colors[0], WARM), "{:?}", cables.colors[0]);
        assert!(near(&cables.colors[2], COOL), "{:?}", cables.colors[2]);
        assert_eq!(cables.colors[4], GREY);
        let carriages = find(&markers, "carriages")[0];
        assert_eq!(carriages.points.len(), 8);
        assert_eq!(carriages.points[3].z, heights[3]);
        let platform = find(&markers, "platform")[0];
        let centre = placed * Point3::from(robot.platform_box().center());
        let at = &platform.pose.position;
        assert!((Point3::new(at.x, at.y, at.z) - centre).norm() < 1e-12);
        assert_eq!(platform.scale.z, 0.5);
    }

    #[test]
    fn only_pairs_below_their_threshold_and_fresh_people_are_drawn() {
        let (_, _, _, markers) = drawn(0.5);
        let closest = find(&markers, "closest");
        assert_eq!(closest.len(), 1);
        assert_eq!(
            closest[0].points.len(),
            2,
            "the one pair at 0.1 m of 0.132 m"
        );
        let limbs = find(&markers, "people");
        let skeleton = circular_operator().skeleton_at(10.0);
        let expected = skeleton.limbs(0.0);
        assert_eq!(limbs.len(), expected.len());
        for (drawn, limb) in limbs.iter().zip(&expected) {
            let axis = &limb.capsule.axis;
            let length = (axis.end - axis.start).norm();
            if length == 0.0 {
                assert_eq!(drawn.r#type, Marker::SPHERE, "{}", limb.name);
                assert_eq!(drawn.scale.z, drawn.scale.x, "{}", limb.name);
                continue;
            }
            assert_eq!(drawn.r#type, Marker::CYLINDER, "{}", limb.name);
            assert!((drawn.scale.z - length).abs() < 1e-12);
            assert!((drawn.scale.x - 2.0 * limb.capsule.radius).abs() < 1e-12);
            let middle = nalgebra::center(&axis.start, &axis.end);
            let at = &drawn.pose.position;
            assert!((Point3::new(at.x, at.y, at.z) - middle).norm() < 1e-12);
            // The cylinder's z axis lies along the limb.
            let q = &drawn.pose.orientation;
            let turn =
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z));
            let along = turn * nalgebra::Vector3::z();
            let direction = (axis.end - axis.start).normalize();
            assert!(
                (along - direction).norm() < 1e-9,
                "{}: {along:?} {direction:?}",
                limb.name
            );
        }
        let (_, _, _, stale) = drawn(1.5);
        assert!(
            find(&stale, "people").is_empty(),
            "a skeleton 1.5 s old is not drawn"
        );
    }
}
