//! A scripted operator (thesis 5.2, Fig. 22): a person standing at one place, facing one way,
//! whose right arm moves between keyframes. The offline runs and `cdpm_human_sim` play the same
//! script, so a lockstep run over DDS sees the same joints as its offline twin.
//!
//! ```yaml
//! id: operator_1
//! stand: [5.6, 0.4]      # world x, y under the pelvis (m)
//! facing_deg: 135        # the way the operator faces, from +x toward +y
//! height_m: 1.75         # optional; the body scales with it
//! right_arm:             # world frame (m), linear between keyframes, held before and after
//!   - {t: 0.0, elbow: [5.6, 0.2, 1.15], wrist: [5.65, 0.2, 0.9]}
//!   - {t: 9.0, elbow: [5.8, 0.5, 1.2], wrist: [6.0, 0.7, 1.1]}
//! ```

use std::path::Path;

use nalgebra::{Point3, Vector3};
use serde::Deserialize;

use super::{Joint, Skeleton};

/// Why an operator script was refused: the file and the field.
#[derive(Debug, thiserror::Error)]
#[error("{source_name}: {reason}")]
pub struct OperatorError {
    /// File name.
    pub source_name: String,
    /// What is wrong, naming the field.
    pub reason: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct OperatorFile {
    id: String,
    stand: [f64; 2],
    facing_deg: f64,
    #[serde(default = "default_height")]
    height_m: f64,
    right_arm: Vec<Keyframe>,
}

fn default_height() -> f64 {
    1.75
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
struct Keyframe {
    t: f64,
    elbow: [f64; 3],
    wrist: [f64; 3],
}

/// The joints of a 1.75 m person standing at the origin facing +x (body frame: forward, left,
/// up; m), but for the right elbow and wrist, which the script moves.
const BODY: [(Joint, [f64; 3]); 13] = [
    (Joint::Pelvis, [0.0, 0.0, 0.95]),
    (Joint::Neck, [0.0, 0.0, 1.50]),
    (Joint::Head, [0.0, 0.0, 1.68]),
    (Joint::LeftShoulder, [0.0, 0.20, 1.45]),
    (Joint::LeftElbow, [0.0, 0.22, 1.15]),
    (Joint::LeftWrist, [0.05, 0.22, 0.90]),
    (Joint::RightShoulder, [0.0, -0.20, 1.45]),
    (Joint::LeftHip, [0.0, 0.10, 0.95]),
    (Joint::LeftKnee, [0.0, 0.11, 0.50]),
    (Joint::LeftAnkle, [0.0, 0.11, 0.08]),
    (Joint::RightHip, [0.0, -0.10, 0.95]),
    (Joint::RightKnee, [0.0, -0.11, 0.50]),
    (Joint::RightAnkle, [0.0, -0.11, 0.08]),
];

/// A scripted operator.
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptedOperator {
    /// The person's id, as a tracker would give it.
    pub id: String,
    /// The still joints, world frame.
    body: Vec<(Joint, Point3<f64>)>,
    /// The right arm's keyframes: time (s), elbow, wrist.
    right_arm: Vec<(f64, Point3<f64>, Point3<f64>)>,
}

impl ScriptedOperator {
    /// Reads a script.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, OperatorError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| OperatorError {
            source_name: name.clone(),
            reason: e.to_string(),
        })?;
        Self::from_yaml(&text, &name)
    }

    /// Parses a script; `source_name` prefixes errors.
    pub fn from_yaml(text: &str, source_name: &str) -> Result<Self, OperatorError> {
        let fail = |reason: String| OperatorError {
            source_name: source_name.to_owned(),
            reason,
        };
        let deserializer = serde_norway::Deserializer::from_str(text);
        let file: OperatorFile = serde_path_to_error::deserialize(deserializer)
            .map_err(|e| fail(format!("{}: {}", e.path(), e.inner())))?;
        let finite = |field: String, values: &[f64]| {
            if values.iter().all(|v| v.is_finite()) {
                Ok(())
            } else {
                Err(fail(format!("{field}: must be finite, got {values:?}")))
            }
        };
        finite("stand".into(), &file.stand)?;
        finite("facing_deg".into(), &[file.facing_deg])?;
        if !(file.height_m.is_finite() && (0.5..=2.5).contains(&file.height_m)) {
            return Err(fail(format!(
                "height_m: must be within 0.5 … 2.5 m, got {}",
                file.height_m
            )));
        }
        if file.right_arm.is_empty() {
            return Err(fail("right_arm: needs at least one keyframe".into()));
        }
        let mut last_t = f64::NEG_INFINITY;
        for (k, frame) in file.right_arm.iter().enumerate() {
            finite(format!("right_arm[{k}].t"), &[frame.t])?;
            finite(format!("right_arm[{k}].elbow"), &frame.elbow)?;
            finite(format!("right_arm[{k}].wrist"), &frame.wrist)?;
            if frame.t <= last_t {
                return Err(fail(format!(
                    "right_arm[{k}].t: keyframe times must increase, {} follows {last_t}",
                    frame.t
                )));
            }
            last_t = frame.t;
        }
        let (sin, cos) = file.facing_deg.to_radians().sin_cos();
        let scale = file.height_m / default_height();
        let body = BODY
            .iter()
            .map(|&(joint, [forward, left, up])| {
                let (forward, left) = (forward * scale, left * scale);
                let at = Point3::new(
                    file.stand[0] + forward * cos - left * sin,
                    file.stand[1] + forward * sin + left * cos,
                    up * scale,
                );
                (joint, at)
            })
            .collect();
        let point = |p: [f64; 3]| Point3::from(Vector3::from(p));
        Ok(Self {
            id: file.id,
            body,
            right_arm: file
                .right_arm
                .iter()
                .map(|f| (f.t, point(f.elbow), point(f.wrist)))
                .collect(),
        })
    }

    /// Where the operator's joints are at `t` s from the run's start.
    pub fn skeleton_at(&self, t: f64) -> Skeleton {
        let mut skeleton = Skeleton::default();
        for &(joint, at) in &self.body {
            skeleton.set(joint, at);
        }
        let arm = &self.right_arm;
        let next = arm.partition_point(|(kt, _, _)| *kt <= t);
        let (elbow, wrist) = match (next.checked_sub(1).map(|k| arm[k]), arm.get(next)) {
            (Some((t0, e0, w0)), Some(&(t1, e1, w1))) => {
                let share = (t - t0) / (t1 - t0);
                (e0 + (e1 - e0) * share, w0 + (w1 - w0) * share)
            }
            (Some((_, e, w)), None) | (None, Some(&(_, e, w))) => (e, w),
            (None, None) => unreachable!("a script has a keyframe"),
        };
        skeleton.set(Joint::RightElbow, elbow);
        skeleton.set(Joint::RightWrist, wrist);
        skeleton
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCRIPT: &str = "id: op\nstand: [1.0, 2.0]\nfacing_deg: 90\nright_arm:\n  \
        - {t: 1.0, elbow: [0, 0, 1], wrist: [0, 0, 0]}\n  \
        - {t: 3.0, elbow: [2, 0, 1], wrist: [2, 2, 0]}\n";

    #[test]
    fn the_arm_moves_linearly_between_keyframes_and_holds_outside() {
        let op = ScriptedOperator::from_yaml(SCRIPT, "op.yaml").unwrap();
        let at = |t: f64| {
            let s = op.skeleton_at(t);
            (
                s.joint(Joint::RightElbow).unwrap(),
                s.joint(Joint::RightWrist).unwrap(),
            )
        };
        assert_eq!(at(0.0), (Point3::new(0.0, 0.0, 1.0), Point3::origin()));
        assert_eq!(
            at(2.0),
            (Point3::new(1.0, 0.0, 1.0), Point3::new(1.0, 1.0, 0.0))
        );
        assert_eq!(
            at(9.0),
            (Point3::new(2.0, 0.0, 1.0), Point3::new(2.0, 2.0, 0.0))
        );
        // Facing +y, the left shoulder is toward −x.
        let shoulder = op.skeleton_at(0.0).joint(Joint::LeftShoulder).unwrap();
        assert!(
            (shoulder - Point3::new(0.8, 2.0, 1.45)).norm() < 1e-12,
            "{shoulder}"
        );
    }

    #[test]
    fn a_bad_script_names_the_field() {
        let unordered = SCRIPT.replace("t: 3.0", "t: 0.5");
        let error = ScriptedOperator::from_yaml(&unordered, "op.yaml").unwrap_err();
        assert_eq!(
            error.to_string(),
            "op.yaml: right_arm[1].t: keyframe times must increase, 0.5 follows 1"
        );
        let typo = SCRIPT.replace("facing_deg", "facing");
        let error = ScriptedOperator::from_yaml(&typo, "op.yaml").unwrap_err();
        assert!(
            error
                .to_string()
                .starts_with("op.yaml: facing: unknown field"),
            "{error}"
        );
        let nan = SCRIPT.replace("[2, 2, 0]", "[2, .nan, 0]");
        let error = ScriptedOperator::from_yaml(&nan, "op.yaml").unwrap_err();
        assert!(
            error
                .to_string()
                .contains("right_arm[1].wrist: must be finite"),
            "{error}"
        );
    }
}
