//! Wrench feasibility (thesis 3.3, eq. 3-9 and 3-12): is there a tension vector `t` with
//! `W·t + w = 0` and `t_min ≤ t ≤ t_max`? Solved as the thesis does, as a linear program with a
//! zero objective, here with clarabel.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::Matrix6xX;

use crate::Robot;

/// Largest violation of equilibrium (N, N·m) or of a limit (N) accepted in a solver's answer.
const ACCEPT_TOLERANCE: f64 = 1e-6;

/// Verdict of the feasibility check.
#[derive(Debug, Clone, PartialEq)]
pub enum Feasibility {
    /// Tensions within limits that balance the wrench exist; one such vector (N).
    Feasible(Vec<f64>),
    /// The solver proved that no such tensions exist.
    Infeasible,
    /// The solver stopped without a verdict (iteration limit, numerical trouble); counted as
    /// infeasible by callers that must be safe.
    Undetermined,
}

impl Feasibility {
    /// True only for a proven feasible configuration.
    pub fn is_feasible(&self) -> bool {
        matches!(self, Self::Feasible(_))
    }
}

/// Checks whether the platform with structure matrix `structure` can balance the robot's
/// applied wrench (weight plus external wrench) with tensions inside every cable's limits.
pub fn check_wrench_feasibility(robot: &Robot, structure: &Matrix6xX<f64>) -> Feasibility {
    let n = robot.cable_count();
    let wrench = robot.applied_wrench();

    // Constraint rows: [W; I; −I]·t + s = [−w; t_max; −t_min], s ∈ {0}⁶ × ℝ₊²ⁿ.
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::with_capacity(8 * n);
    let mut nzval = Vec::with_capacity(8 * n);
    colptr.push(0);
    for i in 0..n {
        for r in 0..6 {
            rowval.push(r);
            nzval.push(structure[(r, i)]);
        }
        rowval.push(6 + i);
        nzval.push(1.0);
        rowval.push(6 + n + i);
        nzval.push(-1.0);
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(6 + 2 * n, n, colptr, rowval, nzval);
    let mut b = Vec::with_capacity(6 + 2 * n);
    b.extend(wrench.iter().map(|w| -w));
    b.extend(robot.cables.iter().map(|c| c.tension_limits.max));
    b.extend(robot.cables.iter().map(|c| -c.tension_limits.min));
    let p = CscMatrix::zeros((n, n));
    let q = vec![0.0; n];
    let cones = [
        SupportedConeT::ZeroConeT(6),
        SupportedConeT::NonnegativeConeT(2 * n),
    ];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .expect("constant clarabel settings are valid");
    let Ok(mut solver) = DefaultSolver::new(&p, &q, &a, &b, &cones, settings) else {
        return Feasibility::Undetermined;
    };
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let t = solver.solution.x.clone();
            if balances(robot, structure, &t) {
                Feasibility::Feasible(t)
            } else {
                Feasibility::Undetermined
            }
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Feasibility::Infeasible
        }
        _ => Feasibility::Undetermined,
    }
}

/// Independent check of a solver's answer: equilibrium and limits hold within tolerance.
fn balances(robot: &Robot, structure: &Matrix6xX<f64>, tensions: &[f64]) -> bool {
    let t = nalgebra::DVector::from_column_slice(tensions);
    let residual = structure * t + robot.applied_wrench();
    let within = robot.cables.iter().zip(tensions).all(|(c, &ti)| {
        ti >= c.tension_limits.min - ACCEPT_TOLERANCE
            && ti <= c.tension_limits.max + ACCEPT_TOLERANCE
    });
    within && residual.amax() <= ACCEPT_TOLERANCE
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{CableGeometry, Pose};

    fn thesis() -> Robot {
        Robot::from_yaml(include_str!("../../../params/robots/thesis_8cable.yaml")).unwrap()
    }

    #[test]
    fn centre_of_the_thesis_robot_is_feasible_with_balanced_tensions() {
        let robot = thesis();
        let pose = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]);
        let g = CableGeometry::compute(&robot, &pose, &robot.home_heights());
        let Feasibility::Feasible(t) = check_wrench_feasibility(&robot, &g.structure) else {
            panic!("centre must be feasible");
        };
        let residual =
            &g.structure * nalgebra::DVector::from_vec(t.clone()) + robot.applied_wrench();
        assert!(residual.amax() < 1e-6);
        assert!(
            t.iter()
                .all(|&ti| (20.0 - 1e-6..=120.0 + 1e-6).contains(&ti))
        );
    }

    #[test]
    fn too_heavy_a_platform_is_infeasible() {
        // Eight cables of at most 120 N cannot lift 2000 N.
        let yaml = include_str!("../../../params/robots/thesis_8cable.yaml")
            .replace("weight_n: 25.0", "weight_n: 2000.0");
        let robot = Robot::from_yaml(&yaml).unwrap();
        let pose = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]);
        let g = CableGeometry::compute(&robot, &pose, &robot.home_heights());
        assert_eq!(
            check_wrench_feasibility(&robot, &g.structure),
            Feasibility::Infeasible
        );
    }

    #[test]
    fn platform_near_a_corner_is_infeasible() {
        // Close to rail 1 the opposite cables cannot be kept above 20 N without exceeding 120 N
        // on the near ones.
        let robot = thesis();
        let pose = Pose::from_xyz_rpy([0.4, 0.4, 4.0], [0.0; 3]);
        let g = CableGeometry::compute(&robot, &pose, &robot.home_heights());
        assert!(!check_wrench_feasibility(&robot, &g.structure).is_feasible());
    }
}
