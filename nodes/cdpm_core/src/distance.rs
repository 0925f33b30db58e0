//! Shortest distances between cables and between a cable and a limb (thesis 4.2, eq. 4-1…4-4).
//!
//! Cables are straight segments from carriage to anchor. The thesis solves the two
//! perpendicularity conditions (eq. 4-2/4-3) for the closest points of the two *lines*; here the
//! parameters are clamped to the segments, because a crossing on a cable's virtual extension is
//! no collision (thesis 4.2). Parallel and zero-length segments are handled explicitly.

use nalgebra::{Point3, Vector3};

use crate::{CableGeometry, Pose, Robot};

/// Segments whose directions make an angle θ with sin²θ below this (θ ≈ 1e-6 rad) are treated
/// as parallel.
const PARALLEL_SIN_SQUARED: f64 = 1e-12;

/// A straight segment, world frame (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// First end (for a cable: its carriage).
    pub start: Point3<f64>,
    /// Second end (for a cable: its platform anchor).
    pub end: Point3<f64>,
}

/// A limb: a segment swollen by a radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    /// Bone axis, joint to joint (m).
    pub axis: Segment,
    /// Limb radius (m).
    pub radius: f64,
}

/// A segment as `start + [0, 1]·direction`, with its squared length.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct SegmentParts {
    pub(crate) start: Point3<f64>,
    pub(crate) direction: Vector3<f64>,
    pub(crate) length_squared: f64,
}

/// Closest points of two segments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestPoints {
    /// Distance between the two points (m). For a capsule: surface distance, negative when the
    /// segment enters the capsule.
    pub distance: f64,
    /// Parameter in [0, 1] of the closest point on the first segment (0 = start).
    pub s: f64,
    /// Parameter in [0, 1] of the closest point on the second segment.
    pub t: f64,
    /// Closest point on the first segment.
    pub on_first: Point3<f64>,
    /// Closest point on the second segment (for a capsule: on its axis).
    pub on_second: Point3<f64>,
}

/// Shortest distance between two segments and the points that realise it.
///
/// With `d1 = Q1 − P1`, `d2 = Q2 − P2`, `r = P1 − P2`, the closest points `P1 + s·d1` and
/// `P2 + t·d2` of the lines satisfy eq. 4-3, whose solution is eq. 4-4 with `a = d1·d1`,
/// `b = d1·d2`, `c = d1·r`, `e = d2·d2`, `f = d2·r`, `den = ae − b²`. For segments, `s` is
/// clamped to [0, 1], `t` follows as the projection of the point on the first segment onto the
/// second, and if `t` had to be clamped, `s` is recomputed against that end point. For
/// (nearly) parallel segments the best of the four end-point-to-segment candidates is taken.
pub fn segment_segment(first: &Segment, second: &Segment) -> ClosestPoints {
    let d1 = first.end - first.start;
    let d2 = second.end - second.start;
    closest_points(
        &first.start,
        &d1,
        d1.norm_squared(),
        &second.start,
        &d2,
        d2.norm_squared(),
    )
}

/// The work of [`segment_segment`] for segments `start + [0, 1]·d` with `‖d‖²` given.
fn closest_points(
    start1: &Point3<f64>,
    d1: &Vector3<f64>,
    a: f64,
    start2: &Point3<f64>,
    d2: &Vector3<f64>,
    e: f64,
) -> ClosestPoints {
    let r = start1 - start2;
    let f = d2.dot(&r);
    // A segment whose squared length is below this is a point: relative to the longer one so
    // that the test is unit-free (both zero: both points).
    let tiny = a.max(e) * (f64::EPSILON * f64::EPSILON);

    let (s, t) = if a <= tiny && e <= tiny {
        (0.0, 0.0)
    } else if a <= tiny {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= tiny {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(d2);
            // den = ae − b² = ‖d1 × d2‖², computed as the cross product to avoid cancellation.
            let den = d1.cross(d2).norm_squared();
            if den > a * e * PARALLEL_SIN_SQUARED {
                let mut s = ((b * f - c * e) / den).clamp(0.0, 1.0);
                let mut t = (b * s + f) / e;
                if t < 0.0 {
                    t = 0.0;
                    s = (-c / a).clamp(0.0, 1.0);
                } else if t > 1.0 {
                    t = 1.0;
                    s = ((b - c) / a).clamp(0.0, 1.0);
                }
                (s, t)
            } else {
                // (Nearly) parallel: the interior solution is ill-conditioned, and the distance
                // is (nearly) constant along the overlap, so the minimum is on the boundary of
                // [0, 1]²: one segment's end point against the other segment.
                let gap = |s: f64, t: f64| (r + d1 * s - d2 * t).norm_squared();
                [
                    (0.0, (f / e).clamp(0.0, 1.0)),
                    (1.0, ((b + f) / e).clamp(0.0, 1.0)),
                    ((-c / a).clamp(0.0, 1.0), 0.0),
                    (((b - c) / a).clamp(0.0, 1.0), 1.0),
                ]
                .into_iter()
                .min_by(|x, y| gap(x.0, x.1).total_cmp(&gap(y.0, y.1)))
                .expect("four candidates")
            }
        }
    };
    let on_first = start1 + d1 * s;
    let on_second = start2 + d2 * t;
    ClosestPoints {
        distance: (on_first - on_second).norm(),
        s,
        t,
        on_first,
        on_second,
    }
}

/// Distance from a segment (a cable) to the surface of a capsule (a limb).
pub fn segment_capsule(cable: &Segment, limb: &Capsule) -> ClosestPoints {
    let mut closest = segment_segment(cable, &limb.axis);
    closest.distance -= limb.radius;
    closest
}

/// Distance between cables `i < j`, with 0-based indices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairDistance {
    /// Lower cable index (0-based).
    pub i: usize,
    /// Higher cable index (0-based).
    pub j: usize,
    /// Closest points; `s` is on cable i, `t` on cable j, both measured from the carriage.
    pub closest: ClosestPoints,
}

impl PairDistance {
    /// The pair of cables `i < j` as a monitor reports it, by its distance and closest points
    /// (m, world frame), with the segment parameters of those points on the cables of
    /// `geometry` (their projections, clamped to the segments).
    pub fn reported(
        geometry: &CableGeometry,
        (i, j): (usize, usize),
        distance: f64,
        on_first: Point3<f64>,
        on_second: Point3<f64>,
    ) -> Self {
        Self {
            i,
            j,
            closest: ClosestPoints {
                distance,
                s: geometry.parameter_of(i, &on_first),
                t: geometry.parameter_of(j, &on_second),
                on_first,
                on_second,
            },
        }
    }
}

/// Fills `out` with the distance of every cable pair `i < j`, in the order (0,1), (0,2), …,
/// (n−2, n−1). `out` keeps its capacity between calls, so after the first call nothing is
/// allocated.
pub fn all_cable_pairs(geometry: &CableGeometry, out: &mut Vec<PairDistance>) {
    out.clear();
    let segments = &geometry.segments;
    for (i, first) in segments.iter().enumerate() {
        for (j, second) in segments.iter().enumerate().skip(i + 1) {
            out.push(PairDistance {
                i,
                j,
                closest: closest_points(
                    &first.start,
                    &first.direction,
                    first.length_squared,
                    &second.start,
                    &second.direction,
                    second.length_squared,
                ),
            });
        }
    }
}

/// Every cable pair of a robot at a pose: the collision monitor's measurement of one tick. The
/// geometry and the list are kept from tick to tick, so a measurement allocates nothing.
#[derive(Debug, Clone)]
pub struct CablePairs {
    geometry: CableGeometry,
    pairs: Vec<PairDistance>,
}

impl CablePairs {
    /// For `robot`.
    pub fn new(robot: &Robot) -> Self {
        let n = robot.cable_count();
        Self {
            geometry: CableGeometry::new(robot),
            pairs: Vec::with_capacity(n * n.saturating_sub(1) / 2),
        }
    }

    /// All cable pairs at `pose` with carriages at `heights`, as [`all_cable_pairs`] orders them.
    pub fn at(&mut self, robot: &Robot, pose: &Pose, heights: &[f64]) -> &[PairDistance] {
        self.geometry.update(robot, pose, heights);
        all_cable_pairs(&self.geometry, &mut self.pairs);
        &self.pairs
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn seg(a: [f64; 3], b: [f64; 3]) -> Segment {
        Segment {
            start: Point3::from(a),
            end: Point3::from(b),
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn a_reported_pair_has_the_segment_parameters_of_its_points() {
        let robot = crate::test_robots::thesis();
        let pose = crate::Pose::from_xyz_rpy([3.2, 3.4, 4.1], [0.0, 0.1, 0.0]);
        let mut monitor = CablePairs::new(&robot);
        let geometry = CableGeometry::compute(&robot, &pose, &robot.home_heights());
        for pair in monitor.at(&robot, &pose, &robot.home_heights()) {
            let c = pair.closest;
            let reported = PairDistance::reported(
                &geometry,
                (pair.i, pair.j),
                c.distance,
                c.on_first,
                c.on_second,
            );
            assert_eq!((reported.i, reported.j), (pair.i, pair.j));
            assert!((reported.closest.s - c.s).abs() < 1e-9, "{pair:?}");
            assert!((reported.closest.t - c.t).abs() < 1e-9, "{pair:?}");
        }
    }

    #[test]
    fn crossing_segments_at_right_angles() {
        // x axis at z = 0 and a y-parallel segment at z = 1 through x = 0.3.
        let c = segment_segment(
            &seg([0., 0., 0.], [1., 0., 0.]),
            &seg([0.3, -1., 1.], [0.3, 1., 1.]),
        );
        assert!(close(c.distance, 1.0));
        assert!(close(c.s, 0.3) && close(c.t, 0.5));
        assert!((c.on_first - Point3::new(0.3, 0., 0.)).norm() < 1e-12);
        assert!((c.on_second - Point3::new(0.3, 0., 1.)).norm() < 1e-12);
    }

    #[test]
    fn intersecting_segments_touch() {
        let c = segment_segment(
            &seg([0., 0., 0.], [2., 2., 2.]),
            &seg([2., 0., 0.], [0., 2., 2.]),
        );
        assert!(c.distance < 1e-12);
        assert!((c.on_first - Point3::new(1., 1., 1.)).norm() < 1e-12);
    }

    #[test]
    fn crossing_on_the_virtual_extension_does_not_count() {
        // The lines meet at x = 2, beyond the end of the first segment (x ∈ [0, 1]).
        let c = segment_segment(
            &seg([0., 0., 0.], [1., 0., 0.]),
            &seg([2., -1., 0.], [2., 1., 0.]),
        );
        assert!(close(c.distance, 1.0));
        assert!(close(c.s, 1.0) && close(c.t, 0.5));
    }

    #[test]
    fn end_to_end_touching() {
        let c = segment_segment(
            &seg([0., 0., 0.], [1., 0., 0.]),
            &seg([1., 0., 0.], [1., 5., 3.]),
        );
        assert!(c.distance < 1e-15);
        assert!(close(c.s, 1.0) && close(c.t, 0.0));
    }

    #[test]
    fn parallel_overlapping_and_disjoint() {
        // Overlapping in x ∈ [0.5, 1], 0.2 apart.
        let c = segment_segment(
            &seg([0., 0., 0.], [1., 0., 0.]),
            &seg([0.5, 0.2, 0.], [3., 0.2, 0.]),
        );
        assert!(close(c.distance, 0.2));
        // Collinear, gap of 1 between the ends.
        let c = segment_segment(
            &seg([0., 0., 0.], [1., 0., 0.]),
            &seg([2., 0., 0.], [4., 0., 0.]),
        );
        assert!(close(c.distance, 1.0));
        assert!(close(c.s, 1.0) && close(c.t, 0.0));
        // Anti-parallel, offset diagonally: ends (1,0,0) and (2,1,0) are closest.
        let c = segment_segment(
            &seg([0., 0., 0.], [1., 0., 0.]),
            &seg([3., 1., 0.], [2., 1., 0.]),
        );
        assert!(close(c.distance, 2f64.sqrt()));
    }

    #[test]
    fn degenerate_segments_are_points() {
        let point = seg([1., 1., 1.], [1., 1., 1.]);
        let line = seg([0., 0., 0.], [2., 0., 0.]);
        assert!(close(segment_segment(&point, &line).distance, 2f64.sqrt()));
        assert!(close(segment_segment(&line, &point).distance, 2f64.sqrt()));
        let other = seg([1., 1., 4.], [1., 1., 4.]);
        assert!(close(segment_segment(&point, &other).distance, 3.0));
    }

    #[test]
    fn capsule_distance_is_to_the_surface() {
        let limb = Capsule {
            axis: seg([0., 0., 0.], [0., 0., 1.]),
            radius: 0.1,
        };
        let c = segment_capsule(&seg([0.5, -1., 0.5], [0.5, 1., 0.5]), &limb);
        assert!(close(c.distance, 0.4));
        let c = segment_capsule(&seg([0.05, -1., 0.5], [0.05, 1., 0.5]), &limb);
        assert!(close(c.distance, -0.05));
    }

    /// Brute force: the distance over an (m+1)×(m+1) grid of segment parameters.
    fn sampled(first: &Segment, second: &Segment, m: usize) -> f64 {
        let mut best = f64::INFINITY;
        for a in 0..=m {
            let p = first.start + (first.end - first.start) * (a as f64 / m as f64);
            for b in 0..=m {
                let q = second.start + (second.end - second.start) * (b as f64 / m as f64);
                best = best.min((p - q).norm());
            }
        }
        best
    }

    fn point() -> impl Strategy<Value = [f64; 3]> {
        prop::array::uniform3(-2.0..2.0f64)
    }

    /// Fixed seed: the same cases on every run, so CI is reproducible; cases that once failed
    /// are also replayed from `proptest-regressions/`.
    fn config() -> ProptestConfig {
        ProptestConfig {
            cases: 2000,
            rng_seed: proptest::test_runner::RngSeed::Fixed(0x00cd_9d31),
            ..ProptestConfig::default()
        }
    }

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn agrees_with_brute_force_sampling(a in point(), b in point(), c in point(), d in point()) {
            let (first, second) = (seg(a, b), seg(c, d));
            let m = 400;
            let exact = segment_segment(&first, &second);
            let brute = sampled(&first, &second, m);
            // The grid can only overestimate, by at most half a grid step on each segment.
            let slack = 0.5 * ((seg_length(&first) + seg_length(&second)) / m as f64);
            prop_assert!(exact.distance <= brute + 1e-12);
            prop_assert!(brute - exact.distance <= slack + 1e-12);
            // The reported points lie on their segments and realise the distance.
            prop_assert!((0.0..=1.0).contains(&exact.s) && (0.0..=1.0).contains(&exact.t));
            prop_assert!(((exact.on_first - exact.on_second).norm() - exact.distance).abs() < 1e-12);
            // Symmetric.
            let swapped = segment_segment(&second, &first);
            prop_assert!((swapped.distance - exact.distance).abs() < 1e-12);
        }

        #[test]
        fn near_parallel_segments_agree_with_brute_force(a in point(), b in point(), off in point(), eps in -1e-9..1e-9f64) {
            let first = seg(a, b);
            let second = seg(
                [a[0] + off[0], a[1] + off[1], a[2] + off[2]],
                [b[0] + off[0] + eps, b[1] + off[1], b[2] + off[2] - eps],
            );
            let m = 400;
            let exact = segment_segment(&first, &second).distance;
            let brute = sampled(&first, &second, m);
            let slack = 0.5 * ((seg_length(&first) + seg_length(&second)) / m as f64);
            prop_assert!(exact <= brute + 1e-9);
            prop_assert!(brute - exact <= slack + 1e-9);
        }
    }

    fn seg_length(s: &Segment) -> f64 {
        (s.end - s.start).norm()
    }
}
