//! Issue 7: the predictive rule on the thesis' three Appendix A trajectories, against the
//! thesis rule on the same runs, and what any rule would have to travel to do better; issue 18:
//! the same with second-order carriages, which the rule predicts and waits for.

use cdpm_core::carriages::RailModelKind;
use cdpm_core::distance::segment_segment;
use cdpm_core::predictive::PredictiveConfig;
use cdpm_core::reconfig::ThesisRuleConfig;
use cdpm_core::simulate::{Policy, Run, SimOptions, simulate, simulate_with};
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
            let thesis = run(
                name,
                Policy::Thesis(ThesisRuleConfig::new(threshold)),
                rails,
            );
            let predictive = run(
                name,
                Policy::Predictive(PredictiveConfig::new(threshold)),
                rails,
            );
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

/// The least total travel |Δz₁| + |Δz₂| of carriages 1 and 2 (within their limits and the gap)
/// that puts cables 1 and 2 at least `clearance` apart at `pose`, by brute force on a 1 cm grid:
/// what any rule must travel before that pose to have no tick below there.
fn least_travel_to_clear(robot: &Robot, pose: &cdpm_core::Pose, clearance: f64) -> f64 {
    let home = robot.home_heights();
    let mut least = f64::INFINITY;
    for up in -750_i32..=250 {
        for down in -50_i32..=650 {
            let mut heights = home.clone();
            heights[0] += f64::from(up) * 0.01;
            heights[1] += f64::from(down) * 0.01;
            let travel = (f64::from(up.abs()) + f64::from(down.abs())) * 0.01;
            if travel >= least || robot.check_heights(&heights).is_err() {
                continue;
            }
            let geometry = CableGeometry::compute(robot, pose, &heights);
            let d = segment_segment(&geometry.segment(0), &geometry.segment(1)).distance;
            if d >= clearance {
                least = travel;
            }
        }
    }
    least
}

#[test]
fn on_the_sinusoidal_run_no_tick_below_costs_more_travel_than_the_thesis_rule_makes() {
    // At t = 15 s cables 1 and 2 pass at 0.1163 m with the carriages at home. The thesis rule
    // raises carriage 1 by 0.4 m there and spends 4 ticks below 0.118 m; to spend none, any
    // rule must first move carriages 1 and 2 by far more, since near the platform a metre of
    // travel buys about a millimetre.
    let robot = robot();
    let trajectory = trajectory("sinusoidal");
    let worst = trajectory
        .samples
        .iter()
        .find(|s| (s.t - 15.0).abs() < 1e-9)
        .unwrap();
    let least = least_travel_to_clear(&robot, &worst.pose, 0.118);
    for rails in RAILS {
        let thesis = run(
            "sinusoidal",
            Policy::Thesis(ThesisRuleConfig::new(0.118)),
            rails,
        );
        let predictive = run(
            "sinusoidal",
            Policy::Predictive(PredictiveConfig::new(0.118)),
            rails,
        );
        let thesis_travel = total(&thesis.summary.rails.travel_m);
        assert!((thesis_travel - 0.4).abs() < 1e-9);
        assert!(least > 3.0 * thesis_travel, "least {least} m");
        let travel = total(&predictive.summary.rails.travel_m);
        assert!(travel >= least - 0.01, "travel {travel} m, least {least} m");
        assert!(
            travel <= 1.2 * least,
            "{rails:?}: travel {travel} m, least {least} m"
        );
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
            // ticks, the predictive rule, which never does, is not held to its count.
            prop_assert!(
                thesis.summary.tension.infeasible_ticks > 0
                    || summary.clearance.ticks_below_threshold <= thesis.summary.clearance.ticks_below_threshold,
                "predictive {} ticks below, thesis {}",
                summary.clearance.ticks_below_threshold,
                thesis.summary.clearance.ticks_below_threshold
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
