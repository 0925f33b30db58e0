//! Issue 19: the thesis' three cable–human runs (chapter 5, Fig. 24–26) with a scripted
//! operator whose right arm reaches under cable 8: the arm would come at least 0.1 m inside the
//! human threshold were the rails to stay put; with the avoidance, after each detection the
//! distance is back above the threshold within 1.0 s, the platform stays on its commanded path
//! (paused, not changed), and no tick is wrench-infeasible, under the thesis rule and both rail
//! models. The predictive rule moves earlier and farther: an arm reaching under cable 8
//! (`params/operators/reach_under_cable_8.yaml`, the operator of `operator_kinect.yaml`'s test)
//! never gets below the threshold; and a carriage at its limit holds the platform until the
//! operator steps back.

use cdpm_core::carriages::RailModelKind;
use cdpm_core::human::{HumanConfig, ScriptedOperator};
use cdpm_core::predictive::PredictiveConfig;
use cdpm_core::reconfig::ThesisRuleConfig;
use cdpm_core::simulate::{Policy, Run, SimOptions, Trigger, simulate_with};
use cdpm_core::trajectory::Trajectory;
use cdpm_core::{Pose, Robot};

fn params(path: &str) -> String {
    format!("{}/../../params/{path}", env!("CARGO_MANIFEST_DIR"))
}

/// The three runs: trajectory and the thesis' human threshold for it.
const RUNS: [(&str, f64); 3] = [("circular", 0.35), ("sinusoidal", 0.45), ("random", 0.5)];

fn run(name: &str, policy: Policy, rails: RailModelKind, human_threshold_m: f64) -> Run {
    let operator = format!("{name}_cable_8");
    run_with(name, &operator, policy, rails, human_threshold_m)
}

/// The run of trajectory `name` with the operator of `params/operators/<operator>.yaml`.
fn run_with(
    name: &str,
    operator: &str,
    policy: Policy,
    rails: RailModelKind,
    human_threshold_m: f64,
) -> Run {
    let robot = Robot::load(params("robots/thesis_8cable.yaml")).unwrap();
    let trajectory = Trajectory::load(params(&format!("trajectories/{name}.csv"))).unwrap();
    let operator = ScriptedOperator::load(params(&format!("operators/{operator}.yaml")));
    let options = SimOptions {
        rails,
        operator: Some(operator.unwrap()),
        human: HumanConfig {
            threshold_m: human_threshold_m,
            uncertainty_m: 0.05,
        },
        ..SimOptions::default()
    };
    let policy = match policy {
        Policy::Predictive(config) => Policy::Predictive(PredictiveConfig { rails, ..config }),
        thesis => thesis,
    };
    let home = robot.home_heights();
    simulate_with(&robot, &trajectory, &policy, &home, &options)
}

/// Whether `pose` is on the polyline through `samples` at or after segment `from`, and the
/// segment it is on.
fn on_path(samples: &[Pose], from: usize, pose: &Pose) -> Option<usize> {
    (from..samples.len().saturating_sub(1)).find(|&k| {
        let (a, b) = (samples[k].position, samples[k + 1].position);
        let span = b - a;
        let share = ((pose.position - a).dot(&span) / span.norm_squared()).clamp(0.0, 1.0);
        (a + span * share - pose.position).norm() < 1e-9
    })
}

#[test]
fn the_arm_would_come_a_tenth_of_a_metre_inside_the_threshold_if_the_rails_stayed_put() {
    for (name, threshold) in RUNS {
        // A threshold nothing comes below: no move, no hold for the operator.
        let still = run(name, thesis(), RailModelKind::Ideal, 0.0);
        let closest = still.summary.clearance.cable_human_min_m.unwrap();
        assert!(closest <= threshold - 0.1, "{name}: {closest} m");
        assert_eq!(still.summary.hold_s, 0.0, "{name}");
    }
}

fn thesis() -> Policy {
    Policy::Thesis(ThesisRuleConfig::new(0.132))
}

#[test]
fn cable_8_moves_away_within_a_second_while_the_platform_holds_on_its_path() {
    for (name, threshold) in RUNS {
        // The predictive rule has lowered cable 8 before this arm comes on the circular run:
        // the arm is above the cable, whose carriage goes down to its limit (see
        // `at_its_limit_a_carriage_holds_the_platform_until_the_operator_steps_back`).
        for policy in [thesis()] {
            for rails in [RailModelKind::Ideal, RailModelKind::SecondOrder] {
                let label = format!("{name}, {}, {rails:?}", policy.name());
                let run = run(name, policy, rails, threshold);
                let s = &run.summary;
                assert_eq!(s.tension.infeasible_ticks, 0, "{label}");
                assert_eq!(s.trajectory.max_deviation_m, 0.0, "{label}");
                assert!(s.hold_s >= 0.1, "{label}: the platform held {} s", s.hold_s);
                let moves: Vec<_> = s
                    .events
                    .iter()
                    .filter(|e| e.kind == "cable_human")
                    .collect();
                assert!(!moves.is_empty(), "{label}");
                let mut arm = false;
                for event in &moves {
                    let Trigger::Human {
                        cable,
                        person,
                        limb,
                    } = &event.trigger
                    else {
                        panic!("{label}: {event:?}");
                    };
                    assert_eq!((*cable, event.moved, person.as_str()), (8, 8, "1"));
                    arm |= limb.starts_with("right_");
                }
                assert!(arm, "{label}: no move for the reaching arm");
                // Paused, never altered: every pose on the path, in order, to the end.
                assert_on_path(&label, &run, name);
                // After each detection, back above the threshold within 1.0 s.
                let below: Vec<(f64, bool)> = run
                    .ticks
                    .iter()
                    .map(|t| (t.t, t.closest_limb.unwrap().1 < threshold))
                    .collect();
                for k in 1..below.len() {
                    if below[k].1 && !below[k - 1].1 {
                        let detected = below[k].0;
                        let cleared = below[k..].iter().find(|(_, b)| !b).map(|(t, _)| t);
                        let cleared = cleared.unwrap_or_else(|| panic!("{label}: never clear"));
                        assert!(
                            cleared - detected <= 1.0 + 1e-9,
                            "{label}: below from {detected} s to {cleared} s"
                        );
                    }
                }
            }
        }
    }
}

fn predictive() -> Policy {
    Policy::Predictive(PredictiveConfig::new(0.132))
}

/// Every tick's pose is on the commanded path, in order, and the last is the path's end.
fn assert_on_path(label: &str, run: &Run, name: &str) {
    let trajectory = Trajectory::load(params(&format!("trajectories/{name}.csv"))).unwrap();
    let samples: Vec<Pose> = trajectory.samples.iter().map(|s| s.pose).collect();
    let mut segment = 0;
    for tick in &run.ticks {
        segment = on_path(&samples, segment, &tick.pose)
            .unwrap_or_else(|| panic!("{label}: t = {} s off the path", tick.t));
    }
    assert_eq!(
        run.ticks.last().unwrap().pose,
        *samples.last().unwrap(),
        "{label}"
    );
}

#[test]
fn the_predictive_rule_keeps_a_reaching_arm_off_the_threshold() {
    for rails in [RailModelKind::Ideal, RailModelKind::SecondOrder] {
        let label = format!("{rails:?}");
        let reach = |threshold| {
            run_with(
                "circular",
                "reach_under_cable_8",
                predictive(),
                rails,
                threshold,
            )
        };
        // With a threshold nothing comes below, the carriages stay where the cable pairs put
        // them, and the arm comes within 0.25 m of cable 8.
        let still = reach(0.05);
        let closest = still.summary.clearance.cable_human_min_m.unwrap();
        assert!(closest <= 0.25, "{label}: {closest} m");
        let run = reach(0.35);
        let s = &run.summary;
        assert_eq!(s.tension.infeasible_ticks, 0, "{label}");
        assert_eq!(s.trajectory.max_deviation_m, 0.0, "{label}");
        // Moved early, the cable never comes below the threshold; the platform paused while
        // the carriage moved.
        assert_eq!(s.clearance.cable_human_ticks_below, 0, "{label}");
        assert!(s.clearance.cable_human_min_m.unwrap() >= 0.35, "{label}");
        assert!(
            s.hold_s >= still.summary.hold_s + 0.3,
            "{label}: {} s",
            s.hold_s
        );
        let moves: Vec<_> = s
            .events
            .iter()
            .filter(|e| e.kind == "cable_human")
            .collect();
        assert!(!moves.is_empty(), "{label}");
        for event in moves {
            assert!(
                matches!(&event.trigger, Trigger::Human { cable: 8, .. }) && event.moved == 8,
                "{label}: {event:?}"
            );
            assert!(
                event.z > 0.35,
                "{label}: cable 8 goes up, from under the arm: {event:?}"
            );
        }
        assert_on_path(&label, &run, "circular");
    }
}

#[test]
fn at_its_limit_a_carriage_holds_the_platform_until_the_operator_steps_back() {
    // Under the predictive rule cable 8 is low when the circular script's arm comes over it:
    // the carriage goes down to its limit, and the platform stands still (once it has
    // stopped: half a second from full speed) for as long as the arm stays too close.
    let run = run("circular", predictive(), RailModelKind::SecondOrder, 0.35);
    let s = &run.summary;
    assert!(s.clearance.cable_human_ticks_below > 0);
    assert!(
        s.events
            .iter()
            .any(|e| e.kind == "cable_human" && e.z == 0.0),
        "cable 8 goes to its limit"
    );
    // Held there, it is reported as such: the operator must step back.
    assert!(
        s.at_limit
            .iter()
            .any(|e| e.kind == "cable_human" && e.moved == 8 && e.z == 0.0 && e.distance < 0.35),
        "{:?}",
        s.at_limit
    );
    let below: Vec<bool> = run
        .ticks
        .iter()
        .map(|t| t.closest_limb.unwrap().1 < 0.35)
        .collect();
    let mut still_ticks = 0;
    for k in 6..run.ticks.len() {
        if below[k - 6..=k].iter().all(|b| *b) {
            assert_eq!(
                run.ticks[k].pose,
                run.ticks[k - 1].pose,
                "t = {} s",
                run.ticks[k].t
            );
            still_ticks += 1;
        }
    }
    assert!(still_ticks > 0);
    assert_eq!(s.tension.infeasible_ticks, 0);
    assert_on_path("predictive", &run, "circular");
}

#[test]
fn while_the_people_are_unknown_a_carriage_moved_for_a_person_stays_where_it_was_sent() {
    use cdpm_core::CableGeometry;
    use cdpm_core::distance::{Capsule, Segment, all_cable_pairs};
    use cdpm_core::human::{Limb, Person, cable_limb_pairs};
    use cdpm_core::predictive::{Carriages, Lookahead};
    use cdpm_core::reconfig::Decision;
    use cdpm_core::simulate::{Rule, TickInput};

    let robot = Robot::load(params("robots/thesis_8cable.yaml")).unwrap();
    let pose = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]);
    let home = robot.home_heights();
    // A hand 0.3 m under cable 8, a third of the way from its carriage: 0.15 m from it.
    let cable_8 = CableGeometry::compute(&robot, &pose, &home).segment(7);
    let under = cable_8.start + (cable_8.end - cable_8.start) / 3.0 - nalgebra::Vector3::z() * 0.3;
    let hand = Person {
        id: "1".into(),
        limbs: vec![Limb {
            name: "right_hand".into(),
            capsule: Capsule {
                axis: Segment {
                    start: under,
                    end: under,
                },
                radius: 0.15,
            },
        }],
    };
    // After the hand sends carriage 8 up, the people are unknown (None), or known and gone.
    let run = |after: Option<&[cdpm_core::human::HumanPair]>| {
        // 0.12 m between cables: home keeps every pair clear at this pose, so the way home
        // is open once the carriage is released.
        let config = PredictiveConfig {
            return_home: true,
            ..PredictiveConfig::new(0.12)
        };
        let mut rule = Rule::new(&robot, &Policy::Predictive(config), 0.35, &home);
        let (mut setpoints, rates) = (home.clone(), vec![0.0; 8]);
        let mut decision = Decision::default();
        let (mut pairs, mut humans) = (Vec::new(), Vec::new());
        let mut raised = 0.0;
        for tick in 0..40 {
            let geometry = CableGeometry::compute(&robot, &pose, &setpoints);
            all_cable_pairs(&geometry, &mut pairs);
            cable_limb_pairs(&geometry, std::slice::from_ref(&hand), &mut humans);
            let input = TickInput {
                t: tick as f64 * 0.1,
                dt: 0.1,
                pairs: &pairs,
                ahead: Lookahead {
                    poses: &[pose],
                    spacing_s: 0.1,
                },
                carriages: Some(Carriages {
                    heights: &setpoints.clone(),
                    rates: &rates,
                }),
                humans: if tick < 20 { Some(&humans) } else { after },
            };
            rule.tick(&robot, &input, &mut setpoints, &mut decision);
            if tick == 19 {
                raised = setpoints[7];
            }
        }
        (raised, setpoints[7])
    };
    let (raised, unknown) = run(None);
    assert!(
        raised > home[7] + 0.2,
        "the hand sends cable 8 up: {raised} m"
    );
    assert_eq!(
        unknown, raised,
        "held where it was sent while the people are unknown"
    );
    let (_, known_gone) = run(Some(&[]));
    assert!(
        known_gone < raised - 0.1,
        "known to be gone: it returns home ({known_gone} m)"
    );
}

#[test]
fn cable_cable_avoidance_goes_on_while_the_platform_holds_for_the_operator() {
    // Thesis 6.4.4–6.4.6: on the random run the arm is below its threshold while pairs of
    // cables come below theirs; those pairs' carriages still move, each judged by the
    // cable–cable threshold.
    let (name, threshold) = RUNS[2];
    for rails in [RailModelKind::Ideal, RailModelKind::SecondOrder] {
        let run = run(name, thesis(), rails, threshold);
        let arm_too_close: Vec<f64> = run
            .ticks
            .iter()
            .filter(|t| t.closest_limb.is_some_and(|(_, d)| d < threshold))
            .map(|t| t.t)
            .collect();
        let meanwhile: Vec<_> = run
            .summary
            .events
            .iter()
            .filter(|e| e.kind == "cable_cable")
            .filter(|e| arm_too_close.iter().any(|t| (t - e.t).abs() < 1e-9))
            .collect();
        assert!(
            !meanwhile.is_empty(),
            "{rails:?}: no cable pair moved meanwhile"
        );
        for event in meanwhile {
            assert!(event.distance < 0.132, "{rails:?}: {event:?}");
        }
    }
}
