//! Thesis chapter 6: the constant-orientation wrench-feasible workspace, and how the circular
//! run's reconfiguration (cables 1, 3, 5, 7 raised to 8.3 m) changes it (thesis 6.4.1).

use cdpm_core::tension::{Method, Objective, TensionAllocator};
use cdpm_core::trajectory::Trajectory;
use cdpm_core::workspace::{Grid, map_workspace};
use cdpm_core::{CableGeometry, Pose, Robot};
use nalgebra::UnitQuaternion;

fn thesis() -> Robot {
    Robot::load(format!(
        "{}/../../params/robots/thesis_8cable.yaml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

const AFTER_CIRCULAR_RUN: [f64; 8] = [8.3, 0.5, 8.3, 0.5, 8.3, 0.5, 8.3, 0.5];

#[test]
fn workspace_grows_after_the_circular_runs_reconfiguration() {
    let robot = thesis();
    let grid = Grid::new(robot.workspace_box, 0.1).unwrap();
    assert_eq!(grid.counts, [71, 71, 76]);
    let level = UnitQuaternion::identity();
    let before = map_workspace(&robot, &robot.home_heights(), level, &grid, false, &|_| {});
    let after = map_workspace(&robot, &AFTER_CIRCULAR_RUN, level, &grid, false, &|_| {});
    eprintln!(
        "step 0.1 m: before {} points = {:.3} m³, after {} points = {:.3} m³",
        before.feasible_points, before.volume_m3, after.feasible_points, after.volume_m3
    );
    assert_eq!(before.total_points, 71 * 71 * 76);
    assert!(before.feasible_points > 0);
    assert!(after.volume_m3 > before.volume_m3);
    assert!((before.volume_m3 - before.feasible_points as f64 * 1e-3).abs() < 1e-9);
    // The circular run stays wrench feasible with either carriage set: the reconfiguration
    // never takes a commanded pose out of the workspace.
    let trajectory = Trajectory::load(format!(
        "{}/../../params/trajectories/circular.csv",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let mut allocator = TensionAllocator::new(&robot, Objective::MinimumNorm);
    let mut geometry = CableGeometry::new(&robot);
    for heights in [robot.home_heights(), AFTER_CIRCULAR_RUN.to_vec()] {
        for sample in &trajectory.samples {
            geometry.update(&robot, &sample.pose, &heights);
            assert!(
                allocator.is_feasible(&geometry.structure),
                "t = {}",
                sample.t
            );
        }
    }
}

#[test]
fn fast_map_agrees_with_the_lp_point_by_point() {
    let robot = thesis();
    let grid = Grid::new(robot.workspace_box, 0.25).unwrap();
    let orientation = UnitQuaternion::from_euler_angles(0.05, -0.05, 0.1);
    let map = map_workspace(
        &robot,
        &robot.home_heights(),
        orientation,
        &grid,
        true,
        &|_| {},
    );
    assert_eq!(map.points.len(), map.feasible_points);
    let mut allocator = TensionAllocator::new(&robot, Objective::MinimumNorm);
    let mut geometry = CableGeometry::new(&robot);
    let mut by_lp = 0;
    let [nx, ny, nz] = grid.counts;
    for i in 0..nx {
        for j in 0..ny {
            for k in 0..nz {
                let pose = Pose {
                    position: grid.point(i, j, k),
                    orientation,
                };
                geometry.update(&robot, &pose, &robot.home_heights());
                let lp = allocator.solve(&geometry.structure, Method::Lp);
                let in_map = map.points.iter().any(|p| (p - pose.position).norm() < 1e-9);
                if lp.margin.abs() > 1e-6 {
                    assert_eq!(in_map, lp.feasible, "at {:?}", pose.position);
                }
                by_lp += usize::from(lp.feasible);
            }
        }
    }
    assert!(by_lp > 0);
    assert!(by_lp.abs_diff(map.feasible_points) <= 2);
}

#[test]
fn progress_reports_every_point_once() {
    let robot = thesis();
    let grid = Grid::new(robot.workspace_box, 0.5).unwrap();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let map = map_workspace(
        &robot,
        &robot.home_heights(),
        UnitQuaternion::identity(),
        &grid,
        false,
        &|n| {
            done.fetch_add(n, std::sync::atomic::Ordering::Relaxed);
        },
    );
    assert_eq!(done.into_inner(), map.total_points);
}
