//! Issue 18: on random short trajectories with second-order carriages, the predictive rule
//! leaves no tick below the threshold wherever a clearing plan exists. Which ones have a plan
//! is found by brute force over static carriage moves; the thresholds are drawn around each
//! trajectory's closest approach at home, so that many cases need a move.

use cdpm_core::carriages::RailModelKind;
use cdpm_core::distance::{all_cable_pairs, segment_segment};
use cdpm_core::predictive::PredictiveConfig;
use cdpm_core::simulate::{Policy, SimOptions, simulate_with};
use cdpm_core::tension::{Objective, TensionAllocator};
use cdpm_core::trajectory::{Sample, Trajectory};
use cdpm_core::{CableGeometry, Pose, Robot};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// Cases drawn; a fixed seed, so that a failure is reproduced by running the test again.
const CASES: usize = 30;
/// Fastest the platform moves in a case (m/s), well within what the winches allow (5 m/s).
const MAX_PLATFORM_SPEED: f64 = 0.5;
/// Grid of the brute-force search over carriage heights (m).
const GRID_M: f64 = 0.05;

fn robot() -> Robot {
    Robot::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../params/robots/thesis_8cable.yaml"
    ))
    .unwrap()
}

/// 2–5 s of smooth motion at 10 Hz: a centre inside the workspace plus a sine per axis, slowed
/// to [`MAX_PLATFORM_SPEED`].
fn random_trajectory(rng: &mut StdRng) -> Trajectory {
    let duration_s = rng.random_range(2.0..5.0);
    let centre = [
        rng.random_range(2.5..4.5),
        rng.random_range(2.5..4.5),
        rng.random_range(3.5..4.5),
    ];
    let omega: [f64; 3] = std::array::from_fn(|_| rng.random_range(0.3..1.5));
    let mut amplitude: [f64; 3] = [
        rng.random_range(0.0..0.8),
        rng.random_range(0.0..0.8),
        rng.random_range(0.0..0.3),
    ];
    let speed: f64 = (0..3)
        .map(|a| (amplitude[a] * omega[a]).powi(2))
        .sum::<f64>()
        .sqrt();
    if speed > MAX_PLATFORM_SPEED {
        amplitude
            .iter_mut()
            .for_each(|a| *a *= MAX_PLATFORM_SPEED / speed);
    }
    let samples = (0..=(duration_s * 10.0) as usize)
        .map(|k| {
            let t = k as f64 * 0.1;
            let axis = |a: usize| centre[a] + amplitude[a] * (omega[a] * t).sin();
            Sample {
                t,
                pose: Pose::from_xyz_rpy([axis(0), axis(1), axis(2)], [0.0; 3]),
            }
        })
        .collect();
    Trajectory { samples }
}

/// The closest any two cables come over `trajectory` with the carriages at `heights`, and
/// whether every pose is wrench-feasible there.
fn closest_and_feasible(robot: &Robot, trajectory: &Trajectory, heights: &[f64]) -> (f64, bool) {
    let mut allocator = TensionAllocator::new(robot, Objective::MinimumNorm);
    let mut pairs = Vec::new();
    let mut closest = f64::INFINITY;
    let mut feasible = true;
    for sample in &trajectory.samples {
        let geometry = CableGeometry::compute(robot, &sample.pose, heights);
        all_cable_pairs(&geometry, &mut pairs);
        closest = pairs
            .iter()
            .map(|p| p.closest.distance)
            .fold(closest, f64::min);
        feasible &= allocator.is_feasible(&geometry.structure);
    }
    (closest, feasible)
}

/// A static move of the carriages that keeps every pair at least `threshold` apart and every
/// pose feasible over `trajectory`, if brute force finds one: for each pair below at home,
/// the move of its two carriages with the least travel on a [`GRID_M`] grid that clears it;
/// then the moves together, checked on every pair. `None` where none is found (or the dipping
/// pairs share a carriage, which this search does not cover).
fn clearing_plan(robot: &Robot, trajectory: &Trajectory, threshold: f64) -> Option<Vec<f64>> {
    let home = robot.home_heights();
    let mut dipping: Vec<(usize, usize)> = Vec::new();
    let mut pairs = Vec::new();
    for sample in &trajectory.samples {
        let geometry = CableGeometry::compute(robot, &sample.pose, &home);
        all_cable_pairs(&geometry, &mut pairs);
        for p in pairs.iter().filter(|p| p.closest.distance < threshold) {
            if !dipping.contains(&(p.i, p.j)) {
                dipping.push((p.i, p.j));
            }
        }
    }
    let mut carriages: Vec<usize> = dipping.iter().flat_map(|&(i, j)| [i, j]).collect();
    carriages.sort_unstable();
    carriages.dedup();
    if carriages.len() != 2 * dipping.len() {
        return None;
    }
    let mut plan = home.clone();
    for (i, j) in dipping {
        let clears = |heights: &[f64]| {
            trajectory.samples.iter().all(|s| {
                let geometry = CableGeometry::compute(robot, &s.pose, heights);
                segment_segment(&geometry.segment(i), &geometry.segment(j)).distance >= threshold
            })
        };
        let steps = (10.0 / GRID_M) as i32;
        let found = (1..=steps).find_map(|travel| {
            (-travel..=travel).find_map(|a| {
                let rest = travel - a.abs();
                [rest, -rest].into_iter().find_map(|b| {
                    let mut heights = home.clone();
                    heights[i] += f64::from(a) * GRID_M;
                    heights[j] += f64::from(b) * GRID_M;
                    (robot.check_heights(&heights).is_ok() && clears(&heights))
                        .then_some((heights[i], heights[j]))
                })
            })
        })?;
        (plan[i], plan[j]) = found;
    }
    let (closest, feasible) = closest_and_feasible(robot, trajectory, &plan);
    (closest >= threshold && feasible).then_some(plan)
}

#[test]
fn where_a_clearing_plan_exists_no_tick_is_below() {
    let robot = robot();
    let mut rng = StdRng::seed_from_u64(18);
    let rails = RailModelKind::SecondOrder;
    let options = SimOptions {
        rails,
        ..SimOptions::default()
    };
    let (mut drawn, mut needing_a_move, mut with_a_plan) = (0, 0, 0);
    while drawn < CASES {
        let trajectory = random_trajectory(&mut rng);
        let (closest_at_home, feasible) =
            closest_and_feasible(&robot, &trajectory, &robot.home_heights());
        if !feasible {
            continue;
        }
        drawn += 1;
        // Around the closest approach at home: below it, nothing needs to move.
        let threshold = closest_at_home + rng.random_range(-0.0005..0.0015);
        let needs_a_move = threshold > closest_at_home;
        needing_a_move += usize::from(needs_a_move);
        let Some(plan) = clearing_plan(&robot, &trajectory, threshold) else {
            continue;
        };
        with_a_plan += usize::from(needs_a_move);
        let policy = Policy::Predictive(PredictiveConfig {
            rails,
            ..PredictiveConfig::new(threshold)
        });
        let run = simulate_with(
            &robot,
            &trajectory,
            &policy,
            &robot.home_heights(),
            &options,
        );
        let summary = &run.summary;
        assert_eq!(
            summary.clearance.ticks_below_threshold, 0,
            "case {drawn}: threshold {threshold} m, closest at home {closest_at_home} m, \
             a plan: {plan:?}; {:?}",
            summary.clearance
        );
        assert_eq!(summary.tension.infeasible_ticks, 0, "case {drawn}");
    }
    assert!(
        with_a_plan * 3 >= CASES,
        "only {with_a_plan} of {CASES} cases needed a move that a plan clears \
         ({needing_a_move} needed a move)"
    );
}
