use super::*;
use crate::Reconfigure;
use crate::test_files::{repo, thesis};
use std::time::Duration;

/// A realtime run's first tick, on the system clock.
const START: Time = Time {
    sec: 1_766_000_000,
    nanosec: 250_000_000,
};

fn realtime() -> PlantConfig {
    PlantConfig {
        robot_file: repo("params/robots/thesis_8cable.yaml"),
        mode: PlantMode::Realtime,
        ..PlantConfig::default()
    }
}

/// The plant of `config` from `start`, its e-stop reset (it starts latched).
fn reset(config: &PlantConfig, start: Time) -> PlantTick {
    let mut tick = PlantTick::new(thesis(), config, start).unwrap();
    tick.reset_estop(Instant::now()).unwrap();
    tick
}

/// A rail command for the thesis robot's carriages, stamped `stamp`.
fn rail_command(stamp: Time, height: Vec<f64>) -> RailCommand {
    RailCommand {
        header: Header::new(stamp, ""),
        name: thesis().cables.iter().map(|c| c.name.clone()).collect(),
        height,
    }
}

/// A winch command for the thesis robot's cables, stamped `stamp`, every rate zero.
fn winch_command(stamp: Time, length: Vec<f64>) -> WinchCommand {
    WinchCommand {
        header: Header::new(stamp, ""),
        name: thesis().cables.iter().map(|c| c.name.clone()).collect(),
        velocity: vec![0.0; length.len()],
        length,
    }
}

/// The lengths of `state`, the plant's joints (the cables' come first).
fn cable_lengths(state: &JointState) -> Vec<f64> {
    state.position[..thesis().cable_count()].to_vec()
}

/// Tick 0's commands, to stand where the plant is.
fn stand_still(tick: &mut PlantTick, arrived: Instant) {
    let (_, state) = tick.outputs();
    tick.rail(rail_command(tick.stamp(), thesis().home_heights()))
        .unwrap();
    tick.winch(
        winch_command(tick.stamp(), cable_lengths(&state)),
        arrived,
        0,
    )
    .unwrap();
}

#[test]
fn commands_older_than_the_live_timeout_stop_the_plant_and_say_so() {
    let start = Instant::now();
    let mut tick = reset(&realtime(), START);
    stand_still(&mut tick, start);
    assert_eq!(
        tick.step(start, tick.next_on_schedule()).outcome,
        TickOutcome::Moved
    );
    let late = tick.step(start + Duration::from_millis(600), tick.next_on_schedule());
    assert!(
        matches!(late.outcome, TickOutcome::Stopped(StopCause::LostCommands { age_s }) if age_s > 0.5),
        "{late:?}"
    );
    assert_eq!(late.notice.unwrap().reason, late.outcome.to_string());
    assert_eq!(late.status.level, Level::Error);

    // The same, with command_timeout_s raised to 1 s while running: it moves on.
    let mut tick = reset(&realtime(), START);
    tick.reconfigure(&PlantConfig {
        command_timeout_s: 1.0,
        ..realtime()
    });
    stand_still(&mut tick, start);
    assert_eq!(
        tick.step(start, tick.next_on_schedule()).outcome,
        TickOutcome::Moved
    );
    let late = tick.step(start + Duration::from_millis(600), tick.next_on_schedule());
    assert_eq!(late.outcome, TickOutcome::Moved, "{late:?}");
}

#[test]
fn an_estop_stops_the_plant_and_a_lockstep_tick_waits_for_both_commands() {
    let now = Instant::now();
    let lockstep = PlantConfig {
        mode: PlantMode::Lockstep,
        ..realtime()
    };
    let mut tick = reset(&lockstep, Time::default());
    assert!(!tick.ready());
    assert_eq!(tick.missing(), ["winch_cmd", "rail_cmd"]);
    stand_still(&mut tick, now);
    assert!(tick.ready() && tick.missing().is_empty());
    tick.estop(true, now);
    let stopped = tick.step(now, tick.next_on_schedule());
    assert_eq!(
        stopped.outcome,
        TickOutcome::Stopped(StopCause::Estop(Latched::Pressed))
    );
    assert_eq!(stopped.notice.unwrap().reason, "stopped: estop");
    assert_eq!(tick.stamp(), Time::from_nanos(100_000_000), "on to tick 1");
    assert!(!tick.ready(), "tick 1's commands have not come");
}

/// The plant starts latched, an e-stop latches until a reset, and a false alone releases
/// nothing; a reset while the e-stop is still true is refused.
#[test]
fn the_estop_latches_from_the_start_until_reset() {
    let now = Instant::now();
    let mut tick = PlantTick::new(thesis(), &realtime(), START).unwrap();
    stand_still(&mut tick, now);
    let first = tick.step(now, tick.next_on_schedule());
    assert_eq!(
        first.outcome,
        TickOutcome::Stopped(StopCause::Estop(Latched::NotReset))
    );
    assert_eq!(
        first.notice.unwrap().reason,
        "stopped: estop: not reset since the plant started"
    );
    tick.estop(false, now);
    stand_still(&mut tick, now);
    assert!(matches!(
        tick.step(now, tick.next_on_schedule()).outcome,
        TickOutcome::Stopped(StopCause::Estop(Latched::NotReset))
    ));
    tick.reset_estop(now).unwrap();
    stand_still(&mut tick, now);
    assert_eq!(
        tick.step(now, tick.next_on_schedule()).outcome,
        TickOutcome::Moved
    );
    tick.estop(true, now);
    assert!(
        tick.reset_estop(now)
            .unwrap_err()
            .starts_with("estop is still true")
    );
    for _ in 0..3 {
        stand_still(&mut tick, now);
        let held = tick.step(now, tick.next_on_schedule());
        assert_eq!(
            held.outcome,
            TickOutcome::Stopped(StopCause::Estop(Latched::Pressed))
        );
        tick.estop(false, now);
    }
    tick.reset_estop(now).unwrap();
    stand_still(&mut tick, now);
    assert_eq!(
        tick.step(now, tick.next_on_schedule()).outcome,
        TickOutcome::Moved
    );
}

/// Lengths for the platform at `position`, the carriages at home.
fn lengths_at(position: [f64; 3]) -> Vec<f64> {
    let robot = thesis();
    let mut geometry = cdpm_core::CableGeometry::new(&robot);
    let pose = cdpm_core::Pose::from_xyz_rpy(position, [0.0; 3]);
    geometry.update(&robot, &pose, &robot.home_heights());
    geometry.lengths.clone()
}

/// The largest winch travel of a tick ending at `next` that commands the platform 2 m
/// along x, from rest at the start.
fn winch_travel_until(next: Time) -> f64 {
    let mut tick = reset(&realtime(), START);
    let now = Instant::now();
    let (_, before) = tick.outputs();
    let far = lengths_at([5.0, 3.5, 4.0]);
    tick.rail(rail_command(tick.stamp(), thesis().home_heights()))
        .unwrap();
    tick.winch(winch_command(tick.stamp(), far), now, 0)
        .unwrap();
    assert_eq!(tick.step(now, next).outcome, TickOutcome::Moved);
    assert_eq!(tick.stamp(), next, "on to the tick stamped `next`");
    let (_, after) = tick.outputs();
    (0..8)
        .map(|i| (after.position[i] - before.position[i]).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_realtime_tick_integrates_the_time_until_the_next_tick_started() {
    // The move needs more winch travel than a tick allows at 5 m/s, even a late one.
    let needed = (0..8)
        .map(|i| (lengths_at([5.0, 3.5, 4.0])[i] - lengths_at([3.0, 3.5, 4.0])[i]).abs())
        .fold(0.0, f64::max);
    assert!(needed > 0.8, "{needed}");
    let on_time = Time::from_nanos(START.to_nanos() + 100_000_000);
    let late = Time::from_nanos(START.to_nanos() + 150_000_000);
    // At 5 m/s: at most 0.5 m in a tick on time; in a late one, more than a period
    // allows, up to 0.75 m in the 0.15 s that really passed.
    let on_time = winch_travel_until(on_time);
    let late = winch_travel_until(late);
    assert!(
        on_time <= 0.5 * (1.0 + 1e-9) && on_time > 0.4,
        "{on_time} m"
    );
    assert!(late <= 0.75 * (1.0 + 1e-9) && late > 0.6, "{late} m");
}

#[test]
fn an_estop_before_any_command_says_the_platform_stands_at_the_first_tick() {
    let mut tick = reset(&realtime(), START);
    assert_eq!(tick.stamp(), START);
    let (clock, state) = tick.outputs();
    assert_eq!((clock.clock, state.header.stamp), (START, START));
    let now = Instant::now();
    tick.estop(true, now);
    let first = tick.step(now, tick.next_on_schedule()).notice.unwrap();
    assert!(first.hold);
    assert_eq!(
        first.header.stamp, START,
        "not time zero: the run's first tick"
    );
}

/// Five ticks of second-order carriages climbing 3 cm with the lengths held, from `start`.
fn climbing_from(start: Time) -> Vec<Vec<f64>> {
    let config = PlantConfig {
        rail_model: cdpm_core::carriages::RailModelKind::SecondOrder,
        ..realtime()
    };
    let mut tick = reset(&config, start);
    let now = Instant::now();
    let mut states = Vec::new();
    for _ in 0..5 {
        let (_, state) = tick.outputs();
        let height = thesis().home_heights().iter().map(|z| z + 0.03).collect();
        tick.rail(rail_command(tick.stamp(), height)).unwrap();
        let command = winch_command(tick.stamp(), cable_lengths(&state));
        tick.winch(command, now, 0).unwrap();
        assert_eq!(
            tick.step(now, tick.next_on_schedule()).outcome,
            TickOutcome::Moved
        );
        states.push([state.position, state.velocity].concat());
    }
    states
}

#[test]
fn on_the_system_clock_the_plant_moves_exactly_as_from_time_zero() {
    assert_eq!(climbing_from(START), climbing_from(Time::default()));
}

fn value<'a>(step: &'a PlantStep, key: &str) -> &'a str {
    let found = step.status.values.iter().find(|v| v.key == key);
    &found.unwrap_or_else(|| panic!("no {key}")).value
}

#[test]
fn rail_set_points_outside_the_carriage_limits_refuse_their_tick() {
    let lockstep = PlantConfig {
        mode: PlantMode::Lockstep,
        ..realtime()
    };
    let home = thesis().home_heights();
    let too_high = home.iter().map(|z| z + 100.0).collect::<Vec<_>>();
    let mut nan = home.clone();
    nan[3] = f64::NAN;
    for heights in [too_high, nan] {
        let mut tick = reset(&lockstep, Time::default());
        let (_, before) = tick.outputs();
        let error = tick.rail(rail_command(tick.stamp(), heights)).unwrap_err();
        assert!(error.contains("z_limits"), "{error}");
        // The legitimate-looking winch command of that tick does not make it move.
        let command = winch_command(tick.stamp(), cable_lengths(&before));
        tick.winch(command, Instant::now(), 0).unwrap();
        assert!(tick.ready(), "a refused tick does not stall a lockstep run");
        let step = tick.step(Instant::now(), tick.next_on_schedule());
        assert_eq!(step.outcome, TickOutcome::Refused(Refusal::RailSetpoints));
        assert_eq!(value(&step, "refused_rail_setpoints"), "1");
        assert_eq!(tick.outputs().1.position, before.position, "nothing moved");
    }
}

#[test]
fn a_second_different_command_for_a_tick_refuses_it_and_replaces_nothing() {
    let now = Instant::now();
    let mut tick = reset(&realtime(), START);
    stand_still(&mut tick, now);
    let (_, before) = tick.outputs();
    let forged = winch_command(tick.stamp(), lengths_at([5.0, 3.5, 4.0]));
    let error = tick.winch(forged, now, 0).unwrap_err();
    assert!(error.contains("second, different winch_cmd"), "{error}");
    let step = tick.step(now, tick.next_on_schedule());
    assert_eq!(
        step.outcome,
        TickOutcome::Refused(Refusal::Contested { topic: "winch_cmd" })
    );
    assert_eq!(value(&step, "refused_contested"), "1");
    assert_eq!(tick.outputs().1.position, before.position, "nothing moved");
    // The same command again (a replay) is not a second writer.
    let mut tick = reset(&realtime(), START);
    stand_still(&mut tick, now);
    stand_still(&mut tick, now);
    assert_eq!(
        tick.step(now, tick.next_on_schedule()).outcome,
        TickOutcome::Moved
    );
    assert_eq!(Refusal::Contested { topic: "rail_cmd" }.kind(), "contested");
}

/// The interlock's hold, the last lengths again, keeps the carriages where they are even
/// when the tick's rail command moves them: otherwise the platform would move on fixed cables.
#[test]
fn a_command_that_holds_every_winch_holds_the_carriages_too() {
    let now = Instant::now();
    let mut tick = reset(&realtime(), START);
    stand_still(&mut tick, now);
    assert_eq!(
        tick.step(now, tick.next_on_schedule()).outcome,
        TickOutcome::Moved
    );
    let (_, before) = tick.outputs();
    let mut raised = thesis().home_heights();
    raised[0] += 0.05;
    tick.rail(rail_command(tick.stamp(), raised)).unwrap();
    tick.winch(winch_command(tick.stamp(), cable_lengths(&before)), now, 0)
        .unwrap();
    assert_eq!(
        tick.step(now, tick.next_on_schedule()).outcome,
        TickOutcome::Moved
    );
    let (_, after) = tick.outputs();
    assert_eq!(
        after.position, before.position,
        "no winch and no carriage moved"
    );
}

/// Winch commands with a NaN, a negative or a huge length, or a rate beyond `winch_max_speed`,
/// refuse their tick, which a lockstep plant does not wait for: nothing moves, and the reason
/// names the field.
#[test]
fn winch_commands_beyond_the_winches_limits_refuse_their_tick() {
    let lockstep = PlantConfig {
        mode: PlantMode::Lockstep,
        ..realtime()
    };
    let now = Instant::now();
    let cases: [(usize, f64, f64, &str); 4] = [
        (
            3,
            f64::NAN,
            0.0,
            "length[3] = NaN m is not a finite, positive length",
        ),
        (
            0,
            -1.0,
            0.0,
            "length[0] = -1 m is not a finite, positive length",
        ),
        (5, f64::INFINITY, 0.0, "length[5] = inf m"),
        (
            2,
            0.0,
            7.5,
            "velocity[2] = 7.5 m/s is beyond winch_max_speed (5 m/s)",
        ),
    ];
    for (i, length, rate, reason) in cases {
        let mut tick = reset(&lockstep, Time::default());
        let (_, before) = tick.outputs();
        tick.rail(rail_command(tick.stamp(), thesis().home_heights()))
            .unwrap();
        let mut command = winch_command(tick.stamp(), cable_lengths(&before));
        if length != 0.0 {
            command.length[i] = length;
        }
        command.velocity[i] = rate;
        let error = tick.winch(command, now, 0).unwrap_err();
        assert!(error.contains(reason), "{error}");
        assert!(
            tick.ready(),
            "{reason}: a lockstep tick does not wait for a refused command"
        );
        let step = tick.step(now, tick.next_on_schedule());
        assert_eq!(
            step.outcome,
            TickOutcome::Refused(Refusal::WinchCommand),
            "{reason}"
        );
        assert_eq!(value(&step, "refused_winch_command"), "1");
        assert_eq!(
            tick.outputs().1.position,
            before.position,
            "{reason}: nothing moved"
        );
    }
}

/// A `rail_cmd` stamped after the current tick is dropped: kept, it would take that later
/// tick's place and make its real command look like a second writer's.
#[test]
fn a_rail_command_from_the_future_is_dropped() {
    let mut tick = reset(&realtime(), START);
    let later = Time::from_nanos(START.to_nanos() + 1_000_000_000);
    let error = tick
        .rail(rail_command(later, thesis().home_heights()))
        .unwrap_err();
    assert!(error.contains("after the current tick"), "{error}");
    assert_eq!(tick.missing(), ["winch_cmd", "rail_cmd"]);
}

/// Refusals of old ticks are not kept: a flood of bad commands stamped with old ticks cannot
/// push out the current tick's refusal (a second writer's command would then be carried out).
#[test]
fn a_flood_of_old_bad_commands_does_not_undo_the_current_ticks_refusal() {
    let now = Instant::now();
    let mut tick = reset(&realtime(), START);
    stand_still(&mut tick, now);
    assert_eq!(
        tick.step(now, tick.next_on_schedule()).outcome,
        TickOutcome::Moved
    );
    stand_still(&mut tick, now);
    let (_, state) = tick.outputs();
    let longer = cable_lengths(&state).iter().map(|l| l + 0.3).collect();
    let forged = winch_command(tick.stamp(), longer);
    assert!(tick.winch(forged, now, 0).is_err(), "a second writer");
    for k in 1..40 {
        let old = Time::from_nanos(tick.stamp().to_nanos() - k * 1_000_000);
        assert!(tick.rail(rail_command(old, vec![50.0; 8])).is_err());
    }
    assert_eq!(
        tick.step(now, tick.next_on_schedule()).outcome,
        TickOutcome::Refused(Refusal::Contested { topic: "winch_cmd" })
    );
}
