//! Forward kinematics with moving carriages (thesis 3.2.4, Algorithm 1).
//!
//! Given cable lengths and carriage heights, find the pose that minimises
//! `½ Σ (ρ_i(pose) − L_i)²` by Levenberg–Marquardt. With 8 cables on 6 DOF the system is
//! overdetermined; inconsistent lengths (the thesis' Table 3 run) give the least-squares pose and
//! its residual. The Jacobian is analytic: for a small translation `δp` and a small rotation
//! `δθ` applied on the left (`R ← exp(δθ)·R`), `δρ_i = −u_iᵀ·δp − ((R·b_i) × u_i)ᵀ·δθ`, i.e.
//! `J = −Wᵀ` with W the structure matrix. Positions are kept inside box bounds by projection.
//!
//! Inconsistent lengths leave residuals of the order of a metre, where the Gauss–Newton matrix
//! `JᵀJ` alone converges only linearly (and crawls along the flat directions of a symmetric
//! robot). The damped matrix is therefore the exact Hessian of the cost,
//! `JᵀJ + Σ r_i ∇²ρ_i`, which gives quadratic convergence at any residual; the damping keeps
//! every step a descent step far from the minimum.

use nalgebra::{Matrix3, Matrix3x6, Matrix6, UnitQuaternion, Vector3, Vector6};

use crate::{Aabb, CableGeometry, Pose, Robot};

/// Steps shorter than this (m, rad) switch the damped matrix from Gauss–Newton to the exact
/// Hessian.
const NEWTON_RADIUS: f64 = 1e-2;

/// Largest gradient (relative to the residual) accepted as a minimum when no step lowers the
/// cost any more.
const STALL_GRADIENT: f64 = 1e-6;

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkOptions {
    /// Largest number of accepted Levenberg–Marquardt steps.
    pub max_iterations: usize,
    /// Stop when a step moves the pose by less than this (m, and rad).
    pub step_tolerance: f64,
    /// Stop when the largest gradient component of the cost is below this (m², per m or rad).
    pub gradient_tolerance: f64,
    /// Bounds on the platform position (world frame, m).
    pub position_bounds: Aabb,
}

impl FkOptions {
    /// Defaults for `robot`: 100 iterations, tolerances near machine precision, position kept
    /// inside the robot's frame ([`Robot::frame_box`]), where the platform physically is.
    pub fn new(robot: &Robot) -> Self {
        Self {
            max_iterations: 100,
            step_tolerance: 1e-14,
            gradient_tolerance: 1e-15,
            position_bounds: robot.frame_box(),
        }
    }
}

/// Outcome of one forward-kinematics solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkSolution {
    /// Best pose found.
    pub pose: Pose,
    /// Accepted steps taken.
    pub iterations: usize,
    /// `‖ρ(pose) − L‖` (m); near zero when the lengths are consistent.
    pub residual_norm: f64,
    /// True when a stationary point was reached (step or gradient below tolerance) within the
    /// iteration budget. A converged solve can still have a large residual when the lengths are
    /// inconsistent: check `residual_norm`.
    pub converged: bool,
}

/// Forward-kinematics solver with its buffers, built once per robot. Solving allocates nothing.
#[derive(Debug, Clone)]
pub struct ForwardKinematics {
    current: CableGeometry,
    candidate: CableGeometry,
}

fn sum_squared_residual(geometry: &CableGeometry, lengths: &[f64]) -> f64 {
    geometry
        .lengths
        .iter()
        .zip(lengths)
        .map(|(rho, l)| (rho - l).powi(2))
        .sum()
}

/// `Jᵀ·r = −W·r`: gradient of half the summed squared residual.
fn gradient(geometry: &CableGeometry, lengths: &[f64]) -> Vector6<f64> {
    let mut g = Vector6::zeros();
    for (i, (rho, l)) in geometry.lengths.iter().zip(lengths).enumerate() {
        g -= geometry.structure.column(i) * (rho - l);
    }
    g
}

/// `JᵀJ = W·Wᵀ`, summed column by column so that no n × 6 transpose is allocated.
fn gauss_newton_matrix(geometry: &CableGeometry) -> Matrix6<f64> {
    geometry
        .structure
        .column_iter()
        .fold(Matrix6::zeros(), |sum, column| {
            sum + column * column.transpose()
        })
}

/// Second-order part `Σ r_i ∇²ρ_i` of the Hessian of `½ Σ r_i²` in the local chart `(δp, δθ)`;
/// the full Hessian is `JᵀJ` plus this.
///
/// With `s = A − B`, `u = s/ρ`, `r = R·b` and `ds = −δp + [r]×·δθ − ½ δθ × (δθ × r) + …`:
/// `∇²ρ = Jₛᵀ (I − u uᵀ)/ρ Jₛ + diag(0, (u·r) I − (u rᵀ + r uᵀ)/2)` with `Jₛ = [−I, [r]×]`.
fn residual_curvature(geometry: &CableGeometry, lengths: &[f64]) -> Matrix6<f64> {
    let mut h = Matrix6::zeros();
    for (i, (&rho, l)) in geometry.lengths.iter().zip(lengths).enumerate() {
        if rho <= 0.0 {
            continue;
        }
        let residual = rho - l;
        let u: Vector3<f64> = geometry.directions.column(i).into_owned();
        let r: Vector3<f64> = geometry.anchor_offsets.column(i).into_owned();
        let mut js = Matrix3x6::zeros();
        js.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(-Matrix3::identity()));
        js.fixed_view_mut::<3, 3>(0, 3).copy_from(&r.cross_matrix());
        let projector = (Matrix3::identity() - u * u.transpose()) / rho;
        let mut second = js.transpose() * projector * js;
        let rotation_part =
            Matrix3::identity() * u.dot(&r) - (u * r.transpose() + r * u.transpose()) * 0.5;
        let mut block = second.fixed_view_mut::<3, 3>(3, 3);
        block += rotation_part;
        h += second * residual;
    }
    h
}

/// Largest gradient component that a step could still follow: position components pressing
/// against an active bound do not count.
fn projected_gradient(g: &Vector6<f64>, pose: &Pose, bounds: &Aabb) -> f64 {
    (0..6)
        .map(|k| {
            let pressing = k < 3
                && ((pose.position[k] <= bounds.min[k] && g[k] > 0.0)
                    || (pose.position[k] >= bounds.max[k] && g[k] < 0.0));
            if pressing { 0.0 } else { g[k].abs() }
        })
        .fold(0.0, f64::max)
}

fn apply_step(pose: &Pose, step: &Vector6<f64>, bounds: &Aabb) -> Pose {
    let translation: Vector3<f64> = step.fixed_rows::<3>(0).into_owned();
    let rotation: Vector3<f64> = step.fixed_rows::<3>(3).into_owned();
    let mut orientation = UnitQuaternion::from_scaled_axis(rotation) * pose.orientation;
    orientation.renormalize_fast();
    Pose {
        position: bounds.clamp(&(pose.position + translation)),
        orientation,
    }
}

impl ForwardKinematics {
    /// Buffers for `robot`.
    pub fn new(robot: &Robot) -> Self {
        Self {
            current: CableGeometry::new(robot),
            candidate: CableGeometry::new(robot),
        }
    }

    /// Pose for cable `lengths` (m) with carriages at `heights` (m), starting from `initial`
    /// (warm start: pass the last pose).
    pub fn solve(
        &mut self,
        robot: &Robot,
        lengths: &[f64],
        heights: &[f64],
        initial: &Pose,
        options: &FkOptions,
    ) -> FkSolution {
        let mut pose = Pose {
            position: options.position_bounds.clamp(&initial.position),
            orientation: initial.orientation,
        };
        self.current.update(robot, &pose, heights);
        let mut cost = sum_squared_residual(&self.current, lengths);
        if !cost.is_finite() {
            return FkSolution {
                pose,
                iterations: 0,
                residual_norm: cost.sqrt(),
                converged: false,
            };
        }
        let mut damping: Option<f64> = None;
        let mut iterations = 0;
        let mut converged = false;
        let mut last_step = f64::INFINITY;

        while iterations < options.max_iterations {
            let g = gradient(&self.current, lengths);
            let free_gradient = projected_gradient(&g, &pose, &options.position_bounds);
            if free_gradient <= options.gradient_tolerance || cost == 0.0 {
                converged = true;
                break;
            }
            // Gauss–Newton far away (robust), exact Hessian close in (quadratic at any residual).
            let gauss_newton = gauss_newton_matrix(&self.current);
            let normal = if last_step < NEWTON_RADIUS {
                gauss_newton + residual_curvature(&self.current, lengths)
            } else {
                gauss_newton
            };
            // Marquardt scaling by the diagonal of JᵀJ, which is never negative.
            let diagonal = gauss_newton.diagonal().map(|d| d.max(1e-12));
            let mut lambda = *damping.get_or_insert(1e-3 * diagonal.max());
            let accepted = loop {
                let mut damped = normal;
                for k in 0..6 {
                    damped[(k, k)] += lambda * diagonal[k];
                }
                let step = match damped.cholesky() {
                    Some(c) => c.solve(&(-g)),
                    None => {
                        lambda *= 10.0;
                        continue;
                    }
                };
                let next = apply_step(&pose, &step, &options.position_bounds);
                self.candidate.update(robot, &next, heights);
                let next_cost = sum_squared_residual(&self.candidate, lengths);
                if next_cost < cost {
                    break Some((next, next_cost, step));
                }
                lambda *= 4.0;
                if lambda > 1e16 * diagonal.max() {
                    break None;
                }
            };
            let Some((next, next_cost, step)) = accepted else {
                // No step lowers the cost: a minimum to machine precision if the gradient is
                // negligible at this cost's scale; otherwise the solve failed.
                converged = free_gradient <= STALL_GRADIENT * (1.0 + cost.sqrt());
                break;
            };
            let moved = (next.position - pose.position)
                .norm()
                .max(step.fixed_rows::<3>(3).norm());
            last_step = moved;
            pose = next;
            cost = next_cost;
            std::mem::swap(&mut self.current, &mut self.candidate);
            damping = Some((lambda / 3.0).max(1e-15 * diagonal.max()));
            iterations += 1;
            if moved <= options.step_tolerance * (1.0 + pose.position.norm()) {
                converged = true;
                break;
            }
        }
        FkSolution {
            pose,
            iterations,
            residual_norm: cost.sqrt(),
            converged,
        }
    }
}

/// One-off forward kinematics with fresh buffers and default options.
pub fn forward_kinematics(
    robot: &Robot,
    lengths: &[f64],
    heights: &[f64],
    initial: &Pose,
) -> FkSolution {
    ForwardKinematics::new(robot).solve(robot, lengths, heights, initial, &FkOptions::new(robot))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hessian_matches_second_differences_of_the_cost() {
        let robot =
            Robot::from_yaml(include_str!("../../../params/robots/thesis_8cable.yaml")).unwrap();
        let heights = robot.home_heights();
        // Inconsistent lengths, so that the second-order term matters.
        let lengths = [5.6, 5.9, 6.2, 5.5, 5.8, 6.0, 5.7, 6.1];
        let pose = Pose::from_xyz_rpy([3.2, 3.9, 4.1], [0.2, -0.1, 0.3]);
        let unbounded = Aabb {
            min: Vector3::repeat(-100.0),
            max: Vector3::repeat(100.0),
        };
        // Cost at the chart point δ around `pose`.
        let cost = |delta: Vector6<f64>| {
            let moved = apply_step(&pose, &delta, &unbounded);
            0.5 * sum_squared_residual(&CableGeometry::compute(&robot, &moved, &heights), &lengths)
        };
        let geometry = CableGeometry::compute(&robot, &pose, &heights);
        let h = gauss_newton_matrix(&geometry) + residual_curvature(&geometry, &lengths);
        let step = 1e-4;
        let e = |k: usize| Vector6::from_fn(|m, _| if m == k { step } else { 0.0 });
        for m in 0..6 {
            for k in 0..6 {
                let numeric = (cost(e(m) + e(k)) - cost(e(m) - e(k)) - cost(e(k) - e(m))
                    + cost(-e(m) - e(k)))
                    / (4.0 * step * step);
                assert!(
                    (h[(m, k)] - numeric).abs() < 1e-5,
                    "H[{m},{k}] = {} vs {numeric}",
                    h[(m, k)]
                );
            }
        }
    }

    #[test]
    fn absurd_lengths_are_not_converged() {
        let robot =
            Robot::from_yaml(include_str!("../../../params/robots/thesis_8cable.yaml")).unwrap();
        let lengths = [1e200, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0];
        let start = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]);
        let sol = forward_kinematics(&robot, &lengths, &robot.home_heights(), &start);
        assert!(!sol.converged);
    }

    #[test]
    fn a_pose_outside_the_bounds_converges_onto_the_bound() {
        let robot =
            Robot::from_yaml(include_str!("../../../params/robots/thesis_8cable.yaml")).unwrap();
        let heights = robot.home_heights();
        let truth = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]);
        let lengths = CableGeometry::compute(&robot, &truth, &heights).lengths;
        let mut options = FkOptions::new(&robot);
        options.position_bounds.max.z = 3.9;
        let sol =
            ForwardKinematics::new(&robot).solve(&robot, &lengths, &heights, &truth, &options);
        assert!(sol.converged, "{sol:?}");
        assert!((sol.pose.position.z - 3.9).abs() < 1e-12);
        assert!(sol.residual_norm > 0.0);
    }

    #[test]
    fn a_pose_above_the_workspace_box_but_inside_the_frame_is_recovered() {
        let robot =
            Robot::from_yaml(include_str!("../../../params/robots/thesis_8cable.yaml")).unwrap();
        assert_eq!(robot.frame_box().max, Vector3::new(7.0, 7.0, 10.0));
        let heights = robot.home_heights();
        let truth = Pose::from_xyz_rpy([3.5, 3.5, 8.0], [0.0; 3]);
        assert!(truth.position.z > robot.workspace_box.max.z);
        let lengths = CableGeometry::compute(&robot, &truth, &heights).lengths;
        let start = Pose::from_xyz_rpy([3.4, 3.6, 7.8], [0.0; 3]);
        let sol = forward_kinematics(&robot, &lengths, &heights, &start);
        assert!(
            sol.converged && (sol.pose.position - truth.position).norm() < 1e-9,
            "{sol:?}"
        );
    }
}
