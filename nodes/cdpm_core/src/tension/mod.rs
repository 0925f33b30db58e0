//! Tension allocation (inverse statics, thesis 3.3, eq. 3-9 and 3-12): tensions `t` with
//! `W·t + w = 0` and `t_min ≤ t ≤ t_max`, where `w` is the platform weight plus the external
//! wrench.
//!
//! Three methods, one result type:
//! - [`Method::Fast`]: the exact null-space polygon method for n = 8 (see [`nullspace`]); other
//!   cable counts, and a rank-deficient W, fall back to [`Method::Qp`].
//! - [`Method::Qp`]: clarabel QP, minimum 2-norm (eq. 2-7) or [`Objective::Centered`].
//! - [`Method::Lp`]: the thesis' LP feasibility, posed as the margin LP so the verdict comes with
//!   its margin; its tensions are a maximum-margin point (not unique).
//!
//! Every method also reports the margin: the largest s with `t_min + s ≤ t ≤ t_max − s` for some
//! equilibrium t (negative: infeasible by that many newtons; −∞ when no tension vector at all
//! balances the wrench). Feasible means margin ≥ 0. Solvers are built once per robot; each solve
//! only updates their data.

pub mod nullspace;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{Matrix6xX, SMatrix, SVector, Vector6};

use crate::Robot;
use crate::choice::Choice;
use nullspace::NullSpaceProblem;

/// Fast-method tensions this close to a limit (N) are placed exactly on it.
const SNAP_TOLERANCE_N: f64 = 1e-9;

/// A tension within this of a limit (N) counts as binding.
const BINDING_TOLERANCE_N: f64 = 1e-6;

/// What the allocation minimises among feasible tensions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Objective {
    /// Smallest 2-norm `‖t‖` (thesis eq. 2-7).
    MinimumNorm,
    /// Closest to the middle of each cable's limits, `‖t − (t_min + t_max)/2‖`.
    Centered,
}

/// How the allocation is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Exact null-space polygon (n = 8), else clarabel QP.
    Fast,
    /// clarabel QP.
    Qp,
    /// clarabel margin LP (the thesis' feasibility LP).
    Lp,
}

impl Choice for Objective {
    const ALL: &'static [Self] = &[Self::MinimumNorm, Self::Centered];

    fn name(self) -> &'static str {
        match self {
            Self::MinimumNorm => "min_norm",
            Self::Centered => "centered",
        }
    }
}

impl Choice for Method {
    const ALL: &'static [Self] = &[Self::Fast, Self::Qp, Self::Lp];

    fn name(self) -> &'static str {
        match self {
            Self::Fast => "fast",
            Self::Qp => "qp",
            Self::Lp => "lp",
        }
    }
}

/// Which limit a cable's tension sits on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Binding {
    /// Strictly inside its limits.
    Free,
    /// At (or below) `t_min`.
    Lower,
    /// At (or above) `t_max`.
    Upper,
}

/// The outcome of one allocation.
#[derive(Debug, Clone, PartialEq)]
pub struct Allocation {
    /// Tensions (N), one per cable. When infeasible: a maximum-margin tension vector, the one
    /// that violates its worst limit least. Never NaN. The fast method puts tensions within
    /// 1e-9 N of a limit exactly on it.
    pub tensions: Vec<f64>,
    /// True when tensions within every limit balance the wrench (margin ≥ 0).
    pub feasible: bool,
    /// Margin (N); −∞ only when W·t = −w has no solution at all.
    pub margin: f64,
    /// Which limit each cable's tension binds.
    pub binding: Vec<Binding>,
    /// The method that produced the tensions (Fast falls back to Qp).
    pub method: Method,
    /// False only when no solver returned tensions (numerical failure of both clarabel
    /// problems); `tensions` are then the middle of the limits and carry no information.
    pub solved: bool,
}

/// Builds clarabel settings: presolve off and structural zeros kept, so data can be updated.
fn settings() -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .build()
        .expect("constant clarabel settings are valid")
}

/// Values per tension column in both clarabel problems: 6 of W, then +1 and −1 for the limits.
const VALUES_PER_COLUMN: usize = 8;

/// CSC pattern of `[W; I; −I]` (6 + 2n rows, n columns) with W's entries zero for now; every
/// entry of W is kept, even where it is zero, so later updates keep the pattern.
fn limit_constraint_columns(n: usize) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
    let mut colptr = Vec::with_capacity(n + 2);
    let mut rowval = Vec::with_capacity(n * VALUES_PER_COLUMN + 2 * n);
    let mut nzval = Vec::with_capacity(n * VALUES_PER_COLUMN + 2 * n);
    colptr.push(0);
    for i in 0..n {
        rowval.extend(0..6);
        nzval.extend([0.0; 6]);
        rowval.extend([6 + i, 6 + n + i]);
        nzval.extend([1.0, -1.0]);
        colptr.push(rowval.len());
    }
    (colptr, rowval, nzval)
}

fn worst_slack(tensions: &[f64], lower: &[f64], upper: &[f64]) -> f64 {
    tensions
        .iter()
        .zip(lower.iter().zip(upper))
        .map(|(t, (l, u))| (t - l).min(u - t))
        .fold(f64::INFINITY, f64::min)
}

/// Tension allocator for one robot: solvers and buffers built once.
pub struct TensionAllocator {
    objective: Objective,
    n: usize,
    wrench: Vector6<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// QP: variables t; rows [W; I; −I].
    qp: DefaultSolver<f64>,
    qp_values: Vec<f64>,
    /// Margin LP: variables (t, s); rows [W 0; I 1; −I 1].
    lp: DefaultSolver<f64>,
    lp_values: Vec<f64>,
    result: Allocation,
}

impl std::fmt::Debug for TensionAllocator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TensionAllocator")
            .field("objective", &self.objective)
            .field("n", &self.n)
            .finish_non_exhaustive()
    }
}

impl TensionAllocator {
    /// Sets up both clarabel problems for `robot` with `objective`.
    pub fn new(robot: &Robot, objective: Objective) -> Self {
        let n = robot.cable_count();
        let wrench = robot.applied_wrench();
        let lower: Vec<f64> = robot.cables.iter().map(|c| c.tension_limits.min).collect();
        let upper: Vec<f64> = robot.cables.iter().map(|c| c.tension_limits.max).collect();

        // QP: ½‖t‖² or ½‖t − t_mid‖², [W; I; −I]·t + s = [−w; t_max; −t_min].
        let (colptr, rowval, nzval) = limit_constraint_columns(n);
        let qp_a = CscMatrix::new(6 + 2 * n, n, colptr, rowval, nzval.clone());
        let p = CscMatrix::identity(n);
        let q: Vec<f64> = match objective {
            Objective::MinimumNorm => vec![0.0; n],
            Objective::Centered => lower
                .iter()
                .zip(&upper)
                .map(|(l, u)| -0.5 * (l + u))
                .collect(),
        };
        let mut b: Vec<f64> = wrench.iter().map(|w| -w).collect();
        b.extend(&upper);
        b.extend(lower.iter().map(|l| -l));
        let cones = [
            SupportedConeT::ZeroConeT(6),
            SupportedConeT::NonnegativeConeT(2 * n),
        ];
        let qp = DefaultSolver::new(&p, &q, &qp_a, &b, &cones, settings())
            .expect("the tension QP is well formed");

        // Margin LP: minimise −s, [W 0; I 1; −I 1]·(t, s) + slack = [−w; t_max; −t_min].
        let (mut colptr, mut rowval, mut lp_nzval) = limit_constraint_columns(n);
        for row in 6..6 + 2 * n {
            rowval.push(row);
            lp_nzval.push(1.0);
        }
        colptr.push(rowval.len());
        let lp_a = CscMatrix::new(6 + 2 * n, n + 1, colptr, rowval, lp_nzval.clone());
        let mut c = vec![0.0; n + 1];
        c[n] = -1.0;
        let lp = DefaultSolver::new(
            &CscMatrix::zeros((n + 1, n + 1)),
            &c,
            &lp_a,
            &b,
            &cones,
            settings(),
        )
        .expect("the margin LP is well formed");

        Self {
            objective,
            n,
            wrench,
            lower,
            upper,
            qp,
            qp_values: nzval,
            lp,
            lp_values: lp_nzval,
            result: Allocation {
                tensions: vec![0.0; n],
                feasible: false,
                margin: f64::NEG_INFINITY,
                binding: vec![Binding::Free; n],
                method: Method::Fast,
                solved: false,
            },
        }
    }

    /// Allocates tensions for structure matrix `structure` (6 × n) with `method`.
    pub fn solve(&mut self, structure: &Matrix6xX<f64>, method: Method) -> &Allocation {
        debug_assert_eq!(structure.ncols(), self.n);
        let solved = match method {
            Method::Fast => self.solve_fast(structure),
            Method::Qp | Method::Lp => false,
        };
        if !solved {
            self.solve_clarabel(
                structure,
                if method == Method::Lp {
                    Method::Lp
                } else {
                    Method::Qp
                },
            );
        }
        self.classify();
        &self.result
    }

    /// Only the verdict (margin ≥ 0), as cheaply as possible: for n = 8 the null-space margin
    /// alone, without tensions.
    pub fn is_feasible(&mut self, structure: &Matrix6xX<f64>) -> bool {
        self.margin_if_feasible(structure) >= 0.0
    }

    /// The margin (N) where it is ≥ 0, a negative number elsewhere (not the margin: the fast
    /// method stops once it knows the sign), as cheaply as possible.
    pub fn margin_if_feasible(&mut self, structure: &Matrix6xX<f64>) -> f64 {
        match self
            .null_space_problem(structure)
            .and_then(|p| p.margin_unless_below(0.0))
        {
            Some((margin, _)) => margin,
            None => {
                let lp = self.solve(structure, Method::Lp);
                if lp.feasible { lp.margin } else { -1.0 }
            }
        }
    }

    fn null_space_problem(&self, structure: &Matrix6xX<f64>) -> Option<NullSpaceProblem> {
        if self.n != nullspace::CABLES {
            return None;
        }
        let transposed =
            SMatrix::<f64, { nullspace::CABLES }, 6>::from_fn(|i, r| structure[(r, i)]);
        NullSpaceProblem::new(
            &transposed,
            &self.wrench,
            &SVector::from_column_slice(&self.lower),
            &SVector::from_column_slice(&self.upper),
        )
    }

    fn solve_fast(&mut self, structure: &Matrix6xX<f64>) -> bool {
        let Some(problem) = self.null_space_problem(structure) else {
            return false;
        };
        let target = match self.objective {
            Objective::MinimumNorm => nalgebra::Vector2::zeros(),
            Objective::Centered => {
                let mid = SVector::<f64, { nullspace::CABLES }>::from_fn(|i, _| {
                    0.5 * (self.lower[i] + self.upper[i])
                });
                problem.project(&mid)
            }
        };
        let Some((margin, margin_point)) = problem.margin() else {
            return false;
        };
        // Infeasible: the maximum-margin point is the answer and no polygon is needed.
        let lambda = if margin < 0.0 {
            margin_point
        } else {
            problem.closest_feasible(&target).unwrap_or(margin_point)
        };
        let t = problem.tensions(&lambda);
        for (i, out) in self.result.tensions.iter_mut().enumerate() {
            // A point of the polygon's edge is on its limit up to rounding: put it there.
            *out = if (t[i] - self.lower[i]).abs() <= SNAP_TOLERANCE_N {
                self.lower[i]
            } else if (t[i] - self.upper[i]).abs() <= SNAP_TOLERANCE_N {
                self.upper[i]
            } else {
                t[i]
            };
        }
        self.result.margin = margin;
        self.result.method = Method::Fast;
        self.result.solved = true;
        true
    }

    fn solve_clarabel(&mut self, structure: &Matrix6xX<f64>, method: Method) {
        let n = self.n;
        // Update W's entries in place: the first 6 values of each tension column.
        for i in 0..n {
            for r in 0..6 {
                self.qp_values[i * VALUES_PER_COLUMN + r] = structure[(r, i)];
                self.lp_values[i * VALUES_PER_COLUMN + r] = structure[(r, i)];
            }
        }
        self.lp
            .update_A(&self.lp_values)
            .expect("data updates are enabled");
        self.lp.solve();
        let margin = match self.lp.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Some(self.lp.solution.x[n]),
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Some(f64::NEG_INFINITY)
            }
            _ => None,
        };
        let lp_tensions_valid = margin.is_some_and(f64::is_finite);
        if lp_tensions_valid {
            self.result
                .tensions
                .copy_from_slice(&self.lp.solution.x[..n]);
        }
        self.result.method = method;
        let mut qp_solved = false;
        if method == Method::Qp && margin.is_none_or(|m| m >= 0.0) {
            self.qp
                .update_A(&self.qp_values)
                .expect("data updates are enabled");
            self.qp.solve();
            if matches!(
                self.qp.solution.status,
                SolverStatus::Solved | SolverStatus::AlmostSolved
            ) {
                self.result.tensions.copy_from_slice(&self.qp.solution.x);
                qp_solved = true;
            }
        }
        self.result.margin = match margin {
            Some(m) => m,
            // The LP gave no verdict: fall back to the slack of the QP's answer, or −∞.
            None if qp_solved => worst_slack(&self.result.tensions, &self.lower, &self.upper),
            None => f64::NEG_INFINITY,
        };
        self.result.solved = lp_tensions_valid || qp_solved;
        if !self.result.solved {
            // No tension vector from either solver: report the middle of the limits.
            for (t, (l, u)) in self
                .result
                .tensions
                .iter_mut()
                .zip(self.lower.iter().zip(&self.upper))
            {
                *t = 0.5 * (l + u);
            }
        }
    }

    fn classify(&mut self) {
        let r = &mut self.result;
        r.feasible = r.margin >= 0.0;
        for (i, binding) in r.binding.iter_mut().enumerate() {
            let t = r.tensions[i];
            *binding = if t <= self.lower[i] + BINDING_TOLERANCE_N {
                Binding::Lower
            } else if t >= self.upper[i] - BINDING_TOLERANCE_N {
                Binding::Upper
            } else {
                Binding::Free
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{CableGeometry, Pose};

    fn thesis() -> Robot {
        Robot::from_yaml(include_str!("../../../../params/robots/thesis_8cable.yaml")).unwrap()
    }

    fn structure_at(robot: &Robot, xyz: [f64; 3]) -> Matrix6xX<f64> {
        let pose = Pose::from_xyz_rpy(xyz, [0.0; 3]);
        CableGeometry::compute(robot, &pose, &robot.home_heights()).structure
    }

    fn equilibrium_residual(robot: &Robot, structure: &Matrix6xX<f64>, t: &[f64]) -> f64 {
        (structure * nalgebra::DVector::from_column_slice(t) + robot.applied_wrench()).amax()
    }

    #[test]
    fn centre_is_feasible_and_all_methods_balance_the_weight() {
        let robot = thesis();
        let w = structure_at(&robot, [3.5, 3.5, 4.0]);
        let mut allocator = TensionAllocator::new(&robot, Objective::MinimumNorm);
        for method in [Method::Fast, Method::Qp, Method::Lp] {
            let a = allocator.solve(&w, method).clone();
            assert!(a.feasible, "{method:?}");
            assert!(a.margin > 0.0);
            assert!(
                equilibrium_residual(&robot, &w, &a.tensions) < 1e-6,
                "{method:?}"
            );
            assert!(
                a.tensions
                    .iter()
                    .all(|&t| (20.0 - 1e-6..=120.0 + 1e-6).contains(&t))
            );
        }
        // Fast and QP agree on the minimum-norm tensions.
        let fast = allocator.solve(&w, Method::Fast).tensions.clone();
        let qp = allocator.solve(&w, Method::Qp).tensions.clone();
        for (f, q) in fast.iter().zip(&qp) {
            assert!((f - q).abs() < 1e-6 * q.abs(), "{f} vs {q}");
        }
    }

    #[test]
    fn symmetric_centre_by_hand() {
        // At the centre, level, the eight cables are symmetric images of one another; the
        // weight is shared so that t_odd·u_z,odd + t_even·u_z,even balances 25 N per pair of
        // cables, and minimum norm pushes everything toward t_min = 20 N: some cables bind.
        let robot = thesis();
        let w = structure_at(&robot, [3.5, 3.5, 4.0]);
        let mut allocator = TensionAllocator::new(&robot, Objective::MinimumNorm);
        let a = allocator.solve(&w, Method::Fast).clone();
        // Vertical balance: Σ t_i u_iz = 25 N.
        let lift: f64 = (0..8).map(|i| a.tensions[i] * w[(2, i)]).sum();
        assert!((lift - 25.0).abs() < 1e-9);
        // By symmetry the four odd cables carry equal tension, and so do the four even ones.
        for k in [2, 4, 6] {
            assert!((a.tensions[k] - a.tensions[0]).abs() < 1e-9);
            assert!((a.tensions[k + 1] - a.tensions[1]).abs() < 1e-9);
        }
        assert!(a.binding.contains(&Binding::Lower));
    }

    #[test]
    fn margin_is_negative_where_infeasible_and_agrees_between_methods() {
        let robot = thesis();
        let w = structure_at(&robot, [0.4, 0.4, 4.0]);
        let mut allocator = TensionAllocator::new(&robot, Objective::MinimumNorm);
        let fast = allocator.solve(&w, Method::Fast).clone();
        let lp = allocator.solve(&w, Method::Lp).clone();
        assert!(!fast.feasible && !lp.feasible);
        assert!(fast.margin < 0.0);
        assert!(
            (fast.margin - lp.margin).abs() < 1e-6,
            "{} vs {}",
            fast.margin,
            lp.margin
        );
        assert!(fast.tensions.iter().all(|t| t.is_finite()));
        // The reported tensions balance the wrench and miss their worst limit by −margin.
        assert!(equilibrium_residual(&robot, &w, &fast.tensions) < 1e-9);
        let worst = fast
            .tensions
            .iter()
            .map(|t| (t - 20.0).min(120.0 - t))
            .fold(f64::INFINITY, f64::min);
        assert!((worst - fast.margin).abs() < 1e-9);
    }

    #[test]
    fn too_heavy_a_platform_is_infeasible() {
        let yaml = include_str!("../../../../params/robots/thesis_8cable.yaml")
            .replace("weight_n: 25.0", "weight_n: 2000.0");
        let robot = Robot::from_yaml(&yaml).unwrap();
        let w = structure_at(&robot, [3.5, 3.5, 4.0]);
        let mut allocator = TensionAllocator::new(&robot, Objective::MinimumNorm);
        for method in [Method::Fast, Method::Qp, Method::Lp] {
            let a = allocator.solve(&w, method);
            assert!(!a.feasible && a.margin < 0.0, "{method:?}");
            assert!(a.tensions.iter().all(|t| t.is_finite()));
        }
        assert!(!allocator.is_feasible(&w));
    }

    #[test]
    fn centered_objective_is_closest_to_the_middle() {
        let robot = thesis();
        let w = structure_at(&robot, [3.2, 3.9, 4.2]);
        let mut centered = TensionAllocator::new(&robot, Objective::Centered);
        let fast = centered.solve(&w, Method::Fast).clone();
        let qp = centered.solve(&w, Method::Qp).clone();
        for (f, q) in fast.tensions.iter().zip(&qp.tensions) {
            assert!((f - q).abs() < 1e-6 * q.abs(), "{f} vs {q}");
        }
        let distance = |t: &[f64]| t.iter().map(|x| (x - 70.0).powi(2)).sum::<f64>();
        let mut min_norm = TensionAllocator::new(&robot, Objective::MinimumNorm);
        let other = min_norm.solve(&w, Method::Fast).clone();
        assert!(distance(&fast.tensions) < distance(&other.tensions));
    }

    #[test]
    fn a_reused_solver_gives_the_same_answer_as_a_fresh_one() {
        let robot = thesis();
        let mut reused = TensionAllocator::new(&robot, Objective::MinimumNorm);
        for xyz in [
            [3.5, 3.5, 4.0],
            [0.4, 0.4, 4.0],
            [2.5, 4.5, 3.0],
            [4.1, 2.9, 5.5],
        ] {
            let w = structure_at(&robot, xyz);
            for method in [Method::Qp, Method::Lp] {
                let again = reused.solve(&w, method).clone();
                let fresh = TensionAllocator::new(&robot, Objective::MinimumNorm)
                    .solve(&w, method)
                    .clone();
                assert_eq!(again.feasible, fresh.feasible);
                assert!((again.margin - fresh.margin).abs() < 1e-7);
                if method == Method::Qp && fresh.feasible {
                    for (a, b) in again.tensions.iter().zip(&fresh.tensions) {
                        assert!((a - b).abs() < 1e-6);
                    }
                }
            }
        }
    }

    #[test]
    fn other_cable_counts_fall_back_to_clarabel() {
        let yaml = include_str!("../../../../params/robots/thesis_8cable.yaml");
        let cut = yaml.find("  - name: cable_8").unwrap();
        let robot = Robot::from_yaml(&yaml[..cut]).unwrap();
        let pose = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]);
        let w = CableGeometry::compute(&robot, &pose, &robot.home_heights()).structure;
        let mut allocator = TensionAllocator::new(&robot, Objective::MinimumNorm);
        let a = allocator.solve(&w, Method::Fast);
        assert_eq!(a.method, Method::Qp);
        assert_eq!(a.tensions.len(), 7);
    }
}
