//! Issue 7: the predictive rule on the thesis' three Appendix A trajectories, against the
//! thesis rule on the same runs, and what any rule would have to travel to do better; issue 18:
//! the same with second-order carriages, which the rule predicts and waits for.

use cdpm_core::carriages::RailModelKind;
use cdpm_core::distance::{all_cable_pairs, segment_segment};
use cdpm_core::predictive::PredictiveConfig;
use cdpm_core::reconfig::ThesisRuleConfig;
use cdpm_core::simulate::{Policy, Run, SimOptions, Simulation, simulate, simulate_with};
use cdpm_core::trajectory::Trajectory;
use cdpm_core::{CableGeometry, Robot};

fn params(path: &str) -> String {
    format!("{}/../../params/{path}", env!("CARGO_MANIFEST_DIR"))
}

fn robot() -> Robot {
    Robot::load(params("robots/thesis_8cable.yaml")).unwrap()
}

fn trajectory(name: &str) -> Trajectory {
    Trajectory::load(params(&format!("trajectories/{name}.csv"))).unwrap()
}

/// The run of `name` under `policy` with carriages following `rails` (which the predictive
/// rule is told).
fn run(name: &str, policy: Policy, rails: RailModelKind) -> Run {
    let robot = robot();
    let policy = match policy {
        Policy::Predictive(config) => Policy::Predictive(PredictiveConfig { rails, ..config }),
        thesis => thesis,
    };
    let options = SimOptions {
        rails,
        ..SimOptions::default()
    };
    simulate_with(
        &robot,
        &trajectory(name),
        &policy,
        &robot.home_heights(),
        &options,
    )
}

/// The runs of `name` at `threshold` under the thesis rule and the predictive one.
fn both_rules(name: &str, threshold: f64, rails: RailModelKind) -> (Run, Run) {
    (
        run(
            name,
            Policy::Thesis(ThesisRuleConfig::new(threshold)),
            rails,
        ),
        run(
            name,
            Policy::Predictive(PredictiveConfig::new(threshold)),
            rails,
        ),
    )
}

/// Both rail models.
const RAILS: [RailModelKind; 2] = [RailModelKind::Ideal, RailModelKind::SecondOrder];

fn total(travel: &[f64]) -> f64 {
    travel.iter().sum()
}

/// The thesis' trajectories and thresholds (section 4.3).
const RUNS: [(&str, f64); 3] = [
    ("circular", 0.132),
    ("sinusoidal", 0.118),
    ("random", 0.119),
];

/// With ideal carriages and with second-order ones, which trail their set-points: no tick of
/// the trajectory below, where the thesis rule has some; the circular run, whose start is below
/// (0.1315 m), waits there for the carriages before it sets off.
#[test]
fn on_the_thesis_trajectories_no_tick_is_below_the_threshold_and_none_infeasible() {
    for rails in RAILS {
        for (name, threshold) in RUNS {
            let (thesis, predictive) = both_rules(name, threshold, rails);
            let (t, p) = (&thesis.summary, &predictive.summary);
            assert!(
                t.clearance.ticks_below_threshold > 0,
                "{name}, {rails:?}: the thesis rule reacts late"
            );
            assert_eq!(p.clearance.ticks_below_threshold, 0, "{name}, {rails:?}");
            assert!(p.clearance.cable_cable_min_m >= threshold, "{name}");
            assert_eq!(p.tension.infeasible_ticks, 0, "{name}, {rails:?}");
            assert_eq!(p.trajectory.max_deviation_m, 0.0, "{name}");
            assert!(
                p.clearance.direction_reversals.iter().all(|&r| r <= 2),
                "{name}, {rails:?}: {:?}",
                p.clearance.direction_reversals
            );
            assert!(p.at_limit.is_empty(), "{name}: {:?}", p.at_limit);
            assert_eq!(p.policy, "predictive");
            let waited = p.clearance.prepositioning_s;
            if name == "circular" {
                assert!(
                    waited > 0.0 && waited <= 1.0,
                    "{rails:?}: waited {waited} s"
                );
            } else {
                assert_eq!(waited, 0.0, "{name}, {rails:?}");
            }
        }
    }
}

#[test]
fn on_the_circular_run_it_travels_at_most_a_tenth_more_than_the_thesis_rule() {
    for rails in RAILS {
        let thesis = run(
            "circular",
            Policy::Thesis(ThesisRuleConfig::new(0.132)),
            rails,
        );
        let predictive = run(
            "circular",
            Policy::Predictive(PredictiveConfig::new(0.132)),
            rails,
        );
        let (t, p) = (
            total(&thesis.summary.rails.travel_m),
            total(&predictive.summary.rails.travel_m),
        );
        assert!(p <= 1.1 * t, "{rails:?}: predictive {p} m, thesis {t} m");
    }
}

#[test]
fn a_one_sample_trajectory_or_a_huge_horizon_is_run_not_a_panic() {
    let robot = robot();
    let mut one = trajectory("circular");
    one.samples.truncate(1);
    let policy = Policy::Predictive(PredictiveConfig::new(0.132));
    let run = simulate(&robot, &one, &policy, &robot.home_heights());
    assert_eq!(run.summary.ticks, 1);
    // One sample has no time between ticks: the carriages, which used to jump to their start
    // heights, have none to get there, and the start (0.1315 m) stays below.
    assert_eq!(run.summary.clearance.ticks_below_threshold, 1);
    let mut short = trajectory("circular");
    short.samples.truncate(5);
    let far = Policy::Predictive(PredictiveConfig {
        horizon_s: 1e20,
        ..PredictiveConfig::new(0.132)
    });
    // The platform waits at the start for the carriages, then plays its five samples.
    let summary = simulate(&robot, &short, &far, &robot.home_heights()).summary;
    assert!(summary.ticks > 5 && summary.clearance.prepositioning_s > 0.0);
    assert_eq!(summary.clearance.ticks_below_threshold, 0);
}

/// The pairs below `threshold` at some pose of `trajectory` with the carriages at home.
fn dipping_pairs(robot: &Robot, trajectory: &Trajectory, threshold: f64) -> Vec<(usize, usize)> {
    let mut dipping = Vec::new();
    let mut pairs = Vec::new();
    for sample in &trajectory.samples {
        let geometry = CableGeometry::compute(robot, &sample.pose, &robot.home_heights());
        all_cable_pairs(&geometry, &mut pairs);
        for pair in pairs.iter().filter(|p| p.closest.distance < threshold) {
            if !dipping.contains(&(pair.i, pair.j)) {
                dipping.push((pair.i, pair.j));
            }
        }
    }
    dipping
}

/// The least total carriage travel, over static moves of the dipping pairs' carriages from
/// home (each pair's two on a 1 cm grid, within limits and the gap), that keeps every dipping
/// pair at least `threshold` apart at every pose of `trajectory`: what any rule must travel to
/// have no tick below. By brute force, in order of growing travel, pair by pair (no two
/// dipping pairs share a carriage, which it asserts, so their least moves add up).
fn least_static_travel(robot: &Robot, trajectory: &Trajectory, threshold: f64) -> f64 {
    let dipping = dipping_pairs(robot, trajectory, threshold);
    let mut carriages: Vec<usize> = dipping.iter().flat_map(|&(i, j)| [i, j]).collect();
    carriages.sort_unstable();
    carriages.dedup();
    assert_eq!(
        carriages.len(),
        2 * dipping.len(),
        "{dipping:?} share a carriage"
    );
    let home = robot.home_heights();
    let clear = |heights: &[f64], (i, j): (usize, usize)| {
        trajectory.samples.iter().all(|s| {
            let geometry = CableGeometry::compute(robot, &s.pose, heights);
            segment_segment(&geometry.segment(i), &geometry.segment(j)).distance >= threshold
        })
    };
    let mut total = 0.0;
    for pair in dipping {
        let least = (0_i32..=2000).find(|&steps| {
            (-steps..=steps).any(|a| {
                let rest = steps - a.abs();
                [rest, -rest].into_iter().any(|b| {
                    let mut heights = home.clone();
                    heights[pair.0] += f64::from(a) * 0.01;
                    heights[pair.1] += f64::from(b) * 0.01;
                    robot.check_heights(&heights).is_ok() && clear(&heights, pair)
                })
            })
        });
        total += f64::from(least.expect("some static move clears the pair")) * 0.01;
    }
    total
}

/// Issue 18: on the sinusoidal and random runs, where clearance is dear, the predictive rule
/// travels at least what any rule must and at most a fifth more, with either rail model. On
/// the sinusoidal run the thesis rule raises carriage 1 by 0.4 m at t = 15 s, where cables 1
/// and 2 pass at 0.1163 m, and spends 4 ticks below 0.118 m; to spend none, any rule must move
/// carriages 1 and 2 by far more, since near the platform a metre of travel buys about a
/// millimetre.
#[test]
fn where_no_tick_below_costs_travel_it_is_within_a_fifth_of_the_least_static_travel() {
    let robot = robot();
    for (name, threshold) in [("sinusoidal", 0.118), ("random", 0.119)] {
        let least = least_static_travel(&robot, &trajectory(name), threshold);
        for rails in RAILS {
            let (thesis, predictive) = both_rules(name, threshold, rails);
            let thesis_travel = total(&thesis.summary.rails.travel_m);
            assert!(
                least > 2.0 * thesis_travel,
                "{name}: least {least} m, thesis {thesis_travel} m"
            );
            let travel = total(&predictive.summary.rails.travel_m);
            assert!(
                travel >= least - 0.01,
                "{name}: travel {travel} m, least {least} m"
            );
            assert!(
                travel <= 1.2 * least,
                "{name}, {rails:?}: travel {travel} m, least {least} m"
            );
        }
    }
}

mod random_trajectories {
    use super::*;
    use cdpm_core::Pose;
    use cdpm_core::tension::{Objective, TensionAllocator};
    use cdpm_core::trajectory::Sample;
    use proptest::prelude::*;

    const DT: f64 = 0.1;

    /// 10 s of smooth motion: a centre inside the workspace plus a sine per axis.
    fn smooth(centre: [f64; 3], amplitude: [f64; 3], omega: [f64; 3], yaw: f64) -> Trajectory {
        let samples = (0..100)
            .map(|k| {
                let t = k as f64 * DT;
                let axis = |a: usize| centre[a] + amplitude[a] * (omega[a] * t).sin();
                Sample {
                    t,
                    pose: Pose::from_xyz_rpy(
                        [axis(0), axis(1), axis(2)],
                        [0.0, 0.0, yaw * (omega[0] * t).cos()],
                    ),
                }
            })
            .collect();
        Trajectory { samples }
    }

    fn feasible_at_home(robot: &Robot, trajectory: &Trajectory) -> bool {
        let mut allocator = TensionAllocator::new(robot, Objective::MinimumNorm);
        trajectory.samples.iter().all(|s| {
            let geometry = CableGeometry::compute(robot, &s.pose, &robot.home_heights());
            allocator.is_feasible(&geometry.structure)
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn never_infeasible_past_a_limit_a_gap_or_the_drives_and_never_more_below_than_a_feasible_thesis_run(
            centre in (2.5..4.5_f64, 2.5..4.5_f64, 3.5..4.5_f64),
            amplitude in (0.0..1.5_f64, 0.0..1.5_f64, 0.0..0.5_f64),
            omega in (0.2..1.2_f64, 0.2..1.2_f64, 0.2..1.2_f64),
            yaw in -0.1..0.1_f64,
            threshold in 0.10..0.14_f64,
        ) {
            let robot = robot();
            let trajectory = smooth(
                [centre.0, centre.1, centre.2],
                [amplitude.0, amplitude.1, amplitude.2],
                [omega.0, omega.1, omega.2],
                yaw,
            );
            prop_assume!(feasible_at_home(&robot, &trajectory));
            let home = robot.home_heights();
            let thesis = simulate(&robot, &trajectory, &Policy::Thesis(ThesisRuleConfig::new(threshold)), &home);
            let predictive = simulate(&robot, &trajectory, &Policy::Predictive(PredictiveConfig::new(threshold)), &home);
            let summary = &predictive.summary;
            prop_assert_eq!(summary.tension.infeasible_ticks, 0);
            // The thesis rule does not check tensions: where it buys clearance with infeasible
            // ticks, the predictive rule, which never does, is not held to its count. Where the
            // predictive rule's platform waits, it takes more ticks over the same trajectory
            // (a wait at the start, then speeding up from rest): the share of the trajectory's
            // ticks below is compared.
            let (p, t) = (&summary, &thesis.summary);
            let trajectory_ticks =
                |s: &cdpm_core::simulate::Summary| s.ticks - (s.clearance.prepositioning_s / DT).round() as usize;
            prop_assert!(
                t.tension.infeasible_ticks > 0
                    || p.clearance.ticks_below_threshold * trajectory_ticks(t)
                        <= t.clearance.ticks_below_threshold * trajectory_ticks(p),
                "predictive {} ticks below of {}, thesis {} of {}",
                p.clearance.ticks_below_threshold,
                trajectory_ticks(p),
                t.clearance.ticks_below_threshold,
                trajectory_ticks(t)
            );
            let limits = &robot.actuators;
            let (max_step, max_change) = (
                limits.carriage_max_speed * DT + 1e-9,
                limits.carriage_max_accel * DT * DT + 1e-9,
            );
            let mut previous_step: Option<Vec<f64>> = None;
            for (before, tick) in predictive.ticks.iter().zip(&predictive.ticks[1..]) {
                prop_assert!(robot.check_heights(&tick.heights).is_ok(), "t = {}", tick.t);
                let step: Vec<f64> = tick.heights.iter().zip(&before.heights).map(|(z, was)| z - was).collect();
                prop_assert!(step.iter().all(|s| s.abs() <= max_step), "t = {}: {:?}", tick.t, step);
                if let Some(previous) = &previous_step {
                    prop_assert!(
                        step.iter().zip(previous).all(|(s, p)| (s - p).abs() <= max_change),
                        "t = {}: {:?} after {:?}", tick.t, step, previous
                    );
                }
                previous_step = Some(step);
            }
        }
    }
}

/// Issue 18: late ticks leave no pair below. The three runs with second-order carriages, every
/// second tick starting 0.099 s late (the carriages followed their last set-points for 0.199 s
/// instead of 0.1 s, the trajectory is 0.099 s further on, the next tick on schedule): no tick
/// below, none infeasible, as on schedule. Seen failing with the set-points stepped over the
/// time to the next tick instead of the time since the last (they fell behind the clock: 2
/// ticks below on the sinusoidal run).
#[test]
fn late_ticks_leave_no_pair_below() {
    let robot = robot();
    let rails = RailModelKind::SecondOrder;
    let options = SimOptions {
        rails,
        ..SimOptions::default()
    };
    for (name, threshold) in RUNS {
        let trajectory = trajectory(name);
        let policy = Policy::Predictive(PredictiveConfig {
            rails,
            ..PredictiveConfig::new(threshold)
        });
        let heights = robot.home_heights();
        let mut run = Simulation::new(&robot, &trajectory, &policy, &heights, &options);
        let mut k = 0;
        while run
            .tick_late(if k % 2 == 1 { 0.099 } else { 0.0 })
            .is_some()
        {
            k += 1;
        }
        let summary = run.finish().summary;
        assert_eq!(summary.clearance.ticks_below_threshold, 0, "{name}");
        assert_eq!(summary.tension.infeasible_ticks, 0, "{name}");
    }
}
