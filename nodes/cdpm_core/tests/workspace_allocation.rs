//! A workspace map allocates per (x, y) column and per worker, never per pose: on one worker
//! thread, a grid with 200 points per column allocates exactly as often as one with 1.
//! Alone in its test binary so that the global allocation count sees nothing else.

// A global allocator cannot be written without `unsafe`; it only forwards to the system
// allocator and counts.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use cdpm_core::workspace::{Grid, map_workspace};
use cdpm_core::{Aabb, Robot};
use nalgebra::{UnitQuaternion, Vector3};

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

struct Counting;

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

#[test]
fn workspace_map_allocates_nothing_per_pose() {
    let robot = Robot::load(format!(
        "{}/../../params/robots/thesis_8cable.yaml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let heights = robot.home_heights();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    // 20 × 20 columns over the middle of the box; 1 or 200 points per column.
    let grid = |z_points: usize| {
        let step = 0.01;
        let region = Aabb {
            min: Vector3::new(3.0, 3.0, 3.0),
            max: Vector3::new(3.19, 3.19, 3.0 + step * (z_points - 1) as f64),
        };
        Grid::new(region, step).unwrap()
    };
    let allocations_for = |g: &Grid| {
        pool.install(|| {
            let before = ALLOCATIONS.load(Ordering::Relaxed);
            let map = map_workspace(
                &robot,
                &heights,
                UnitQuaternion::identity(),
                g,
                false,
                &|_| {},
            );
            (ALLOCATIONS.load(Ordering::Relaxed) - before, map)
        })
    };
    let (few, short) = allocations_for(&grid(1));
    let (many, tall) = allocations_for(&grid(200));
    assert_eq!(short.total_points, 400);
    assert_eq!(tall.total_points, 400 * 200);
    // The centre of the thesis box is feasible: the work per pose was really done.
    assert_eq!(tall.feasible_points, tall.total_points);
    assert_eq!(
        many,
        few,
        "{} more allocations for {} more poses",
        many - few,
        400 * 199
    );
}
