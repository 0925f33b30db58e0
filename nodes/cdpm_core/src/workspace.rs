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

/// Grid spacing of a run summary's workspace volumes, and of `cdpm_workspace`'s fine map by
/// default, m.
pub const SUMMARY_STEP_M: f64 = 0.1;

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
    let nz = grid.counts[2];
    let never = || false;
    let columns = map_columns(
        robot,
        heights,
        orientation,
        grid,
        &never,
        |(i, j), margins| {
            let feasible = (0..nz).filter(|&k| margins[k] >= 0.0);
            let points = if keep_points {
                feasible.clone().map(|k| grid.point(i, j, k)).collect()
            } else {
                Vec::new()
            };
            report_progress(nz);
            (feasible.count(), points)
        },
    )
    .unwrap_or_default();
    let feasible_points = columns.iter().map(|(f, _)| f).sum();
    WorkspaceMap {
        total_points: grid.total(),
        feasible_points,
        volume_m3: volume_m3(feasible_points, grid.step),
        points: columns.into_iter().flat_map(|(_, p)| p).collect(),
    }
}

/// Every grid point's tension margin, for the boundary of the feasible set.
#[derive(Debug, Clone, PartialEq)]
pub struct MarginMap {
    /// The grid mapped.
    pub grid: Grid,
    /// Per point, x-major (index `(i·ny + j)·nz + k`): the margin (N) where the platform is
    /// wrench feasible, a negative number elsewhere.
    margins: Vec<f32>,
}

/// A point of the boundary shell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShellPoint {
    /// World frame (m).
    pub position: Vector3<f64>,
    /// Its tension margin (N).
    pub margin_n: f64,
}

/// Maps every point's margin as [`map_workspace`] maps its verdict (the same verdicts).
pub fn map_margins(
    robot: &Robot,
    heights: &[f64],
    orientation: UnitQuaternion<f64>,
    grid: &Grid,
) -> MarginMap {
    let never = || false;
    let map = map_margins_unless(robot, heights, orientation, grid, &never);
    // Never stopped, so always made.
    map.unwrap_or(MarginMap {
        grid: *grid,
        margins: Vec::new(),
    })
}

/// As [`map_margins`], but given up (`None`) once `stop` says so, which is asked before each
/// (x, y) column: a map that newer carriages have made moot ends within a column's time.
pub fn map_margins_unless(
    robot: &Robot,
    heights: &[f64],
    orientation: UnitQuaternion<f64>,
    grid: &Grid,
    stop: &(dyn Fn() -> bool + Sync),
) -> Option<MarginMap> {
    let columns = map_columns(robot, heights, orientation, grid, stop, |_, margins| {
        // An infeasible point's tiny negative bound must not round to −0.0, which is ≥ 0.
        let stored = |m: f64| if m >= 0.0 { m as f32 } else { -1.0 };
        margins.iter().map(|&m| stored(m)).collect::<Vec<_>>()
    })?;
    Some(MarginMap {
        grid: *grid,
        margins: columns.concat(),
    })
}

impl MarginMap {
    fn index(&self, i: usize, j: usize, k: usize) -> usize {
        let [_, ny, nz] = self.grid.counts;
        (i * ny + j) * nz + k
    }

    fn feasible(&self, i: usize, j: usize, k: usize) -> bool {
        self.margins[self.index(i, j, k)] >= 0.0
    }

    /// Points where the platform is wrench feasible.
    pub fn feasible_points(&self) -> usize {
        self.margins.iter().filter(|&&m| m >= 0.0).count()
    }

    /// `feasible_points × step³` (m³), as [`WorkspaceMap::volume_m3`].
    pub fn volume_m3(&self) -> f64 {
        volume_m3(self.feasible_points(), self.grid.step)
    }

    /// Mean margin over the feasible points (N); 0 when there are none.
    pub fn mean_margin_n(&self) -> f64 {
        let feasible: Vec<f64> = self
            .margins
            .iter()
            .filter(|&&m| m >= 0.0)
            .map(|&m| f64::from(m))
            .collect();
        if feasible.is_empty() {
            0.0
        } else {
            feasible.iter().sum::<f64>() / feasible.len() as f64
        }
    }

    /// The boundary shell, x-major: each feasible point one of whose six neighbours along the
    /// axes is infeasible or off the grid.
    pub fn shell(&self) -> Vec<ShellPoint> {
        let [nx, ny, nz] = self.grid.counts;
        let inside = |i: usize, j: usize, k: usize, di: isize, dj: isize, dk: isize| {
            let (a, b, c) = (
                i.checked_add_signed(di),
                j.checked_add_signed(dj),
                k.checked_add_signed(dk),
            );
            matches!((a, b, c), (Some(a), Some(b), Some(c))
                if a < nx && b < ny && c < nz && self.feasible(a, b, c))
        };
        const NEIGHBOURS: [(isize, isize, isize); 6] = [
            (-1, 0, 0),
            (1, 0, 0),
            (0, -1, 0),
            (0, 1, 0),
            (0, 0, -1),
            (0, 0, 1),
        ];
        let mut shell = Vec::new();
        for i in 0..nx {
            for j in 0..ny {
                for k in 0..nz {
                    let surrounded = NEIGHBOURS
                        .iter()
                        .all(|&(di, dj, dk)| inside(i, j, k, di, dj, dk));
                    if self.feasible(i, j, k) && !surrounded {
                        shell.push(ShellPoint {
                            position: self.grid.point(i, j, k),
                            margin_n: f64::from(self.margins[self.index(i, j, k)]),
                        });
                    }
                }
            }
        }
        shell
    }
}

fn volume_m3(feasible_points: usize, step: f64) -> f64 {
    crate::round_to_nano(feasible_points as f64 * step.powi(3))
}

/// Evaluates the grid in (x, y) columns spread over rayon's pool, each worker with one set of
/// buffers, and hands `per_column` each column's indices and margins (see
/// [`TensionAllocator::margin_if_feasible`]); the results in x-major order, or `None` if
/// `stop` said so before a column.
fn map_columns<R: Send>(
    robot: &Robot,
    heights: &[f64],
    orientation: UnitQuaternion<f64>,
    grid: &Grid,
    stop: &(dyn Fn() -> bool + Sync),
    per_column: impl Fn((usize, usize), &[f64]) -> R + Sync,
) -> Option<Vec<R>> {
    let [nx, ny, nz] = grid.counts;
    (0..nx * ny)
        .into_par_iter()
        .map_init(
            || {
                (
                    CableGeometry::new(robot),
                    TensionAllocator::new(robot, Objective::MinimumNorm),
                    Vec::with_capacity(nz),
                )
            },
            |(geometry, allocator, margins), column| {
                if stop() {
                    return None;
                }
                let (i, j) = (column / ny, column % ny);
                margins.clear();
                for k in 0..nz {
                    let pose = Pose {
                        position: grid.point(i, j, k),
                        orientation,
                    };
                    geometry.update(robot, &pose, heights);
                    margins.push(allocator.margin_if_feasible(&geometry.structure));
                }
                Some(per_column((i, j), margins))
            },
        )
        .collect()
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

    /// A 3 × 3 × 3 grid with the given margins (x-major).
    fn margin_map(margins: Vec<f32>) -> MarginMap {
        MarginMap {
            grid: Grid::new(
                Aabb {
                    min: Vector3::zeros(),
                    max: Vector3::repeat(1.0),
                },
                0.5,
            )
            .unwrap(),
            margins,
        }
    }

    #[test]
    fn the_shell_is_every_feasible_point_with_an_open_face() {
        // All feasible: every point but the centre touches the grid's edge.
        let full = margin_map((0..27).map(|n| n as f32).collect());
        let shell = full.shell();
        assert_eq!(shell.len(), 26);
        assert!(shell.iter().all(|p| p.position != Vector3::repeat(0.5)));
        assert_eq!(full.volume_m3(), 27.0 * 0.125);
        assert_eq!(full.mean_margin_n(), 13.0);
        // Only the centre and one neighbour feasible: both are on the shell, with their margins.
        let mut two = vec![-1.0; 27];
        two[13] = 4.0; // (1, 1, 1)
        two[14] = 2.0; // (1, 1, 2)
        let two = margin_map(two);
        let shell = two.shell();
        assert_eq!(
            shell,
            vec![
                ShellPoint {
                    position: Vector3::new(0.5, 0.5, 0.5),
                    margin_n: 4.0
                },
                ShellPoint {
                    position: Vector3::new(0.5, 0.5, 1.0),
                    margin_n: 2.0
                },
            ]
        );
        assert_eq!(two.feasible_points(), 2);
        assert_eq!(two.mean_margin_n(), 3.0);
        assert_eq!(margin_map(vec![-1.0; 27]).mean_margin_n(), 0.0);
    }

    /// The thesis robot, its box at 0.5 m, the level platform, the carriages at home.
    fn thesis_at_home() -> (Robot, Grid, UnitQuaternion<f64>, Vec<f64>) {
        let robot = Robot::load(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../params/robots/thesis_8cable.yaml"
        ))
        .unwrap();
        let grid = Grid::new(robot.workspace_box, 0.5).unwrap();
        let home = robot.home_heights();
        (robot, grid, UnitQuaternion::identity(), home)
    }

    #[test]
    fn margins_give_the_verdicts_of_the_map() {
        let (robot, grid, level, z) = thesis_at_home();
        let map = map_workspace(&robot, &z, level, &grid, true, &|_| {});
        let margins = map_margins(&robot, &z, level, &grid);
        assert!(map.feasible_points > 0 && map.feasible_points < map.total_points);
        assert_eq!(margins.feasible_points(), map.feasible_points);
        assert_eq!(margins.volume_m3(), map.volume_m3);
        let [nx, ny, nz] = grid.counts;
        let mut feasible = Vec::new();
        for i in 0..nx {
            for j in 0..ny {
                for k in 0..nz {
                    if margins.feasible(i, j, k) {
                        feasible.push(grid.point(i, j, k));
                    }
                }
            }
        }
        assert_eq!(feasible, map.points);
        // A feasible point's margin is the full solver's, to f32.
        let mut allocator = TensionAllocator::new(&robot, Objective::MinimumNorm);
        let mut geometry = CableGeometry::new(&robot);
        for point in margins.shell().iter().take(50) {
            let pose = Pose {
                position: point.position,
                orientation: level,
            };
            geometry.update(&robot, &pose, &z);
            let lp = allocator.solve(&geometry.structure, crate::tension::Method::Lp);
            assert!((lp.margin - point.margin_n).abs() < 1e-4 * lp.margin.abs().max(1.0));
        }
    }

    #[test]
    fn a_map_is_given_up_between_columns_once_told_and_is_whole_otherwise() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        let (robot, grid, level, z) = thesis_at_home();
        let asked = AtomicUsize::new(0);
        let columns = grid.counts[0] * grid.counts[1];
        let unless = |stop_after: usize| {
            asked.store(0, Ordering::SeqCst);
            let stop = || asked.fetch_add(1, Ordering::SeqCst) >= stop_after;
            map_margins_unless(&robot, &z, level, &grid, &stop)
        };
        assert_eq!(
            unless(usize::MAX),
            Some(map_margins(&robot, &z, level, &grid))
        );
        assert_eq!(
            asked.load(Ordering::SeqCst),
            columns,
            "asked before each column"
        );
        assert_eq!(unless(10), None);
        assert!(asked.load(Ordering::SeqCst) < columns, "given up early");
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
