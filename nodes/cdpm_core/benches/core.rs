//! Speed of the per-tick hot paths and of a full workspace map, on the thesis robot.
//! Run: `cargo bench -p cdpm_core --bench core`; results in the README.

use std::hint::black_box;
use std::time::Duration;

use cdpm_core::distance::all_cable_pairs;
use cdpm_core::reconfig::ThesisRuleConfig;
use cdpm_core::simulate::simulate;
use cdpm_core::tension::{Method, Objective, TensionAllocator};
use cdpm_core::trajectory::Trajectory;
use cdpm_core::workspace::{Grid, map_workspace};
use cdpm_core::{CableGeometry, FkOptions, ForwardKinematics, Pose, Robot};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{UnitQuaternion, Vector3};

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
    let mut allocator = TensionAllocator::new(&robot, Objective::MinimumNorm);
    let mut group = c.benchmark_group("tension (feasible pose)");
    group.bench_function("fast: tensions + margin", |b| {
        b.iter(|| {
            allocator
                .solve(black_box(&geometry.structure), Method::Fast)
                .margin
        })
    });
    group.bench_function("fast: verdict only", |b| {
        b.iter(|| allocator.is_feasible(black_box(&geometry.structure)))
    });
    group.bench_function("clarabel QP + margin LP", |b| {
        b.iter(|| {
            allocator
                .solve(black_box(&geometry.structure), Method::Qp)
                .margin
        })
    });
    group.bench_function("clarabel margin LP", |b| {
        b.iter(|| {
            allocator
                .solve(black_box(&geometry.structure), Method::Lp)
                .margin
        })
    });
    group.finish();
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
                ThesisRuleConfig::new(0.132),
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

criterion_group!(benches, per_tick, whole_runs);
criterion_main!(benches);
