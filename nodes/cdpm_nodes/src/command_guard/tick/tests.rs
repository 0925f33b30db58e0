use std::time::Duration;

use cdpm_core::{CableGeometry, Pose};
use cdpm_msgs::cdpm::{RailCommand, WinchCommand};
use cdpm_msgs::std_msgs::{Float64MultiArray, Header};

use super::*;
use crate::test_files::{repo, thesis};

/// A driver's ticks, on the system clock, 0.1 s apart.
fn at(k: i64) -> Time {
    Time::from_nanos(1_766_000_000_250_000_000 + k * 100_000_000)
}

fn guard() -> GuardTick {
    let mut config = GuardConfig::default();
    config.plant.robot_file = repo("params/robots/thesis_8cable.yaml");
    GuardTick::new(thesis(), &config).unwrap()
}

fn lengths_at(x: f64) -> Vec<f64> {
    let pose = Pose::from_xyz_rpy([x, 3.5, 4.0], [0.0; 3]);
    CableGeometry::compute(&thesis(), &pose, &thesis().home_heights()).lengths
}

/// What a position-only driver publishes: its winches at `lengths`, carriages at home.
fn measured(k: i64, lengths: &[f64]) -> JointState {
    JointState {
        header: Header::new(at(k), ""),
        name: crate::joints::joint_names(&thesis()),
        position: [lengths, &thesis().home_heights()].concat(),
        ..JointState::default()
    }
}

/// Tick `k`'s commands, to `lengths` with the carriages at home; the tick's step.
fn command(guard: &mut GuardTick, k: i64, lengths: &[f64], now: Instant) -> Option<GuardStep> {
    let names: Vec<String> = thesis().cables.iter().map(|c| c.name.clone()).collect();
    let rail = RailCommand {
        header: Header::new(at(k), ""),
        name: names.clone(),
        height: thesis().home_heights(),
    };
    let winch = WinchCommand {
        header: Header::new(at(k), ""),
        name: names,
        length: lengths.to_vec(),
        velocity: vec![0.0; lengths.len()],
    };
    assert_eq!(guard.rail(rail, now), None, "the rail command alone");
    let step = guard.winch(winch, now, 0);
    assert_eq!(guard.take_warnings(), Vec::<String>::new());
    step
}

fn sent(step: &GuardStep) -> &[f64] {
    match &step.command {
        Some(HardwareCommand::Forward(Float64MultiArray { data, .. })) => data,
        other => panic!("{other:?}"),
    }
}

#[test]
fn latched_it_holds_where_the_robot_stands_and_once_reset_it_sends_the_commands() {
    let mut guard = guard();
    let now = Instant::now();
    let home = thesis().home_heights();
    guard.state(&measured(0, &lengths_at(3.5)), now).unwrap();
    let latched = command(&mut guard, 0, &lengths_at(3.51), now).unwrap();
    assert!(matches!(
        latched.step.outcome,
        TickOutcome::Stopped(StopCause::Estop(_))
    ));
    assert!(
        latched.step.notice.as_ref().unwrap().hold,
        "said on plant_hold"
    );
    assert_eq!(sent(&latched), [lengths_at(3.5), home.clone()].concat());
    guard.plant().reset_estop(now).unwrap();
    // After the stop, from where it stands; then on to 1 cm further.
    guard.state(&measured(1, &lengths_at(3.5)), now).unwrap();
    let resumed = command(&mut guard, 1, &lengths_at(3.5), now).unwrap();
    assert_eq!(resumed.step.outcome, TickOutcome::Moved);
    guard.state(&measured(2, &lengths_at(3.5)), now).unwrap();
    let moved = command(&mut guard, 2, &lengths_at(3.51), now).unwrap();
    assert_eq!(moved.step.outcome, TickOutcome::Moved);
    assert_eq!(
        sent(&moved),
        [lengths_at(3.51), home].concat(),
        "bit for bit"
    );
}

/// A guard reset, moving: tick 0 commanded from where it stands.
fn running() -> (GuardTick, Instant) {
    let mut guard = guard();
    let now = Instant::now();
    guard.plant().reset_estop(now).unwrap();
    guard.state(&measured(0, &lengths_at(3.5)), now).unwrap();
    let first = command(&mut guard, 0, &lengths_at(3.5), now).unwrap();
    assert_eq!(first.step.outcome, TickOutcome::Moved);
    (guard, now)
}

#[test]
fn a_measured_state_out_of_limits_stops_and_sends_nothing() {
    let (mut guard, now) = running();
    // 5 cm of slack on one cable: the lengths fit no pose.
    let mut slack = lengths_at(3.5);
    slack[0] += 0.05;
    guard.state(&measured(1, &slack), now).unwrap();
    let stopped = command(&mut guard, 1, &lengths_at(3.51), now).unwrap();
    assert_eq!(
        stopped.step.outcome,
        TickOutcome::Stopped(StopCause::StateOutOfLimits)
    );
    assert_eq!(stopped.command, None);
    assert!(
        stopped
            .step
            .status
            .message
            .contains("the lengths fit no pose"),
        "{}",
        stopped.step.status.message
    );
    assert!(stopped.step.notice.as_ref().unwrap().hold);
}

#[test]
fn a_carriage_reported_beyond_its_rail_stops_and_sends_nothing() {
    let (mut guard, now) = running();
    let mut state = measured(1, &lengths_at(3.5));
    state.position[8] = -1.0;
    let steps = guard.state(&state, now).unwrap();
    assert!(steps.is_empty(), "{steps:?}");
    let stopped = command(&mut guard, 1, &lengths_at(3.51), now).unwrap();
    assert_eq!(stopped.command, None);
    assert!(
        stopped.step.status.message.contains("outside z_limits"),
        "{}",
        stopped.step.status.message
    );
}

#[test]
fn an_estop_holds_at_once_without_waiting_for_the_commands() {
    let (mut guard, now) = running();
    guard.state(&measured(1, &lengths_at(3.5)), now).unwrap();
    guard.plant().estop(true, now);
    let held = guard.step_now(now).unwrap();
    assert!(matches!(
        held.step.outcome,
        TickOutcome::Stopped(StopCause::Estop(_))
    ));
    assert_eq!(&sent(&held)[..8], &lengths_at(3.5)[..]);
    assert_eq!(guard.step_now(now), None, "one step a tick");
}

#[test]
fn commands_that_stop_coming_stop_the_robot_at_the_states_that_come() {
    let (mut guard, start) = running();
    let mut outcomes = Vec::new();
    for k in 1..=7 {
        let now = start + Duration::from_millis(100 * k as u64);
        for step in guard.state(&measured(k, &lengths_at(3.5)), now).unwrap() {
            outcomes.push((k, step.step.outcome, step.command.is_some()));
        }
    }
    // A state steps the tick before it: ticks 1–4 re-send tick 0's command (at most 0.5 s
    // old), ticks 5 and 6 stop, holding where the robot stands.
    let ticks = |moved: bool| -> Vec<i64> {
        outcomes
            .iter()
            .filter(|(_, outcome, sent)| *sent && (*outcome == TickOutcome::Moved) == moved)
            .map(|(k, _, _)| k - 1)
            .collect()
    };
    assert_eq!(ticks(true), [1, 2, 3, 4], "{outcomes:?}");
    assert_eq!(ticks(false), [5, 6], "{outcomes:?}");
    assert!(outcomes[4..].iter().all(|(_, outcome, _)| matches!(
        outcome,
        TickOutcome::Stopped(StopCause::LostCommands { .. })
    )));
}

#[test]
fn a_state_not_after_the_newest_is_dropped() {
    let (mut guard, now) = running();
    let error = guard
        .state(&measured(0, &lengths_at(3.5)), now)
        .unwrap_err();
    let newest = crate::stamp::seconds(at(0));
    assert!(
        error.ends_with(&format!("not after the newest ({newest} s): dropped")),
        "{error}"
    );
}

#[test]
fn commands_that_overtake_their_state_wait_for_it() {
    let (mut guard, now) = running();
    // Tick 1's commands, before the driver's state of tick 1 reached the guard.
    assert_eq!(command(&mut guard, 1, &lengths_at(3.51), now), None);
    let steps = guard.state(&measured(1, &lengths_at(3.5)), now).unwrap();
    let [step] = &steps[..] else {
        panic!("tick 1 stepped once its state came: {steps:?}")
    };
    assert_eq!(step.step.outcome, TickOutcome::Moved);
    assert_eq!(&sent(step)[..8], &lengths_at(3.51)[..]);
}
