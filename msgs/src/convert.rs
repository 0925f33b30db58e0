//! Conversions between the geometry messages and nalgebra.
//!
//! Message → nalgebra is fallible where the message can hold what nalgebra cannot: a quaternion
//! that is not finite or not of unit length. ROS publishers normalise in single or double
//! precision, so a norm within [`UNIT_NORM_TOLERANCE`] of 1 is accepted and renormalised.

use nalgebra as na;
use thiserror::Error;

use crate::geometry_msgs::{Point, Pose, Quaternion, Transform, Vector3, Wrench};

/// Largest accepted |‖q‖ − 1| for an orientation quaternion.
pub const UNIT_NORM_TOLERANCE: f64 = 1e-3;

/// Why a message cannot become a nalgebra value.
#[derive(Debug, Error, PartialEq)]
pub enum ConversionError {
    /// A coordinate is NaN or infinite.
    #[error("{field} is not finite ({value})")]
    NotFinite {
        /// Which coordinate.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// The quaternion is too far from unit length to be a rotation.
    #[error("orientation quaternion has norm {norm}, not 1 (±{UNIT_NORM_TOLERANCE})")]
    NotUnitQuaternion {
        /// Its norm.
        norm: f64,
    },
}

fn finite(field: &'static str, value: f64) -> Result<f64, ConversionError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ConversionError::NotFinite { field, value })
    }
}

impl From<na::Point3<f64>> for Point {
    fn from(p: na::Point3<f64>) -> Self {
        Self {
            x: p.x,
            y: p.y,
            z: p.z,
        }
    }
}

impl From<Point> for na::Point3<f64> {
    fn from(p: Point) -> Self {
        Self::new(p.x, p.y, p.z)
    }
}

impl From<na::Vector3<f64>> for Vector3 {
    fn from(v: na::Vector3<f64>) -> Self {
        Self {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

impl From<Vector3> for na::Vector3<f64> {
    fn from(v: Vector3) -> Self {
        Self::new(v.x, v.y, v.z)
    }
}

impl From<na::UnitQuaternion<f64>> for Quaternion {
    fn from(q: na::UnitQuaternion<f64>) -> Self {
        Self {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        }
    }
}

/// Field names of a pose's quaternion, and of a transform's, for error messages (w, x, y, z).
const ORIENTATION: [&str; 4] = [
    "orientation.w",
    "orientation.x",
    "orientation.y",
    "orientation.z",
];
const ROTATION: [&str; 4] = ["rotation.w", "rotation.x", "rotation.y", "rotation.z"];

fn unit_quaternion(
    q: Quaternion,
    names: [&'static str; 4],
) -> Result<na::UnitQuaternion<f64>, ConversionError> {
    let q = na::Quaternion::new(
        finite(names[0], q.w)?,
        finite(names[1], q.x)?,
        finite(names[2], q.y)?,
        finite(names[3], q.z)?,
    );
    let norm = q.norm();
    if (norm - 1.0).abs() > UNIT_NORM_TOLERANCE {
        return Err(ConversionError::NotUnitQuaternion { norm });
    }
    // A quaternion that is unit to rounding keeps its exact components, so a pose sent and
    // received is bit for bit the pose computed.
    if (norm - 1.0).abs() <= 4.0 * f64::EPSILON {
        return Ok(na::UnitQuaternion::new_unchecked(q));
    }
    Ok(na::UnitQuaternion::from_quaternion(q))
}

impl TryFrom<Quaternion> for na::UnitQuaternion<f64> {
    type Error = ConversionError;

    fn try_from(q: Quaternion) -> Result<Self, ConversionError> {
        unit_quaternion(q, ORIENTATION)
    }
}

impl From<na::Isometry3<f64>> for Pose {
    fn from(iso: na::Isometry3<f64>) -> Self {
        Self {
            position: na::Point3::from(iso.translation.vector).into(),
            orientation: iso.rotation.into(),
        }
    }
}

impl TryFrom<Pose> for na::Isometry3<f64> {
    type Error = ConversionError;

    fn try_from(pose: Pose) -> Result<Self, ConversionError> {
        let p = pose.position;
        let translation = na::Translation3::new(
            finite("position.x", p.x)?,
            finite("position.y", p.y)?,
            finite("position.z", p.z)?,
        );
        Ok(Self::from_parts(translation, pose.orientation.try_into()?))
    }
}

impl From<na::Isometry3<f64>> for Transform {
    fn from(iso: na::Isometry3<f64>) -> Self {
        Self {
            translation: iso.translation.vector.into(),
            rotation: iso.rotation.into(),
        }
    }
}

impl TryFrom<Transform> for na::Isometry3<f64> {
    type Error = ConversionError;

    fn try_from(transform: Transform) -> Result<Self, ConversionError> {
        let t = transform.translation;
        let translation = na::Translation3::new(
            finite("translation.x", t.x)?,
            finite("translation.y", t.y)?,
            finite("translation.z", t.z)?,
        );
        Ok(Self::from_parts(
            translation,
            unit_quaternion(transform.rotation, ROTATION)?,
        ))
    }
}

/// A wrench as nalgebra's 6-vector `[force; torque]`, the order of the structure matrix's rows.
impl From<na::Vector6<f64>> for Wrench {
    fn from(w: na::Vector6<f64>) -> Self {
        Self {
            force: na::Vector3::new(w[0], w[1], w[2]).into(),
            torque: na::Vector3::new(w[3], w[4], w[5]).into(),
        }
    }
}

impl From<Wrench> for na::Vector6<f64> {
    fn from(w: Wrench) -> Self {
        Self::new(
            w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn isometry() -> impl Strategy<Value = na::Isometry3<f64>> {
        (
            prop::array::uniform3(-10.0..10.0f64),
            prop::array::uniform3(-3.1..3.1f64),
        )
            .prop_map(|(t, rpy)| {
                na::Isometry3::from_parts(
                    na::Translation3::new(t[0], t[1], t[2]),
                    na::UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
                )
            })
    }

    proptest! {
        #[test]
        fn pose_round_trips(iso in isometry()) {
            let back: na::Isometry3<f64> = Pose::from(iso).try_into().unwrap();
            prop_assert!((back.translation.vector - iso.translation.vector).norm() == 0.0);
            prop_assert_eq!(back.rotation, iso.rotation, "bit for bit");
        }

        #[test]
        fn transform_round_trips(iso in isometry()) {
            let back: na::Isometry3<f64> = Transform::from(iso).try_into().unwrap();
            prop_assert!((back.translation.vector - iso.translation.vector).norm() == 0.0);
            prop_assert!(back.rotation.angle_to(&iso.rotation) < 1e-12);
        }

        #[test]
        fn wrench_round_trips(w in prop::array::uniform6(-1e3..1e3f64)) {
            let w = na::Vector6::from_row_slice(&w);
            prop_assert_eq!(na::Vector6::from(Wrench::from(w)), w);
        }

        #[test]
        fn point_and_vector_round_trip(c in prop::array::uniform3(-1e6..1e6f64)) {
            let p = na::Point3::new(c[0], c[1], c[2]);
            prop_assert_eq!(na::Point3::from(Point::from(p)), p);
            prop_assert_eq!(na::Vector3::from(Vector3::from(p.coords)), p.coords);
        }
    }

    #[test]
    fn message_quaternion_maps_to_nalgebra_components() {
        // A quarter turn about z: (x, y, z, w) = (0, 0, sin 45°, cos 45°).
        let half = std::f64::consts::FRAC_PI_4;
        let q = Quaternion {
            x: 0.0,
            y: 0.0,
            z: half.sin(),
            w: half.cos(),
        };
        let rotation: na::UnitQuaternion<f64> = q.try_into().unwrap();
        let turned = rotation * na::Vector3::x();
        assert!((turned - na::Vector3::y()).norm() < 1e-15);
        assert_eq!(
            Quaternion::default(),
            Quaternion::from(na::UnitQuaternion::identity())
        );
    }

    #[test]
    fn a_nearly_unit_quaternion_is_renormalised() {
        let q = Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0005,
        };
        let rotation: na::UnitQuaternion<f64> = q.try_into().unwrap();
        assert_eq!(rotation.w, 1.0);
    }

    #[test]
    fn bad_orientations_are_refused_with_the_reason() {
        let zero = Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 0.0,
        };
        let err = na::UnitQuaternion::try_from(zero).unwrap_err();
        assert_eq!(err, ConversionError::NotUnitQuaternion { norm: 0.0 });
        assert_eq!(
            err.to_string(),
            "orientation quaternion has norm 0, not 1 (±0.001)"
        );
        let nan = Quaternion {
            x: f64::NAN,
            ..Quaternion::default()
        };
        assert!(matches!(
            na::UnitQuaternion::try_from(nan),
            Err(ConversionError::NotFinite {
                field: "orientation.x",
                ..
            })
        ));
        let pose = Pose {
            position: Point {
                x: 0.0,
                y: f64::INFINITY,
                z: 0.0,
            },
            ..Pose::default()
        };
        let err = na::Isometry3::try_from(pose).unwrap_err();
        assert_eq!(err.to_string(), "position.y is not finite (inf)");
        let turned = Transform {
            rotation: Quaternion {
                z: f64::NAN,
                ..Quaternion::default()
            },
            ..Transform::default()
        };
        let err = na::Isometry3::try_from(turned).unwrap_err();
        assert_eq!(err.to_string(), "rotation.z is not finite (NaN)");
    }
}
