//! The exact fast method for degree of redundancy 2 (n = 8 cables on 6 DOF; Gouttefarde et al.,
//! IEEE T-RO 2015, thesis ref. 18).
//!
//! Every equilibrium is `t = t_p + N·λ` with `t_p = −W⁺w` the minimum-norm particular solution
//! and `N` an orthonormal basis of the null space of W (8 × 2). The limits
//! `t_min ≤ t_p + N·λ ≤ t_max` cut a convex polygon out of the λ-plane. Because `t_p ⊥ N`,
//! `‖t‖² = ‖t_p‖² + ‖λ‖²`: the minimum-norm tensions are the polygon's point closest to the
//! origin, the centred ones its point closest to `Nᵀ·t_mid`. The margin (largest s with
//! `t_min + s ≤ t ≤ t_max − s`) is a three-variable LP, solved exactly by a small simplex over
//! triples of the 16 limits. Fixed-size arithmetic only: nothing is allocated.

use nalgebra::{Matrix3, SMatrix, SVector, Vector2, Vector3};

/// Cables handled by this method.
pub const CABLES: usize = 8;
const CONSTRAINTS: usize = 2 * CABLES;
/// A convex polygon clipped from a box by 16 half-planes has at most 4 + 16 vertices.
const MAX_VERTICES: usize = 4 + CONSTRAINTS;

type Tensions = SVector<f64, CABLES>;

/// Relative size of the smallest diagonal of R (QR of Wᵀ) below which W is taken as rank
/// deficient and the fast method declines.
const RANK_TOLERANCE: f64 = 1e-10;

/// The λ-plane description of one configuration.
#[derive(Debug, Clone, Copy)]
pub struct NullSpaceProblem {
    /// Minimum-norm particular solution (N).
    particular: Tensions,
    /// Orthonormal null-space basis, one row per cable.
    basis: SMatrix<f64, CABLES, 2>,
    /// Half-planes `normal·λ ≤ offset`: rows 0..8 upper limits, 8..16 lower limits.
    normals: [Vector2<f64>; CONSTRAINTS],
    offsets: [f64; CONSTRAINTS],
    /// Radius of a disc that holds every feasible λ.
    radius: f64,
}

/// A convex polygon in the λ-plane with fixed capacity.
#[derive(Debug, Clone, Copy)]
struct Polygon {
    vertices: [Vector2<f64>; MAX_VERTICES],
    len: usize,
}

impl Polygon {
    fn square(half: f64) -> Self {
        let mut vertices = [Vector2::zeros(); MAX_VERTICES];
        vertices[..4].copy_from_slice(&[
            Vector2::new(-half, -half),
            Vector2::new(half, -half),
            Vector2::new(half, half),
            Vector2::new(-half, half),
        ]);
        Self { vertices, len: 4 }
    }

    /// Keeps the part with `normal·λ ≤ offset` (Sutherland–Hodgman for one edge), writing it
    /// to `out`. Returns false, leaving `out` untouched, when no vertex is outside.
    fn clip_into(&self, normal: &Vector2<f64>, offset: f64, out: &mut Self) -> bool {
        let mut signed = [0.0; MAX_VERTICES];
        let mut any_outside = false;
        for (d, v) in signed.iter_mut().zip(&self.vertices[..self.len]) {
            *d = normal.dot(v) - offset;
            any_outside |= *d > 0.0;
        }
        if !any_outside {
            return false;
        }
        out.len = 0;
        for k in 0..self.len {
            let next = (k + 1) % self.len;
            let (a, da, db) = (self.vertices[k], signed[k], signed[next]);
            if da <= 0.0 {
                out.push(a);
            }
            if (da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0) {
                out.push(a + (self.vertices[next] - a) * (da / (da - db)));
            }
        }
        true
    }

    fn push(&mut self, v: Vector2<f64>) {
        if self.len < MAX_VERTICES {
            self.vertices[self.len] = v;
            self.len += 1;
        }
    }

    /// The polygon's point closest to `target` (which lies outside it).
    fn closest_point(&self, target: &Vector2<f64>) -> Vector2<f64> {
        let mut best = self.vertices[0];
        let mut best_distance = (best - target).norm_squared();
        for k in 0..self.len {
            let a = self.vertices[k];
            let b = self.vertices[(k + 1) % self.len];
            let edge = b - a;
            let length_squared = edge.norm_squared();
            let along = if length_squared > 0.0 {
                ((target - a).dot(&edge) / length_squared).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let candidate = a + edge * along;
            let distance = (candidate - target).norm_squared();
            if distance < best_distance {
                best = candidate;
                best_distance = distance;
            }
        }
        best
    }
}

impl NullSpaceProblem {
    /// Sets up the λ-plane problem for `W` (6 × 8, given as its transpose, 8 × 6) and applied
    /// wrench `wrench`; `None` if W is rank deficient (the null space is then larger than 2).
    pub fn new(
        structure_transposed: &SMatrix<f64, CABLES, 6>,
        wrench: &SVector<f64, 6>,
        lower: &Tensions,
        upper: &Tensions,
    ) -> Option<Self> {
        let (particular, basis) = null_space(structure_transposed, wrench)?;

        let mut normals = [Vector2::zeros(); CONSTRAINTS];
        let mut offsets = [0.0; CONSTRAINTS];
        for i in 0..CABLES {
            let row = Vector2::new(basis[(i, 0)], basis[(i, 1)]);
            // t_i ≤ t_max_i  ⇔   N_i·λ ≤ t_max_i − t_p_i
            normals[i] = row;
            offsets[i] = upper[i] - particular[i];
            // t_i ≥ t_min_i  ⇔  −N_i·λ ≤ t_p_i − t_min_i
            normals[CABLES + i] = -row;
            offsets[CABLES + i] = particular[i] - lower[i];
        }
        let largest = lower.abs().sup(&upper.abs()).norm();
        Some(Self {
            particular,
            basis,
            normals,
            offsets,
            radius: 2.0 * largest + 1.0,
        })
    }

    /// Tensions at λ.
    pub fn tensions(&self, lambda: &Vector2<f64>) -> Tensions {
        self.particular + self.basis * lambda
    }

    /// `Nᵀ·t`: the λ whose tensions are closest to `t`.
    pub fn project(&self, t: &Tensions) -> Vector2<f64> {
        self.basis.transpose() * t
    }

    fn feasible_polygon(&self) -> Polygon {
        let mut polygon = Polygon::square(self.radius);
        let mut spare = polygon;
        for (normal, &offset) in self.normals.iter().zip(&self.offsets) {
            if polygon.clip_into(normal, offset, &mut spare) {
                std::mem::swap(&mut polygon, &mut spare);
                if polygon.len == 0 {
                    break;
                }
            }
        }
        polygon
    }

    /// The feasible λ closest to `target`, or `None` when no λ is feasible.
    pub fn closest_feasible(&self, target: &Vector2<f64>) -> Option<Vector2<f64>> {
        let inside = self
            .normals
            .iter()
            .zip(&self.offsets)
            .all(|(n, &c)| n.dot(target) <= c);
        if inside {
            return Some(*target);
        }
        let polygon = self.feasible_polygon();
        (polygon.len > 0).then(|| polygon.closest_point(target))
    }

    /// The margin and a λ that attains it: `max_λ min_k (offset_k − normal_k·λ)`, or `None` if
    /// the simplex below fails numerically (the caller then falls back to clarabel).
    ///
    /// Primal: max s subject to `normal_k·λ + s ≤ offset_k`. Its dual is
    /// `min Σ μ_k offset_k` subject to `Σ μ_k (normal_k, 1) = (0, 0, 1)`, `μ ≥ 0`, whose basic
    /// solutions are triples of constraints. The simplex walks them: the basis fixes a primal
    /// vertex (λ, s) where its three slacks are equal to s; a constraint whose slack is below s
    /// enters; Bland's rule (smallest index) prevents cycling. It starts from the degenerate but
    /// dual-feasible basis {upper and lower limit of the cable with the strongest null-space row,
    /// plus the constraint most transverse to it}.
    pub fn margin(&self) -> Option<(f64, Vector2<f64>)> {
        self.margin_unless_below(f64::NEG_INFINITY)
    }

    /// The margin as [`Self::margin`] gives it, but once it is known to be below `floor` the
    /// walk stops there and returns the value it stands at, which is below `floor` and not
    /// below the margin. Each basis the simplex visits is dual feasible, so its value bounds
    /// the margin from above and only falls: a verdict (`floor` 0) needs no more.
    pub fn margin_unless_below(&self, floor: f64) -> Option<(f64, Vector2<f64>)> {
        let strongest = (0..CABLES).max_by(|&i, &j| {
            self.normals[i]
                .norm_squared()
                .total_cmp(&self.normals[j].norm_squared())
        })?;
        let axis = self.normals[strongest];
        let cross = |u: &Vector2<f64>, v: &Vector2<f64>| u.x * v.y - u.y * v.x;
        let transverse = (0..CONSTRAINTS).max_by(|&i, &j| {
            cross(&axis, &self.normals[i])
                .abs()
                .total_cmp(&cross(&axis, &self.normals[j]).abs())
        })?;
        let mut basis = [strongest, strongest + CABLES, transverse];
        let row = |k: usize| Vector3::new(self.normals[k].x, self.normals[k].y, 1.0);
        let scale = self.offsets.iter().fold(1.0_f64, |m, c| m.max(c.abs()));
        for _ in 0..MAX_SIMPLEX_ITERATIONS {
            let m = Matrix3::from_rows(&basis.map(|k| row(k).transpose()));
            let inverse = m.try_inverse()?;
            // Primal vertex: rows of the basis hold with equality.
            let vertex = inverse
                * Vector3::new(
                    self.offsets[basis[0]],
                    self.offsets[basis[1]],
                    self.offsets[basis[2]],
                );
            let (lambda, s) = (Vector2::new(vertex.x, vertex.y), vertex.z);
            if s < floor {
                return Some((s, lambda));
            }
            let entering = (0..CONSTRAINTS).find(|&k| {
                !basis.contains(&k)
                    && self.offsets[k] - self.normals[k].dot(&lambda) - s < -1e-12 * scale
            });
            let Some(entering) = entering else {
                return Some((s, lambda));
            };
            // Dual values μ_B = M⁻ᵀ e₃ and the direction d = M⁻ᵀ a_entering.
            let inverse_t = inverse.transpose();
            let mu = inverse_t * Vector3::z();
            let d = inverse_t * row(entering);
            let leaving = (0..3).filter(|&j| d[j] > 1e-12).min_by(|&a, &b| {
                (mu[a] / d[a])
                    .total_cmp(&(mu[b] / d[b]))
                    .then(basis[a].cmp(&basis[b]))
            })?;
            basis[leaving] = entering;
        }
        None
    }
}

/// A simplex over 16 constraints in 3 variables ends in a handful of pivots; this many means
/// numerical trouble.
const MAX_SIMPLEX_ITERATIONS: usize = 64;

/// Gauss–Jordan elimination of `W·t = −w` (6 × 8) with complete pivoting: returns the
/// minimum-norm solution `t_p = −W⁺w` and an orthonormal basis N of the null space of W, or
/// `None` if W is rank deficient. About 300 multiply-adds, a third of a Householder QR with an
/// explicit Q.
fn null_space(
    structure_transposed: &SMatrix<f64, CABLES, 6>,
    wrench: &SVector<f64, 6>,
) -> Option<(Tensions, SMatrix<f64, CABLES, 2>)> {
    // Rows of W as plain arrays: a row operation is one contiguous 8-wide loop.
    let mut a = [[0.0; CABLES]; 6];
    for (r, row) in a.iter_mut().enumerate() {
        for (c, entry) in row.iter_mut().enumerate() {
            *entry = structure_transposed[(c, r)];
        }
    }
    let mut b: [f64; 6] = (-wrench).into();
    let mut is_pivot = [false; CABLES];
    let mut pivot_column = [0; 6];
    let scale = structure_transposed.amax();
    for k in 0..6 {
        // Largest remaining entry among rows k.. and non-pivot columns.
        let (mut row, mut column, mut best) = (k, 0, -1.0);
        for (i, entries) in a.iter().enumerate().skip(k) {
            for (j, entry) in entries.iter().enumerate() {
                if !is_pivot[j] && entry.abs() > best {
                    (row, column, best) = (i, j, entry.abs());
                }
            }
        }
        if best <= RANK_TOLERANCE * scale {
            return None;
        }
        a.swap(k, row);
        b.swap(k, row);
        is_pivot[column] = true;
        pivot_column[k] = column;
        let inverse = 1.0 / a[k][column];
        for entry in &mut a[k] {
            *entry *= inverse;
        }
        b[k] *= inverse;
        let pivot_row = a[k];
        for i in (0..6).filter(|&i| i != k) {
            let factor = a[i][column];
            if factor != 0.0 {
                for (entry, pivot) in a[i].iter_mut().zip(&pivot_row) {
                    *entry -= factor * pivot;
                }
                b[i] -= factor * b[k];
            }
        }
    }
    // Now t_pivot(k) + Σ_free a[k, f]·t_f = b[k]: one solution with free tensions zero, and one
    // null vector per free column.
    let mut particular = Tensions::zeros();
    let mut null_vectors = [Tensions::zeros(); 2];
    let mut free = [0; 2];
    for (slot, j) in free.iter_mut().zip((0..CABLES).filter(|&j| !is_pivot[j])) {
        *slot = j;
    }
    for k in 0..6 {
        particular[pivot_column[k]] = b[k];
        for (v, &f) in null_vectors.iter_mut().zip(&free) {
            v[pivot_column[k]] = -a[k][f];
        }
    }
    for (v, &f) in null_vectors.iter_mut().zip(&free) {
        v[f] = 1.0;
    }
    // Orthonormal basis (Gram–Schmidt, the second vector cleaned twice).
    let first = null_vectors[0].try_normalize(f64::MIN_POSITIVE)?;
    let mut second = null_vectors[1];
    second -= first * first.dot(&second);
    second -= first * first.dot(&second);
    let second = second.try_normalize(f64::MIN_POSITIVE)?;
    // The minimum-norm solution is the one orthogonal to the null space.
    particular -= first * first.dot(&particular) + second * second.dot(&particular);
    Some((
        particular,
        SMatrix::<f64, CABLES, 2>::from_columns(&[first, second]),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{CableGeometry, Pose, Robot};

    impl NullSpaceProblem {
        /// Slack of the tightest limit at λ: `min_i min(t_i − t_min_i, t_max_i − t_i)`.
        fn slack(&self, lambda: &Vector2<f64>) -> f64 {
            self.normals
                .iter()
                .zip(&self.offsets)
                .map(|(n, &c)| c - n.dot(lambda))
                .fold(f64::INFINITY, f64::min)
        }

        /// Reference margin by brute force: every triple of limits with equal slacks.
        fn margin_by_enumeration(&self) -> f64 {
            let mut best = f64::NEG_INFINITY;
            for a in 0..CONSTRAINTS {
                for b in a + 1..CONSTRAINTS {
                    for c in b + 1..CONSTRAINTS {
                        let m = nalgebra::Matrix2::from_rows(&[
                            (self.normals[b] - self.normals[a]).transpose(),
                            (self.normals[c] - self.normals[a]).transpose(),
                        ]);
                        let rhs = Vector2::new(
                            self.offsets[b] - self.offsets[a],
                            self.offsets[c] - self.offsets[a],
                        );
                        if let Some(inv) = m.try_inverse() {
                            best = best.max(self.slack(&(inv * rhs)));
                        }
                    }
                }
            }
            best
        }
    }

    #[test]
    fn simplex_margin_equals_brute_force_enumeration() {
        let robot =
            Robot::from_yaml(include_str!("../../../../params/robots/thesis_8cable.yaml")).unwrap();
        let lower = SVector::repeat(20.0);
        let upper = SVector::repeat(120.0);
        let mut checked = 0;
        // A deterministic sweep through and beyond the workspace, level and tilted.
        for ix in 0..15 {
            for iy in 0..15 {
                for (iz, tilt) in [(0, 0.0), (1, 0.15), (2, -0.2)] {
                    let p = [
                        0.25 + 0.46 * ix as f64,
                        0.3 + 0.45 * iy as f64,
                        2.0 + 2.0 * iz as f64,
                    ];
                    let pose = Pose::from_xyz_rpy(p, [tilt, -tilt, 0.5 * tilt]);
                    let w = CableGeometry::compute(&robot, &pose, &robot.home_heights()).structure;
                    let wt = SMatrix::<f64, CABLES, 6>::from_fn(|i, r| w[(r, i)]);
                    let problem =
                        NullSpaceProblem::new(&wt, &robot.applied_wrench(), &lower, &upper)
                            .unwrap();
                    let (margin, lambda) = problem.margin().unwrap();
                    let reference = problem.margin_by_enumeration();
                    assert!(
                        (margin - reference).abs() < 1e-9,
                        "{margin} vs {reference} at {p:?}"
                    );
                    assert!((problem.slack(&lambda) - margin).abs() < 1e-9);
                    // Stopped at a floor: the margin itself above it, a bound between the
                    // margin and the floor below it.
                    for floor in [0.0, margin - 1.0, margin + 1.0] {
                        let (stopped, _) = problem.margin_unless_below(floor).unwrap();
                        if margin >= floor {
                            assert_eq!(stopped, margin);
                        } else {
                            assert!(stopped < floor && stopped >= margin - 1e-9);
                        }
                    }
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, 675);
    }
}
