//! What one tick of the predictive rule costs against the tick's period, at 10, 100 and 500 Hz:
//! the circular run with second-order carriages, looked at 2 s ahead in poses 0.1 s apart (as
//! the reconfiguration node does at any rate), each tick of the offline run timed. A tick is
//! the rule's decision plus the plant's carriage step and the tension allocation: an upper
//! bound on the decision's own cost. Run: `cargo bench -p cdpm_core --bench decision`; results
//! in docs/performance.md.

use std::time::{Duration, Instant};

use cdpm_core::Robot;
use cdpm_core::carriages::RailModelKind;
use cdpm_core::player::Player;
use cdpm_core::predictive::PredictiveConfig;
use cdpm_core::simulate::{Policy, SimOptions, Simulation};
use cdpm_core::trajectory::{Sample, Trajectory};
use criterion::{Criterion, criterion_group};

fn params(path: &str) -> String {
    format!("{}/../../params/{path}", env!("CARGO_MANIFEST_DIR"))
}

/// The circular trajectory sampled at `rate_hz`, as the trajectory node plays it at that rate.
fn circular_at(rate_hz: f64) -> Trajectory {
    let file = Trajectory::load(params("trajectories/circular.csv")).unwrap();
    let player = Player::new(&file, 2.0);
    let end_s = file.samples[file.samples.len() - 1].t;
    let ticks = (end_s * rate_hz).round() as usize + 1;
    let samples = (0..ticks)
        .map(|k| {
            let t = k as f64 / rate_hz;
            Sample {
                t,
                pose: player.pose_at(cdpm_core::nanos(t)),
            }
        })
        .collect();
    Trajectory { samples }
}

/// The run's policy and options: the predictive rule at 0.132 m, second-order carriages.
fn setup() -> (Policy, SimOptions) {
    let rails = RailModelKind::SecondOrder;
    let policy = Policy::Predictive(PredictiveConfig {
        rails,
        ..PredictiveConfig::new(0.132)
    });
    let options = SimOptions {
        rails,
        lookahead_step_s: Some(0.1),
        ..SimOptions::default()
    };
    (policy, options)
}

/// Each tick's cost over the whole run at `rate_hz`, sorted.
fn tick_costs(robot: &Robot, rate_hz: f64) -> Vec<Duration> {
    let trajectory = circular_at(rate_hz);
    let (policy, options) = setup();
    let mut run = Simulation::new(robot, &trajectory, &policy, &robot.home_heights(), &options);
    let mut costs = Vec::with_capacity(trajectory.samples.len());
    loop {
        let started = Instant::now();
        if run.tick().is_none() {
            break;
        }
        costs.push(started.elapsed());
    }
    let summary = run.finish().summary;
    assert_eq!(summary.clearance.ticks_below_threshold, 0, "{rate_hz} Hz");
    costs.sort();
    costs
}

/// Per-tick percentiles at each rate, against the period. Printed before criterion's results.
fn report_tick_percentiles() {
    let robot = Robot::load(params("robots/thesis_8cable.yaml")).unwrap();
    println!("predictive rule, second-order carriages, circular run: one tick against its period");
    println!("rate | ticks | p50 | p99 | max | p99 / period");
    for rate_hz in [10.0, 100.0, 500.0] {
        let costs = tick_costs(&robot, rate_hz);
        let at = |q: f64| costs[((costs.len() - 1) as f64 * q).round() as usize];
        let period = Duration::from_secs_f64(1.0 / rate_hz);
        println!(
            "{rate_hz} Hz | {} | {:.3} ms | {:.3} ms | {:.3} ms | {:.1} %",
            costs.len(),
            at(0.5).as_secs_f64() * 1e3,
            at(0.99).as_secs_f64() * 1e3,
            costs[costs.len() - 1].as_secs_f64() * 1e3,
            100.0 * at(0.99).as_secs_f64() / period.as_secs_f64()
        );
    }
}

/// The mean cost of a tick at 500 Hz, by criterion: the first second of the run (the wait at
/// the start, the carriages moving, and the platform setting off).
fn ticks_at_500_hz(c: &mut Criterion) {
    let robot = Robot::load(params("robots/thesis_8cable.yaml")).unwrap();
    let trajectory = circular_at(500.0);
    let (policy, options) = setup();
    let mut group = c.benchmark_group("predictive rule, second-order carriages");
    group.sample_size(10);
    group.bench_function("circular run at 500 Hz, first 500 ticks", |b| {
        b.iter(|| {
            let heights = robot.home_heights();
            let mut run = Simulation::new(&robot, &trajectory, &policy, &heights, &options);
            for _ in 0..500 {
                run.tick();
            }
        })
    });
    group.finish();
}

criterion_group!(benches, ticks_at_500_hz);

fn main() {
    report_tick_percentiles();
    benches();
    Criterion::default().configure_from_args().final_summary();
}
