//! Tension allocation acceptance: the fast null-space method against clarabel on 100 000 random
//! configurations, and, on every 50th of them, the margin against an independent LP (scipy
//! HiGHS; `tests/scripts/make_tension_margin_fixture.py` draws the same configurations from the
//! same generator).

use cdpm_core::tension::{Allocation, Method, Objective, TensionAllocator};
use cdpm_core::{CableGeometry, Pose, Robot};
use nalgebra::DVector;
use rayon::prelude::*;
use serde_json::Value;

fn repo(path: &str) -> String {
    format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"))
}

fn thesis() -> Robot {
    Robot::load(repo("params/robots/thesis_8cable.yaml")).unwrap()
}

/// SplitMix64 (Steele, Lea, Flood 2014): tiny and exactly reproducible in the Python fixture
/// script, so that its HiGHS subsample is a true subsample of this test's configurations.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 * 2f64.powi(-53))
    }
}

const POSES: usize = 100_000;
const CHUNK: usize = 1_000;
const FIXTURE_EVERY: usize = 50;

/// A pose uniform in the robot's workspace box (orientation within ±0.2 rad per angle) and
/// carriage heights keeping the crossed layout: the upper carriage of each rail in the upper
/// half of its limits, the lower one in the lower half, resampled until the minimum gap holds.
fn random_configuration(robot: &Robot, rng: &mut SplitMix64) -> ([f64; 3], [f64; 3], Vec<f64>) {
    let b = &robot.workspace_box;
    let position = [0, 1, 2].map(|k| rng.uniform(b.min[k], b.max[k]));
    let rpy = [0; 3].map(|_| rng.uniform(-0.2, 0.2));
    let mut heights = robot.home_heights();
    for rail in &robot.rails {
        let (lower, upper) = (rail.cables[0], rail.cables[1]);
        let limits = robot.cables[upper].z_limits;
        loop {
            let high = rng.uniform(limits.mid(), limits.max);
            let low = rng.uniform(limits.min, limits.mid());
            if high - low >= robot.actuators.carriage_min_gap {
                heights[upper] = high;
                heights[lower] = low;
                break;
            }
        }
    }
    (position, rpy, heights)
}

/// Configuration `index` of the property test: chunk `index / CHUNK` has its own stream.
fn configurations_of_chunk(
    robot: &Robot,
    chunk: usize,
) -> impl Iterator<Item = ([f64; 3], [f64; 3], Vec<f64>)> {
    let mut rng = SplitMix64(chunk as u64);
    (0..CHUNK).map(move |_| random_configuration(robot, &mut rng))
}

fn residual(robot: &Robot, geometry: &CableGeometry, a: &Allocation) -> f64 {
    (&geometry.structure * DVector::from_column_slice(&a.tensions) + robot.applied_wrench()).amax()
}

struct Comparison {
    infeasible: usize,
    feasible_compared: usize,
    worst_tension_relative: f64,
    worst_margin: f64,
}

#[test]
fn fast_method_agrees_with_clarabel_on_100000_random_configurations() {
    let robot = thesis();
    let total = (0..POSES / CHUNK)
        .into_par_iter()
        .map(|chunk| {
            let mut allocator = TensionAllocator::new(&robot, Objective::MinimumNorm);
            let mut geometry = CableGeometry::new(&robot);
            let mut c = Comparison {
                infeasible: 0,
                feasible_compared: 0,
                worst_tension_relative: 0.0,
                worst_margin: 0.0,
            };
            for (position, rpy, heights) in configurations_of_chunk(&robot, chunk) {
                let pose = Pose::from_xyz_rpy(position, rpy);
                geometry.update(&robot, &pose, &heights);
                let fast = allocator.solve(&geometry.structure, Method::Fast).clone();
                let qp = allocator.solve(&geometry.structure, Method::Qp).clone();
                let lp = allocator.solve(&geometry.structure, Method::Lp).clone();
                assert_eq!(fast.method, Method::Fast);
                assert!(fast.tensions.iter().all(|t| t.is_finite()) && fast.margin.is_finite());
                // Fast answers always balance the wrench, feasible or not.
                assert!(
                    residual(&robot, &geometry, &fast) < 1e-8,
                    "{pose:?} {heights:?}"
                );
                let margin_gap = (fast.margin - lp.margin).abs();
                assert!(
                    margin_gap < 1e-6,
                    "margin {} vs LP {}",
                    fast.margin,
                    lp.margin
                );
                c.worst_margin = c.worst_margin.max(margin_gap);
                if lp.margin.abs() > 1e-6 {
                    assert_eq!(fast.feasible, lp.feasible, "{pose:?} {heights:?}");
                    assert_eq!(fast.feasible, qp.feasible, "{pose:?} {heights:?}");
                }
                if !lp.feasible {
                    c.infeasible += 1;
                } else if lp.margin > 1e-6 {
                    let scale = qp.tensions.iter().fold(0.0_f64, |m, t| m.max(t.abs()));
                    let gap = fast
                        .tensions
                        .iter()
                        .zip(&qp.tensions)
                        .fold(0.0_f64, |m, (f, q)| m.max((f - q).abs()));
                    assert!(
                        gap <= 1e-6 * scale,
                        "fast {:?} vs QP {:?}",
                        fast.tensions,
                        qp.tensions
                    );
                    c.worst_tension_relative = c.worst_tension_relative.max(gap / scale);
                    c.feasible_compared += 1;
                    // Inside the limits and balanced.
                    assert!(
                        fast.tensions
                            .iter()
                            .all(|&t| (20.0 - 1e-9..=120.0 + 1e-9).contains(&t))
                    );
                }
            }
            c
        })
        .reduce(
            || Comparison {
                infeasible: 0,
                feasible_compared: 0,
                worst_tension_relative: 0.0,
                worst_margin: 0.0,
            },
            |a, b| Comparison {
                infeasible: a.infeasible + b.infeasible,
                feasible_compared: a.feasible_compared + b.feasible_compared,
                worst_tension_relative: a.worst_tension_relative.max(b.worst_tension_relative),
                worst_margin: a.worst_margin.max(b.worst_margin),
            },
        );
    eprintln!(
        "{POSES} poses: {} infeasible, {} feasible compared; worst tension gap {:e} (relative), worst margin gap {:e} N",
        total.infeasible, total.feasible_compared, total.worst_tension_relative, total.worst_margin
    );
    assert!(total.infeasible * 5 >= POSES, "at least 20 % infeasible");
    assert!(
        total.feasible_compared >= 1_000,
        "enough feasible poses to compare"
    );
}

#[test]
fn margin_matches_scipy_highs_on_every_50th_configuration() {
    let robot = thesis();
    let text = std::fs::read_to_string(repo("tests/fixtures/tension_margin_highs.json")).unwrap();
    let fixture: Value = serde_json::from_str(&text).unwrap();
    let samples = fixture["samples"].as_array().unwrap();
    assert_eq!(samples.len(), POSES / FIXTURE_EVERY);
    let floats = |v: &Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let mut allocator = TensionAllocator::new(&robot, Objective::MinimumNorm);
    let mut geometry = CableGeometry::new(&robot);
    let (mut feasible, mut worst) = (0, 0.0_f64);
    let mut samples = samples.iter();
    for chunk in 0..POSES / CHUNK {
        for (k, (position, rpy, heights)) in configurations_of_chunk(&robot, chunk).enumerate() {
            let index = chunk * CHUNK + k;
            if !index.is_multiple_of(FIXTURE_EVERY) {
                continue;
            }
            let s = samples.next().unwrap();
            // The fixture's configuration is this test's, bit for bit.
            assert_eq!(s["index"].as_u64().unwrap() as usize, index);
            assert_eq!(floats(&s["position"]), position);
            assert_eq!(floats(&s["rpy"]), rpy);
            assert_eq!(floats(&s["heights"]), heights);
            let reference = s["margin_n"].as_f64().unwrap();
            geometry.update(&robot, &Pose::from_xyz_rpy(position, rpy), &heights);
            for method in [Method::Fast, Method::Lp] {
                let a = allocator.solve(&geometry.structure, method);
                if reference.abs() > 1e-6 {
                    assert_eq!(a.feasible, reference > 0.0, "{method:?} at {index}");
                }
                assert!(
                    (a.margin - reference).abs() < 1e-6,
                    "{method:?} at {index}: {} vs HiGHS {reference}",
                    a.margin
                );
                worst = worst.max((a.margin - reference).abs());
            }
            feasible += usize::from(reference >= 0.0);
        }
    }
    eprintln!(
        "HiGHS subsample: {feasible} feasible of {}; worst margin gap {worst:e} N",
        POSES / FIXTURE_EVERY
    );
    assert!(feasible > 0 && feasible < POSES / FIXTURE_EVERY);
}
