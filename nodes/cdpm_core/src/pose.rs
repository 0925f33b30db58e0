//! Platform pose: position of the platform origin and its orientation, world frame.

use nalgebra::{UnitQuaternion, Vector3};

/// Pose of the platform frame in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position of the platform origin (m).
    pub position: Vector3<f64>,
    /// Orientation of the platform frame.
    pub orientation: UnitQuaternion<f64>,
}

impl Pose {
    /// Pose from a position and REP-103 fixed-axis angles (rad):
    /// `R = Rz(yaw)·Ry(pitch)·Rx(roll)`.
    pub fn from_xyz_rpy(position: [f64; 3], [roll, pitch, yaw]: [f64; 3]) -> Self {
        Self {
            position: Vector3::from(position),
            // nalgebra applies roll about X first, then pitch about Y, then yaw about Z, all
            // about fixed axes: exactly Rz·Ry·Rx (checked in the tests below).
            orientation: UnitQuaternion::from_euler_angles(roll, pitch, yaw),
        }
    }

    /// A pure translation.
    pub fn from_position(position: Vector3<f64>) -> Self {
        Self {
            position,
            orientation: UnitQuaternion::identity(),
        }
    }

    /// How far `other` is: the distance between the positions (m) plus the angle between the
    /// orientations (rad, as metres at a 1 m lever).
    pub fn distance_to(&self, other: &Pose) -> f64 {
        (self.position - other.position).norm() + self.orientation.angle_to(&other.orientation)
    }

    /// REP-103 roll, pitch, yaw (rad) of the orientation.
    pub fn rpy(&self) -> [f64; 3] {
        let (roll, pitch, yaw) = self.orientation.euler_angles();
        [roll, pitch, yaw]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Rotation3};

    #[test]
    fn distance_adds_the_angle_to_the_position_gap() {
        let a = Pose::from_xyz_rpy([1.0, 2.0, 3.0], [0.0; 3]);
        let b = Pose::from_xyz_rpy([4.0, 6.0, 3.0], [0.0, 0.0, 0.5]);
        assert!((a.distance_to(&b) - 5.5).abs() < 1e-12);
        assert_eq!(b.distance_to(&b), 0.0);
    }

    fn rx(a: f64) -> Matrix3<f64> {
        let (s, c) = a.sin_cos();
        Matrix3::new(1., 0., 0., 0., c, -s, 0., s, c)
    }
    fn ry(a: f64) -> Matrix3<f64> {
        let (s, c) = a.sin_cos();
        Matrix3::new(c, 0., s, 0., 1., 0., -s, 0., c)
    }
    fn rz(a: f64) -> Matrix3<f64> {
        let (s, c) = a.sin_cos();
        Matrix3::new(c, -s, 0., s, c, 0., 0., 0., 1.)
    }

    #[test]
    fn rpy_is_rz_ry_rx_with_hand_written_matrices() {
        let (roll, pitch, yaw) = (0.3, -0.7, 1.9);
        let pose = Pose::from_xyz_rpy([0.0; 3], [roll, pitch, yaw]);
        let expected = rz(yaw) * ry(pitch) * rx(roll);
        let got: Rotation3<f64> = pose.orientation.to_rotation_matrix();
        assert!((got.matrix() - expected).abs().max() < 1e-15);
        let back = pose.rpy();
        assert!((back[0] - roll).abs() < 1e-12);
        assert!((back[1] - pitch).abs() < 1e-12);
        assert!((back[2] - yaw).abs() < 1e-12);
    }

    #[test]
    fn yaw_quarter_turn_maps_x_to_y() {
        let pose = Pose::from_xyz_rpy([0.0; 3], [0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let v = pose.orientation * Vector3::x();
        assert!((v - Vector3::y()).norm() < 1e-15);
    }
}
