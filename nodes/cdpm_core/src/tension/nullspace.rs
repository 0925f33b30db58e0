//! The exact fast method for degree of redundancy 2 (n = 8 cables on 6 DOF; Gouttefarde et al.,
//! IEEE T-RO 2015, thesis ref. [18]).
//!
//! Every equilibrium is `t = t_p + N·λ` with `t_p = −W⁺w` the minimum-norm particular solution
//! and `N` an orthonormal basis of the null space of W (8 × 2). The limits
//! `t_min ≤ t_p + N·λ ≤ t_max` cut a convex polygon out of the λ-plane. Because `t_p ⊥ N`,
//! `‖t‖² = ‖t_p‖² + ‖λ‖²`: the minimum-norm tensions are the polygon's point closest to the
//! origin, the centred ones its point closest to `Nᵀ·t_mid`. The margin (largest s with
//! `t_min + s ≤ t ≤ t_max − s`) is a three-variable LP whose optimum is a vertex where three of
//! the 16 limit distances are equal and, by its optimality condition, the three constraint
//! normals hold the origin in their convex hull; the triples among the 560 that pass this test
//! are solved. Fixed-size arithmetic only: nothing is allocated.

use nalgebra::{SMatrix, SVector, Vector2};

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

    /// Keeps the part with `normal·λ ≤ offset` (Sutherland–Hodgman for one edge).
    fn clip(&self, normal: &Vector2<f64>, offset: f64) -> Self {
        let mut out = Self {
            vertices: [Vector2::zeros(); MAX_VERTICES],
            len: 0,
        };
        for k in 0..self.len {
            let a = self.vertices[k];
            let b = self.vertices[(k + 1) % self.len];
            let (da, db) = (normal.dot(&a) - offset, normal.dot(&b) - offset);
            if da <= 0.0 {
                out.push(a);
            }
            if (da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0) {
                out.push(a + (b - a) * (da / (da - db)));
            }
        }
        out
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
        // Wᵀ = Q·R, so W = Rᵀ·Qᵀ and range(Wᵀ) = range(Q).
        let qr = structure_transposed.qr();
        let q = qr.q();
        let r = qr.r();
        let diagonal = r.diagonal().abs();
        if diagonal.min() <= RANK_TOLERANCE * diagonal.max().max(f64::MIN_POSITIVE) {
            return None;
        }
        // W·t = −w with t = Q·y: Rᵀ·y = −w.
        let y = r.tr_solve_upper_triangular(&(-wrench))?;
        let particular = q * y;
        // Null space of W = orthogonal complement of range(Q): the two strongest columns of
        // I − Q·Qᵀ, orthonormalised (twice, for accuracy).
        let projector = SMatrix::<f64, CABLES, CABLES>::identity() - q * q.transpose();
        let first = strongest_column(&projector, None)?;
        let second = strongest_column(&projector, Some(&first))?;
        let basis = SMatrix::<f64, CABLES, 2>::from_columns(&[first, second]);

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
        for (normal, &offset) in self.normals.iter().zip(&self.offsets) {
            polygon = polygon.clip(normal, offset);
            if polygon.len == 0 {
                break;
            }
        }
        polygon
    }

    /// True when some λ satisfies every limit.
    pub fn is_feasible(&self) -> bool {
        self.feasible_polygon().len > 0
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

    /// Slack of the tightest limit at λ: `min_i min(t_i − t_min_i, t_max_i − t_i)`.
    fn slack(&self, lambda: &Vector2<f64>) -> f64 {
        self.normals
            .iter()
            .zip(&self.offsets)
            .map(|(n, &c)| c - n.dot(lambda))
            .fold(f64::INFINITY, f64::min)
    }

    /// The margin and a λ that attains it: `max_λ min_k (offset_k − normal_k·λ)`.
    pub fn margin(&self) -> (f64, Vector2<f64>) {
        let mut best = (f64::NEG_INFINITY, Vector2::zeros());
        for a in 0..CONSTRAINTS {
            for b in a + 1..CONSTRAINTS {
                for c in b + 1..CONSTRAINTS {
                    if !surrounds_origin(&self.normals[a], &self.normals[b], &self.normals[c]) {
                        continue;
                    }
                    // Slacks of a, b and c equal: (n_b − n_a)·λ = c_b − c_a, same for c.
                    let m = nalgebra::Matrix2::from_rows(&[
                        (self.normals[b] - self.normals[a]).transpose(),
                        (self.normals[c] - self.normals[a]).transpose(),
                    ]);
                    let rhs = Vector2::new(
                        self.offsets[b] - self.offsets[a],
                        self.offsets[c] - self.offsets[a],
                    );
                    let Some(lambda) = m.try_inverse().map(|inv| inv * rhs) else {
                        continue;
                    };
                    let slack = self.slack(&lambda);
                    if slack > best.0 {
                        best = (slack, lambda);
                    }
                }
            }
        }
        best
    }
}

/// True when the origin lies in the triangle (possibly degenerate) spanned by `a`, `b`, `c`:
/// the KKT condition `Σ μ_k n_k = 0, μ ≥ 0` of a vertex optimum of the margin LP.
fn surrounds_origin(a: &Vector2<f64>, b: &Vector2<f64>, c: &Vector2<f64>) -> bool {
    const EPS: f64 = 1e-12;
    let cross = |u: &Vector2<f64>, v: &Vector2<f64>| u.x * v.y - u.y * v.x;
    let (ab, bc, ca) = (cross(a, b), cross(b, c), cross(c, a));
    (ab >= -EPS && bc >= -EPS && ca >= -EPS) || (ab <= EPS && bc <= EPS && ca <= EPS)
}

fn strongest_column(
    projector: &SMatrix<f64, CABLES, CABLES>,
    orthogonal_to: Option<&SVector<f64, CABLES>>,
) -> Option<SVector<f64, CABLES>> {
    let mut best: Option<SVector<f64, CABLES>> = None;
    for column in projector.column_iter() {
        let mut v = column.into_owned();
        if let Some(u) = orthogonal_to {
            v -= u * u.dot(&v);
            v -= u * u.dot(&v);
        }
        if best.is_none_or(|b| v.norm_squared() > b.norm_squared()) {
            best = Some(v);
        }
    }
    best.and_then(|v| v.try_normalize(1e-6))
}
