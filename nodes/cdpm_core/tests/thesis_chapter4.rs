//! Thesis chapter 4 (section 4.3, Fig. 16–21): the reconfiguration rule on the three Appendix A
//! trajectories, from the files a user runs (`params/`).

use cdpm_core::Robot;
use cdpm_core::reconfig::ThesisRuleConfig;
use cdpm_core::simulate::{Policy, Run, simulate};
use cdpm_core::trajectory::Trajectory;

fn params(path: &str) -> String {
    format!("{}/../../params/{path}", env!("CARGO_MANIFEST_DIR"))
}

fn run(trajectory: &str, threshold: f64) -> Run {
    let robot = Robot::load(params("robots/thesis_8cable.yaml")).unwrap();
    let trajectory = Trajectory::load(params(&format!("trajectories/{trajectory}.csv"))).unwrap();
    simulate(
        &robot,
        &trajectory,
        &Policy::Thesis(ThesisRuleConfig::new(threshold)),
        &robot.home_heights(),
    )
}

/// Tick times (s) at which `pair` (1-based) triggered a move.
fn trigger_times(run: &Run, pair: [usize; 2]) -> Vec<f64> {
    run.summary
        .events
        .iter()
        .filter(|e| e.pair() == Some(pair))
        .map(|e| e.t)
        .collect()
}

fn contains_time(times: &[f64], t: f64) -> bool {
    times.iter().any(|&x| (x - t).abs() < 1e-9)
}

#[test]
fn circular_0132_matches_figures_16_to_19() {
    let run = run("circular", 0.132);
    let s = &run.summary;
    assert_eq!(s.ticks, 200);
    // Odd cables end at 8.3 m, even cables stay at 0.5 m.
    for (i, z) in s.rails.final_z.iter().enumerate() {
        let expected = if i % 2 == 0 { 8.3 } else { 0.5 };
        assert!((z - expected).abs() < 1e-9, "cable {}: {z}", i + 1);
    }
    // Cable 1 reaches 8.3 m at t = 0.9 s (Fig. 16).
    let cable1 = s.events.iter().filter(|e| e.moved == 1).collect::<Vec<_>>();
    let last = cable1.last().unwrap();
    assert!((last.t - 0.9).abs() < 1e-9 && (last.z - 8.3).abs() < 1e-9);
    // Pair 7–8 triggers at t = 5.1, 5.9, 6.6, 7.5 and 8.7 s (Fig. 19).
    let times = trigger_times(&run, [7, 8]);
    for t in [5.1, 5.9, 6.6, 7.5, 8.7] {
        assert!(contains_time(&times, t), "pair 7-8 at {t}: {times:?}");
    }
    // Pair 3–4 at 5.9, 6.8, 18.7 s (Fig. 17); pair 5–6 at 0.8 and 10.9 s (Fig. 18).
    let times = trigger_times(&run, [3, 4]);
    for t in [5.9, 6.8, 18.7] {
        assert!(contains_time(&times, t), "pair 3-4 at {t}: {times:?}");
    }
    let times = trigger_times(&run, [5, 6]);
    for t in [0.8, 10.9] {
        assert!(contains_time(&times, t), "pair 5-6 at {t}: {times:?}");
    }
    // This implementation's full trigger lists, pinned so that any change to the rule shows
    // (the thesis' times above are among them; the extra ones are discussed in the README).
    let expected: [([usize; 2], &[f64]); 4] = [
        ([1, 2], &[0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.9]),
        ([3, 4], &[0.0, 0.1, 0.2, 4.4, 5.1, 5.9, 6.8, 18.7]),
        ([5, 6], &[0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.8, 10.9]),
        ([7, 8], &[0.0, 0.1, 4.2, 5.1, 5.9, 6.6, 7.5, 8.7]),
    ];
    for (pair, times) in expected {
        let got = trigger_times(&run, pair);
        assert_eq!(got.len(), times.len(), "pair {pair:?}: {got:?}");
        for (g, t) in got.iter().zip(times) {
            assert!((g - t).abs() < 1e-9, "pair {pair:?}: {got:?}");
        }
    }
    // Only the four same-rail pairs interfere, and the raised cable is always the high one.
    for e in &s.events {
        let pair = e.pair().unwrap();
        assert!(pair[1] == pair[0] + 1 && pair[0] % 2 == 1, "{e:?}");
        assert_eq!(e.moved, pair[0]);
        assert!(e.distance < 0.132);
    }
    // Travel is the sum of steps: eight 0.1 m steps per odd cable.
    assert_eq!(s.events.len(), 32);
    for (i, travel) in s.rails.travel_m.iter().enumerate() {
        let expected = if i % 2 == 0 { 0.8 } else { 0.0 };
        assert!((travel - expected).abs() < 1e-9);
    }
    // Every tick wrench-feasible within 20–120 N; the rule never leaves the trajectory.
    assert_eq!(s.tension.feasible_ticks, 200);
    assert_eq!(s.tension.infeasible_ticks, 0);
    assert!(s.tension.min_n >= 20.0 - 1e-9 && s.tension.max_n <= 120.0 + 1e-9);
    assert!(s.tension.min_margin_n > 0.0);
    // Continuous: no cable's tension jumps by more than a few newtons between ticks, even at
    // the ticks where carriages move.
    assert!(s.tension.max_step_n < 5.0, "{}", s.tension.max_step_n);
    assert_eq!(s.trajectory.max_deviation_m, 0.0);
    assert!(s.at_limit.is_empty());
    // The clearance stats agree with the events: the run's minimum is one that triggered.
    let smallest = s
        .events
        .iter()
        .map(|e| e.distance)
        .fold(f64::INFINITY, f64::min);
    assert!(s.clearance.cable_cable_min_m <= smallest);
    assert!(s.clearance.cable_cable_min_m > 0.13);
    assert!(s.clearance.ticks_below_threshold >= 1);
}

#[test]
fn sinusoidal_0118_only_pair_1_2_between_14_8_and_15_1() {
    let run = run("sinusoidal", 0.118);
    let s = &run.summary;
    assert!(!s.events.is_empty());
    for e in &s.events {
        assert_eq!(e.pair(), Some([1, 2]));
        assert_eq!(e.moved, 1);
        assert!((14.8 - 1e-9..=15.1 + 1e-9).contains(&e.t), "{e:?}");
    }
    assert_eq!(trigger_times(&run, [1, 2]), vec![14.8, 14.9, 15.0, 15.1]);
    assert!((s.rails.final_z[0] - 7.9).abs() < 1e-9);
    assert_eq!(s.tension.infeasible_ticks, 0);
}

#[test]
fn random_0119_only_pair_5_6_first_between_1_8_and_2_0() {
    let run = run("random", 0.119);
    let s = &run.summary;
    assert!(!s.events.is_empty());
    for e in &s.events {
        assert_eq!(e.pair(), Some([5, 6]));
        assert_eq!(e.moved, 5);
    }
    assert!((1.8 - 1e-9..=2.0 + 1e-9).contains(&s.events[0].t));
    assert_eq!(
        trigger_times(&run, [5, 6]),
        vec![1.8, 1.9, 2.0, 10.9, 11.0, 13.9, 14.0]
    );
    assert!((s.rails.final_z[4] - 8.2).abs() < 1e-9);
    assert_eq!(s.tension.infeasible_ticks, 0);
}

#[test]
fn same_scenario_same_numbers() {
    assert_eq!(run("random", 0.119), run("random", 0.119));
}
