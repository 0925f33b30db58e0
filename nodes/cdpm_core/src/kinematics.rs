//! Inverse kinematics (closed form, eq. 3-8) and the structure matrix (eq. 3-9…3-11).
//!
//! Cable i runs from its carriage `A_i = (rail x, rail y, z_i)` to the platform anchor
//! `B_i = p + R·b_i`. Its length is `ρ_i = ‖A_i − B_i‖` and its unit vector
//! `u_i = (A_i − B_i)/ρ_i` points from the platform toward the carriage, the direction in which
//! the cable pulls. Column i of the structure matrix W is `[u_i; (R·b_i) × u_i]`, so that the
//! platform is in equilibrium when `W·t + w = 0`.

use nalgebra::{Matrix3xX, Matrix6xX, Point3, Vector3};

use crate::{Pose, Robot};

/// A cable shorter than this (m) has no defined direction; its column of W is zero.
const DEGENERATE_LENGTH_M: f64 = 1e-12;

/// Geometry of every cable at one pose and one carriage configuration. Buffers are sized once
/// for a robot and overwritten by [`CableGeometry::update`], which allocates nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct CableGeometry {
    /// Carriage points `A_i` (world, m), one column per cable.
    pub carriages: Matrix3xX<f64>,
    /// Platform anchor points `B_i` (world, m).
    pub anchors: Matrix3xX<f64>,
    /// Anchor offsets `R·b_i` from the platform origin (world axes, m).
    pub anchor_offsets: Matrix3xX<f64>,
    /// Cable lengths `ρ_i` (m).
    pub lengths: Vec<f64>,
    /// Unit vectors `u_i` from anchor to carriage (zero for a degenerate cable).
    pub directions: Matrix3xX<f64>,
    /// Structure matrix W (6 × n): force rows (N per N of tension), moment rows (m).
    pub structure: Matrix6xX<f64>,
    /// Cable i as `A_i + [0, 1]·d_i` with `d_i = B_i − A_i`: the form the pair distances use.
    pub(crate) segments: Vec<crate::distance::SegmentParts>,
}

impl CableGeometry {
    /// Zeroed buffers for `robot`.
    pub fn new(robot: &Robot) -> Self {
        let n = robot.cable_count();
        Self {
            carriages: Matrix3xX::zeros(n),
            anchors: Matrix3xX::zeros(n),
            anchor_offsets: Matrix3xX::zeros(n),
            lengths: vec![0.0; n],
            directions: Matrix3xX::zeros(n),
            structure: Matrix6xX::zeros(n),
            segments: vec![crate::distance::SegmentParts::default(); n],
        }
    }

    /// Inverse kinematics of `robot` at `pose` with carriage heights `heights` (m, one per
    /// cable). Allocation-free.
    pub fn update(&mut self, robot: &Robot, pose: &Pose, heights: &[f64]) {
        debug_assert_eq!(heights.len(), robot.cable_count());
        for (i, (cable, &z)) in robot.cables.iter().zip(heights).enumerate() {
            let carriage = Vector3::new(cable.rail_xy.x, cable.rail_xy.y, z);
            let offset = pose.orientation * cable.anchor;
            let anchor = pose.position + offset;
            let span = carriage - anchor;
            let length = span.norm();
            let u = if length > DEGENERATE_LENGTH_M {
                span / length
            } else {
                Vector3::zeros()
            };
            self.carriages.set_column(i, &carriage);
            self.anchors.set_column(i, &anchor);
            self.anchor_offsets.set_column(i, &offset);
            self.lengths[i] = length;
            self.directions.set_column(i, &u);
            self.segments[i] = crate::distance::SegmentParts {
                start: Point3::from(carriage),
                direction: -span,
                length_squared: length * length,
            };
            let moment = offset.cross(&u);
            let mut column = self.structure.column_mut(i);
            column.fixed_rows_mut::<3>(0).copy_from(&u);
            column.fixed_rows_mut::<3>(3).copy_from(&moment);
        }
    }

    /// Inverse kinematics into fresh buffers.
    pub fn compute(robot: &Robot, pose: &Pose, heights: &[f64]) -> Self {
        let mut geometry = Self::new(robot);
        geometry.update(robot, pose, heights);
        geometry
    }

    /// Number of cables.
    pub fn cable_count(&self) -> usize {
        self.lengths.len()
    }

    /// The parameter in [0, 1] along cable `cable`, from its carriage, of the point of the
    /// cable nearest `point` (its projection, clamped to the segment).
    pub fn parameter_of(&self, cable: usize, point: &nalgebra::Point3<f64>) -> f64 {
        let start = self.carriages.column(cable);
        let span = self.anchors.column(cable) - start;
        let squared = span.norm_squared();
        if squared > 0.0 {
            ((point.coords - start).dot(&span) / squared).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// Cable `i` as a segment from its carriage to its platform anchor.
    pub fn segment(&self, i: usize) -> crate::distance::Segment {
        crate::distance::Segment {
            start: Point3::from(self.carriages.column(i).into_owned()),
            end: Point3::from(self.anchors.column(i).into_owned()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Robot;

    fn thesis() -> Robot {
        Robot::from_yaml(include_str!("../../../params/robots/thesis_8cable.yaml")).unwrap()
    }

    #[test]
    fn thesis_centre_pose_lengths_by_hand() {
        // Platform at (3.5, 3.5, 4), level. Cable 1: A = (0, 0, 7.5), B = (3.35, 3.25, 3.75),
        // ρ² = 3.35² + 3.25² + 3.75² = 35.8475.
        // Cable 2: A = (0, 0, 0.5), B = (3.25, 3.35, 4.25), ρ² = 3.25² + 3.35² + 3.75².
        let robot = thesis();
        let pose = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]);
        let g = CableGeometry::compute(&robot, &pose, &robot.home_heights());
        let expected = 35.8475_f64.sqrt();
        for i in 0..8 {
            assert!((g.lengths[i] - expected).abs() < 1e-12, "cable {}", i + 1);
        }
        let u1 = g.directions.column(0);
        assert!((u1 - Vector3::new(-3.35, -3.25, 3.75) / expected).norm() < 1e-14);
    }

    #[test]
    fn structure_matrix_columns_are_force_and_moment() {
        let robot = thesis();
        let pose = Pose::from_xyz_rpy([3.1, 4.2, 3.9], [0.1, -0.2, 0.3]);
        let g = CableGeometry::compute(&robot, &pose, &robot.home_heights());
        for i in 0..8 {
            let u = g.directions.column(i).into_owned();
            assert!((u.norm() - 1.0).abs() < 1e-14);
            let r = pose.orientation * robot.cables[i].anchor;
            let col = g.structure.column(i);
            assert!((col.fixed_rows::<3>(0) - u).norm() < 1e-15);
            assert!((col.fixed_rows::<3>(3) - r.cross(&u)).norm() < 1e-15);
            // Moment of a unit force along the cable, applied at B_i, about the origin p.
            let b = g.anchors.column(i) - pose.position;
            assert!((b.cross(&u) - r.cross(&u)).norm() < 1e-14);
        }
    }

    #[test]
    fn length_changes_match_the_negative_transposed_structure_matrix() {
        // dρ/dp = −u and dρ/dθ = −(R b) × u: the FK Jacobian is −Wᵀ (finite differences).
        let robot = thesis();
        let heights = robot.home_heights();
        let pose = Pose::from_xyz_rpy([2.9, 3.7, 4.1], [0.05, 0.1, -0.2]);
        let g = CableGeometry::compute(&robot, &pose, &heights);
        let h = 1e-6;
        for k in 0..6 {
            let mut delta = nalgebra::Vector6::zeros();
            delta[k] = h;
            let moved = Pose {
                position: pose.position + delta.fixed_rows::<3>(0),
                orientation: nalgebra::UnitQuaternion::from_scaled_axis(
                    delta.fixed_rows::<3>(3).into_owned(),
                ) * pose.orientation,
            };
            let g2 = CableGeometry::compute(&robot, &moved, &heights);
            for i in 0..8 {
                let numeric = (g2.lengths[i] - g.lengths[i]) / h;
                let analytic = -g.structure[(k, i)];
                assert!((numeric - analytic).abs() < 1e-5, "k={k} i={i}");
            }
        }
    }

    #[test]
    fn degenerate_cable_has_zero_column_not_nan() {
        let robot = thesis();
        let mut heights = robot.home_heights();
        // Put the platform so that anchor 1 sits on carriage 1.
        let b1 = robot.cables[0].anchor;
        let pose = Pose::from_position(Vector3::new(0.0, 0.0, 7.5) - b1);
        heights[0] = 7.5;
        let g = CableGeometry::compute(&robot, &pose, &heights);
        assert!(g.lengths[0] < 1e-12);
        assert!(g.structure.iter().all(|v| v.is_finite()));
        assert_eq!(g.structure.column(0).norm(), 0.0);
    }
}
