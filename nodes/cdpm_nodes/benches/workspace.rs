//! The workspace node's map after a carriage move, as its map maker makes it: on one thread
//! (a one-thread pool), the thesis robot's box, the carriages where the circular run's
//! predictive rule leaves them. Each map is the whole job: every grid point's margin, the
//! boundary shell and the `PointCloud2`. Issue 20's budget: the 0.2 m map within 0.1 s and the
//! 0.1 m map within 0.5 s on one core; and a move that comes while the 0.1 m map runs, which
//! gives it up for the move's 0.2 m map.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use cdpm_core::Robot;
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_nodes::workspace::{Job, Resolution, WorkspaceConfig, WorkspaceTick};
use criterion::{Criterion, criterion_group};

/// Where the circular run under the predictive rule leaves the carriages (its summary's
/// `rails.final_z`, rounded to the millimetre).
const MOVED: [f64; 8] = [8.303, 0.5, 8.248, 0.453, 8.263, 0.5, 8.137, 0.351];

fn maps(c: &mut Criterion) {
    let robot = Robot::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../params/robots/thesis_8cable.yaml"
    ))
    .unwrap();
    let tick = WorkspaceTick::new(robot, &WorkspaceConfig::default()).unwrap();
    let one_core = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut group = c.benchmark_group("workspace node, one core");
    group.sample_size(20);
    for (resolution, name) in [
        (
            Resolution::Coarse,
            "map after a move, step 0.2 m (49 248 points)",
        ),
        (
            Resolution::Fine,
            "map after a move, step 0.1 m (383 116 points)",
        ),
    ] {
        let job = Job {
            stamp: Time::default(),
            heights: MOVED.to_vec(),
            resolution,
        };
        group.bench_function(name, |b| {
            b.iter(|| one_core.install(|| tick.map(&job, 0, &|| false).map(|m| m.cloud)))
        });
    }
    // A move while the 0.1 m map runs: the time from the move to its 0.2 m map made, the 0.1 m
    // map given up at its next column (the node's schedule; the move comes 50 ms into it).
    let job = |resolution| Job {
        stamp: Time::default(),
        heights: MOVED.to_vec(),
        resolution,
    };
    let (fine, coarse) = (job(Resolution::Fine), job(Resolution::Coarse));
    group.bench_function(
        "a move 50 ms into the 0.1 m map, to its 0.2 m map made",
        |b| {
            b.iter_custom(|iterations| {
                (0..iterations)
                    .map(|_| {
                        let moot = AtomicBool::new(false);
                        let is_moot = || moot.load(Ordering::Relaxed);
                        std::thread::scope(|scope| {
                            let running =
                                scope.spawn(|| one_core.install(|| tick.map(&fine, 0, &is_moot)));
                            std::thread::sleep(Duration::from_millis(50));
                            let moved = Instant::now();
                            moot.store(true, Ordering::Relaxed);
                            let given_up = running.join().unwrap().is_none();
                            let mapped = one_core.install(|| tick.map(&coarse, 0, &|| false));
                            assert!(given_up && mapped.is_some());
                            moved.elapsed()
                        })
                    })
                    .sum()
            })
        },
    );
    group.finish();
}

criterion_group!(benches, maps);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
}
