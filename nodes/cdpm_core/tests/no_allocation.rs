//! The per-tick hot paths allocate nothing once their buffers exist: inverse kinematics, all
//! pair distances, forward kinematics, a reconfiguration decision, a tension allocation, the
//! plant's step and the controllers' carriage prediction. Proven with a counting
//! global allocator; the count is per thread, so tests running in parallel do not disturb it.

// A global allocator cannot be written without `unsafe`; it only forwards to the system
// allocator and counts.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use cdpm_core::carriages::{CarriagePrediction, RailModel, RailModelKind};
use cdpm_core::distance::{CablePairs, all_cable_pairs};
use cdpm_core::plant::{CarriageMotion, Plant};
use cdpm_core::reconfig::{Decision, ThesisRule, ThesisRuleConfig};
use cdpm_core::tension::{Method, Objective, TensionAllocator};
use cdpm_core::{CableGeometry, FkOptions, ForwardKinematics, Pose, Robot};

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

struct Counting;

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

#[test]
fn the_counter_sees_allocations() {
    assert_eq!(
        allocations_during(|| drop(std::hint::black_box(vec![1u8]))),
        1
    );
}

#[test]
fn hot_paths_do_not_allocate() {
    let robot = Robot::load(format!(
        "{}/../../params/robots/thesis_8cable.yaml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let mut heights = robot.home_heights();
    let mut geometry = CableGeometry::new(&robot);
    let mut pairs = Vec::new();
    let mut fk = ForwardKinematics::new(&robot);
    let options = FkOptions::new(&robot);
    let mut rule = ThesisRule::new(&robot, ThesisRuleConfig::new(0.132));
    let mut decision = Decision::default();
    let mut allocator = TensionAllocator::new(&robot, Objective::MinimumNorm);
    // Warm-up: buffers reach their working size.
    let first = Pose::from_xyz_rpy([3.0, 3.5, 4.0], [0.0; 3]);
    geometry.update(&robot, &first, &heights);
    all_cable_pairs(&geometry, &mut pairs);
    rule.decide(&robot, 0.0, &pairs, &mut heights, &mut decision);
    assert!(
        !decision.actions.is_empty(),
        "the warm-up pose must trigger moves"
    );

    let pose = Pose::from_xyz_rpy([3.01, 3.599, 4.0], [0.02, -0.01, 0.05]);
    let fk_heights = heights.clone();
    let lengths = CableGeometry::compute(&robot, &pose, &fk_heights).lengths;
    let mut solution = None;
    let mut feasible = (false, false);
    let count = allocations_during(|| {
        geometry.update(&robot, &pose, &heights);
        all_cable_pairs(&geometry, &mut pairs);
        rule.decide(&robot, 0.1, &pairs, &mut heights, &mut decision);
        solution = Some(fk.solve(&robot, &lengths, &fk_heights, &first, &options));
        feasible = (
            allocator.solve(&geometry.structure, Method::Fast).feasible,
            allocator.is_feasible(&geometry.structure),
        );
    });
    assert_eq!(count, 0);
    assert_eq!(feasible, (true, true));
    assert!(solution.unwrap().converged);
}

/// A tick of the simulated robot with second-order carriages, and the prediction the
/// controllers make of it: after the first tick, nothing allocates.
#[test]
fn the_plant_step_and_the_carriage_prediction_do_not_allocate() {
    let robot = Robot::load(format!(
        "{}/../../params/robots/thesis_8cable.yaml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let model = RailModel::of(RailModelKind::SecondOrder, &robot);
    let start = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]);
    let mut plant = Plant::new(&robot, model, start, &robot.home_heights()).unwrap();
    let mut prediction = CarriagePrediction::new(&robot, model, 0.1);
    let mut monitor = CablePairs::new(&robot);
    let mut geometry = CableGeometry::new(&robot);
    let mut setpoints = robot.home_heights();
    setpoints[0] += 0.3;
    let mut tick = |k: u32| {
        let pose = Pose::from_xyz_rpy([3.5 + 0.01 * f64::from(k), 3.5, 4.0], [0.0; 3]);
        let state = plant.state();
        let heights = prediction.after(&robot, &state.heights, &state.height_rates, &setpoints);
        geometry.update(&robot, &pose, heights);
        let closest = monitor.at(&robot, &pose, heights)[0].closest.distance;
        let stepped = plant.step(0.1, &geometry.lengths, CarriageMotion::Follow(&setpoints));
        (stepped, closest)
    };
    assert!(tick(1).0.is_ok(), "warm-up");
    let mut outcomes = Vec::with_capacity(5);
    let count = allocations_during(|| {
        for k in 2..7 {
            outcomes.push(tick(k));
        }
    });
    assert_eq!(count, 0);
    assert!(
        outcomes
            .iter()
            .all(|(stepped, closest)| stepped.is_ok() && *closest > 0.0)
    );
}
