//! Speed of the per-tick hot paths and of a full workspace map, on the thesis robot.
//! Run: `cargo bench -p cdpm_core --bench core`; results in the README.

use std::hint::black_box;
use std::time::Duration;

use cdpm_core::distance::all_cable_pairs;
use cdpm_core::reconfig::ThesisRuleConfig;
use cdpm_core::simulate::{Policy, simulate};
use cdpm_core::tension::{Method, Objective, TensionAllocator};
use cdpm_core::trajectory::Trajectory;
use cdpm_core::workspace::{Grid, map_workspace};
use cdpm_core::{CableGeometry, FkOptions, ForwardKinematics, Pose, Robot};
use criterion::{Criterion, Throughput, criterion_group};
use nalgebra::{Matrix6xX, UnitQuaternion, Vector3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

fn params(path: &str) -> String {
    format!("{}/../../params/{path}", env!("CARGO_MANIFEST_DIR"))
}

fn per_tick(c: &mut Criterion) {
    let robot = Robot::load(params("robots/thesis_8cable.yaml")).unwrap();
    let heights = robot.home_heights();
    let pose = Pose::from_xyz_rpy([3.2, 3.9, 4.1], [0.02, -0.03, 0.05]);
    let mut geometry = CableGeometry::new(&robot);
    geometry.update(&robot, &pose, &heights);

    c.bench_function("ik (8 cables, lengths + W)", |b| {
        b.iter(|| geometry.update(&robot, black_box(&pose), &heights))
    });
    let mut pairs = Vec::new();
    c.bench_function("cable-cable distances (28 pairs)", |b| {
        b.iter(|| all_cable_pairs(black_box(&geometry), &mut pairs))
    });
    let lengths = geometry.lengths.clone();
    let mut fk = ForwardKinematics::new(&robot);
    let options = FkOptions::new(&robot);
    let start = Pose {
        position: pose.position + Vector3::new(0.01, -0.01, 0.01),
        orientation: pose.orientation,
    };
    c.bench_function("fk (warm start 1.7 cm off)", |b| {
        b.iter(|| fk.solve(&robot, black_box(&lengths), &heights, &start, &options))
    });
}

/// The poses the tension benchmarks share: the 600 poses of the thesis' three trajectories
/// (carriages at home, all feasible) and 400 random configurations as in the property test
/// (uniform in the box, ±0.2 rad, random carriage heights; mostly infeasible).
fn tension_poses(robot: &Robot) -> Vec<Matrix6xX<f64>> {
    let mut structures = Vec::new();
    for name in ["circular", "sinusoidal", "random"] {
        let trajectory = Trajectory::load(params(&format!("trajectories/{name}.csv"))).unwrap();
        for sample in &trajectory.samples {
            structures
                .push(CableGeometry::compute(robot, &sample.pose, &robot.home_heights()).structure);
        }
    }
    let mut rng = StdRng::seed_from_u64(7);
    let b = robot.workspace_box;
    for _ in 0..400 {
        let position = [0, 1, 2].map(|k| rng.random_range(b.min[k]..=b.max[k]));
        let rpy = [0; 3].map(|_| rng.random_range(-0.2..=0.2));
        let mut heights = robot.home_heights();
        for rail in &robot.rails {
            heights[rail.cables[1]] = rng.random_range(5.1..=10.0);
            heights[rail.cables[0]] = rng.random_range(0.0..=4.9);
        }
        let pose = Pose::from_xyz_rpy(position, rpy);
        structures.push(CableGeometry::compute(robot, &pose, &heights).structure);
    }
    structures
}

fn tension(c: &mut Criterion) {
    let robot = Robot::load(params("robots/thesis_8cable.yaml")).unwrap();
    let poses = tension_poses(&robot);
    let mut allocator = TensionAllocator::new(&robot, Objective::MinimumNorm);
    let mut group = c.benchmark_group("tension, 1000 poses");
    group.throughput(Throughput::Elements(poses.len() as u64));
    let mut run = |name: &str, method: Option<Method>| {
        group.bench_function(name, |b| {
            b.iter(|| {
                poses
                    .iter()
                    .map(|w| match method {
                        Some(m) => allocator.solve(black_box(w), m).margin,
                        None => f64::from(u8::from(allocator.is_feasible(black_box(w)))),
                    })
                    .sum::<f64>()
            })
        });
    };
    run("fast: tensions + margin", Some(Method::Fast));
    run("fast: verdict only", None);
    run("clarabel: QP + margin LP", Some(Method::Qp));
    run("clarabel: margin LP", Some(Method::Lp));
    group.finish();
}

/// Per-pose latency percentiles over the shared pose set: each pose solved `repeats` times,
/// its mean taken, then the distribution over poses. Printed before criterion's own results.
fn report_tension_percentiles() {
    let robot = Robot::load(params("robots/thesis_8cable.yaml")).unwrap();
    let poses = tension_poses(&robot);
    let mut allocator = TensionAllocator::new(&robot, Objective::MinimumNorm);
    let mut percentiles = |method: Method, repeats: u32| {
        let mut per_pose: Vec<f64> = poses
            .iter()
            .map(|w| {
                let started = std::time::Instant::now();
                for _ in 0..repeats {
                    black_box(allocator.solve(black_box(w), method).margin);
                }
                started.elapsed().as_secs_f64() / f64::from(repeats)
            })
            .collect();
        per_pose.sort_by(f64::total_cmp);
        let at = |q: f64| per_pose[((per_pose.len() - 1) as f64 * q).round() as usize] * 1e6;
        (at(0.5), at(0.9), at(0.99))
    };
    let fast = percentiles(Method::Fast, 200);
    let qp = percentiles(Method::Qp, 10);
    println!(
        "tension per pose over {} poses (µs, p50 / p90 / p99): fast {:.2} / {:.2} / {:.2}; \
         clarabel QP + LP {:.1} / {:.1} / {:.1}; p50 ratio {:.0}x",
        poses.len(),
        fast.0,
        fast.1,
        fast.2,
        qp.0,
        qp.1,
        qp.2,
        qp.0 / fast.0
    );
}

fn whole_runs(c: &mut Criterion) {
    let robot = Robot::load(params("robots/thesis_8cable.yaml")).unwrap();
    let mut group = c.benchmark_group("whole runs");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10));
    let trajectory = Trajectory::load(params("trajectories/circular.csv")).unwrap();
    group.bench_function("simulate circular (200 ticks, thesis rule)", |b| {
        b.iter(|| {
            simulate(
                &robot,
                &trajectory,
                &Policy::Thesis(ThesisRuleConfig::new(0.132)),
                &robot.home_heights(),
            )
        })
    });
    let grid = Grid::new(robot.workspace_box, 0.1).unwrap();
    group.bench_function(
        "workspace map, thesis box, step 0.1 m (383 116 points)",
        |b| {
            b.iter(|| {
                map_workspace(
                    &robot,
                    &robot.home_heights(),
                    UnitQuaternion::identity(),
                    &grid,
                    false,
                    &|_| {},
                )
                .feasible_points
            })
        },
    );
    group.finish();
}

criterion_group!(benches, per_tick, tension, whole_runs);

fn main() {
    report_tension_percentiles();
    benches();
    Criterion::default().configure_from_args().final_summary();
}
