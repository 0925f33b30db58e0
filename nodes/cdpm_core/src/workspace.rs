//! Constant-orientation wrench-feasible workspace on a grid (thesis chapter 6, eq. 6-2).
//!
//! Grid points are `min + k·step` on each axis, up to and including `max` (to within 1e-9 of a
//! step). Each point is tested with the robot's carriages at fixed heights: does a tension
//! vector within the limits balance the weight and external wrench? The grid is split into
//! (x, y) columns spread over the cores with rayon; each worker keeps one set of buffers, so
//! nothing is allocated per pose. The verdict is the fast method's margin sign (n = 8).

use nalgebra::{UnitQuaternion, Vector3};
use rayon::prelude::*;

use crate::tension::{Objective, TensionAllocator};
use crate::{Aabb, CableGeometry, Pose, Robot};

/// A grid request that makes no sense.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct GridError {
    /// Parameter name.
    pub field: &'static str,
    /// What is wrong.
    pub reason: String,
}

/// Points tested along each axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Region (world frame, m).
    pub region: Aabb,
    /// Spacing (m).
    pub step: f64,
    /// Points per axis.
    pub counts: [usize; 3],
}

/// Largest grid accepted, so that a typo in the step cannot ask for years of work.
pub const MAX_GRID_POINTS: usize = 2_000_000_000;

impl Grid {
    /// The grid over `region` with spacing `step`.
    pub fn new(region: Aabb, step: f64) -> Result<Self, GridError> {
        if !(step.is_finite() && step > 0.0) {
            return Err(GridError {
                field: "step",
                reason: format!("must be a finite number > 0, got {step}"),
            });
        }
        let mut per_axis = [0.0; 3];
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            let (lo, hi) = (region.min[k], region.max[k]);
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(GridError {
                    field: "box",
                    reason: format!("{axis}: min {lo} must be <= max {hi}, both finite"),
                });
            }
            // Counted in floating point first: a tiny step must not overflow an integer.
            per_axis[k] = ((hi - lo) / step + 1e-9).floor() + 1.0;
        }
        let total: f64 = per_axis.iter().product();
        if total > MAX_GRID_POINTS as f64 {
            return Err(GridError {
                field: "step",
                reason: format!(
                    "{step} m gives {:e} points over the box, more than {MAX_GRID_POINTS}",
                    total
                ),
            });
        }
        Ok(Self {
            region,
            step,
            counts: per_axis.map(|c| c as usize),
        })
    }

    /// Number of grid points.
    pub fn total(&self) -> usize {
        self.counts.iter().product()
    }

    /// The point with indices (i, j, k).
    pub fn point(&self, i: usize, j: usize, k: usize) -> Vector3<f64> {
        self.region.min + Vector3::new(i as f64, j as f64, k as f64) * self.step
    }
}

/// Result of a workspace map.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkspaceMap {
    /// Points tested.
    pub total_points: usize,
    /// Points where the platform is wrench feasible.
    pub feasible_points: usize,
    /// `feasible_points × step³` (m³).
    pub volume_m3: f64,
    /// The feasible points, in x-major order, if asked for.
    pub points: Vec<Vector3<f64>>,
}

/// Maps the wrench-feasible workspace of `robot` with carriages at `heights` and the platform
/// at `orientation`. `report_progress` is called with the number of points finished since its
/// last call (from any worker thread). With `keep_points` the feasible points are returned.
pub fn map_workspace(
    robot: &Robot,
    heights: &[f64],
    orientation: UnitQuaternion<f64>,
    grid: &Grid,
    keep_points: bool,
    report_progress: &(dyn Fn(usize) + Sync),
) -> WorkspaceMap {
    let [nx, ny, nz] = grid.counts;
    let columns: Vec<(usize, Vec<Vector3<f64>>)> = (0..nx * ny)
        .into_par_iter()
        .map_init(
            || {
                (
                    CableGeometry::new(robot),
                    TensionAllocator::new(robot, Objective::MinimumNorm),
                )
            },
            |(geometry, allocator), column| {
                let (i, j) = (column / ny, column % ny);
                let mut feasible = 0;
                let mut points = Vec::new();
                for k in 0..nz {
                    let pose = Pose {
                        position: grid.point(i, j, k),
                        orientation,
                    };
                    geometry.update(robot, &pose, heights);
                    if allocator.is_feasible(&geometry.structure) {
                        feasible += 1;
                        if keep_points {
                            points.push(pose.position);
                        }
                    }
                }
                report_progress(nz);
                (feasible, points)
            },
        )
        .collect();
    let feasible_points = columns.iter().map(|(f, _)| f).sum();
    WorkspaceMap {
        total_points: grid.total(),
        feasible_points,
        volume_m3: crate::round_to_nano(feasible_points as f64 * grid.step.powi(3)),
        points: columns.into_iter().flat_map(|(_, p)| p).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> Aabb {
        Aabb {
            min: Vector3::zeros(),
            max: Vector3::new(1.0, 2.0, 0.5),
        }
    }

    #[test]
    fn grid_includes_both_ends() {
        let g = Grid::new(unit_box(), 0.1).unwrap();
        assert_eq!(g.counts, [11, 21, 6]);
        assert_eq!(g.total(), 11 * 21 * 6);
        assert!((g.point(10, 20, 5) - Vector3::new(1.0, 2.0, 0.5)).norm() < 1e-12);
        // A step that does not divide the box stops before max.
        assert_eq!(Grid::new(unit_box(), 0.3).unwrap().counts, [4, 7, 2]);
    }

    #[test]
    fn bad_grids_are_refused() {
        assert_eq!(Grid::new(unit_box(), 0.0).unwrap_err().field, "step");
        assert_eq!(Grid::new(unit_box(), 1e-9).unwrap_err().field, "step");
        assert_eq!(Grid::new(unit_box(), 1e-300).unwrap_err().field, "step");
        let huge = Aabb {
            min: Vector3::repeat(-1e308),
            max: Vector3::repeat(1e308),
        };
        assert!(Grid::new(huge, 1.0).is_err());
        let mut inverted = unit_box();
        inverted.min.x = 2.0;
        assert_eq!(Grid::new(inverted, 0.1).unwrap_err().field, "box");
    }
}
