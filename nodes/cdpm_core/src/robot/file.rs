//! The robot file: its YAML format, and the checks that turn it into a valid [`Robot`].

use std::path::Path;

use nalgebra::{Vector2, Vector3, Vector6};
use serde::Deserialize;

use super::{Aabb, Actuators, Cable, GAP_TOLERANCE_M, Interval, Rail, Robot, RobotError, invalid};

/// Two rails closer than this (metres, in x and y) are the same rail.
const SAME_RAIL_TOLERANCE_M: f64 = 1e-9;

/// Fewest cables that can fully constrain a 6-DOF platform.
pub const MIN_CABLES: usize = 7;

// ---- format ------------------------------------------------------------------------------

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a robot description (a YAML mapping)"
)]
struct RobotFile {
    name: String,
    #[serde(default = "default_frame_id")]
    frame_id: String,
    weight_n: f64,
    #[serde(default)]
    external_wrench: [f64; 6],
    workspace_box: BoxFile,
    #[serde(default)]
    actuators: ActuatorsFile,
    cables: Vec<CableFile>,
}

fn default_frame_id() -> String {
    "world".to_owned()
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BoxFile {
    min: [f64; 3],
    max: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ActuatorsFile {
    #[serde(default = "defaults::winch_max_speed")]
    winch_max_speed: f64,
    #[serde(default = "defaults::carriage_max_speed")]
    carriage_max_speed: f64,
    #[serde(default = "defaults::carriage_max_accel")]
    carriage_max_accel: f64,
    #[serde(default = "defaults::carriage_min_gap")]
    carriage_min_gap: f64,
    #[serde(default = "defaults::carriage_damping")]
    carriage_damping: f64,
    #[serde(default = "defaults::carriage_natural_frequency_hz")]
    carriage_natural_frequency_hz: f64,
}

impl Default for ActuatorsFile {
    fn default() -> Self {
        let a = Actuators::default();
        Self {
            winch_max_speed: a.winch_max_speed,
            carriage_max_speed: a.carriage_max_speed,
            carriage_max_accel: a.carriage_max_accel,
            carriage_min_gap: a.carriage_min_gap,
            carriage_damping: a.carriage_damping,
            carriage_natural_frequency_hz: a.carriage_natural_frequency_hz,
        }
    }
}

mod defaults {
    use super::Actuators;
    pub fn winch_max_speed() -> f64 {
        Actuators::default().winch_max_speed
    }
    pub fn carriage_max_speed() -> f64 {
        Actuators::default().carriage_max_speed
    }
    pub fn carriage_max_accel() -> f64 {
        Actuators::default().carriage_max_accel
    }
    pub fn carriage_min_gap() -> f64 {
        Actuators::default().carriage_min_gap
    }
    pub fn carriage_damping() -> f64 {
        Actuators::default().carriage_damping
    }
    pub fn carriage_natural_frequency_hz() -> f64 {
        Actuators::default().carriage_natural_frequency_hz
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CableFile {
    name: String,
    rail_xy: [f64; 2],
    attachment_z: f64,
    z_limits: [f64; 2],
    anchor: [f64; 3],
    tension_limits: [f64; 2],
}

// ---- validation --------------------------------------------------------------------------

/// No length (m), force (N), moment (N·m) or speed in a robot file is anywhere near this; a
/// larger value is a typo, and would only make the solvers' numbers meaningless.
pub const MAX_MAGNITUDE: f64 = 1e7;

/// Every value finite and at most [`MAX_MAGNITUDE`] in size.
fn finite(field: &str, values: &[f64]) -> Result<(), RobotError> {
    let name = |k: usize| {
        if values.len() == 1 {
            field.to_owned()
        } else {
            format!("{field}[{k}]")
        }
    };
    for (k, v) in values.iter().enumerate() {
        if !v.is_finite() {
            return Err(invalid(name(k), "must be a finite number"));
        }
        if v.abs() > MAX_MAGNITUDE {
            return Err(invalid(
                name(k),
                format!("{v} is beyond the sanity bound of ±{MAX_MAGNITUDE:e}"),
            ));
        }
    }
    Ok(())
}

fn ordered(field: &str, [min, max]: [f64; 2]) -> Result<Interval, RobotError> {
    finite(field, &[min, max])?;
    if min > max {
        return Err(invalid(field, format!("min {min} > max {max}")));
    }
    Ok(Interval { min, max })
}

fn positive(field: &str, value: f64) -> Result<f64, RobotError> {
    finite(field, &[value])?;
    if value <= 0.0 {
        return Err(invalid(field, format!("must be > 0, got {value}")));
    }
    Ok(value)
}

impl Robot {
    /// Reads and validates a robot file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, RobotError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| RobotError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_yaml(&text)
    }

    /// Parses and validates a robot description given as YAML text.
    pub fn from_yaml(text: &str) -> Result<Self, RobotError> {
        let deserializer = serde_norway::Deserializer::from_str(text);
        let file: RobotFile = serde_path_to_error::deserialize(deserializer).map_err(|e| {
            let field = match e.path().to_string() {
                root if root == "." => "(document)".to_owned(),
                path => path,
            };
            let message = e.inner().to_string();
            // The YAML parser sometimes prefixes the path itself; say it once.
            let message = match message.strip_prefix(&format!("{field}: ")) {
                Some(rest) => rest.to_owned(),
                None => message,
            };
            RobotError::Format { field, message }
        })?;
        Self::from_file(file)
    }

    fn from_file(file: RobotFile) -> Result<Self, RobotError> {
        if file.name.trim().is_empty() {
            return Err(invalid("name", "must not be empty"));
        }
        if file.frame_id.trim().is_empty() {
            return Err(invalid("frame_id", "must not be empty"));
        }
        finite("weight_n", &[file.weight_n])?;
        if file.weight_n < 0.0 {
            return Err(invalid(
                "weight_n",
                format!("must be >= 0, got {}", file.weight_n),
            ));
        }
        finite("external_wrench", &file.external_wrench)?;
        finite("workspace_box.min", &file.workspace_box.min)?;
        finite("workspace_box.max", &file.workspace_box.max)?;
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            let (lo, hi) = (file.workspace_box.min[k], file.workspace_box.max[k]);
            if lo >= hi {
                return Err(invalid(
                    "workspace_box",
                    format!("{axis}: min {lo} must be < max {hi}"),
                ));
            }
        }
        let a = &file.actuators;
        let actuators = Actuators {
            winch_max_speed: positive("actuators.winch_max_speed", a.winch_max_speed)?,
            carriage_max_speed: positive("actuators.carriage_max_speed", a.carriage_max_speed)?,
            carriage_max_accel: positive("actuators.carriage_max_accel", a.carriage_max_accel)?,
            carriage_damping: positive("actuators.carriage_damping", a.carriage_damping)?,
            carriage_natural_frequency_hz: positive(
                "actuators.carriage_natural_frequency_hz",
                a.carriage_natural_frequency_hz,
            )?,
            carriage_min_gap: {
                finite("actuators.carriage_min_gap", &[a.carriage_min_gap])?;
                if a.carriage_min_gap < 0.0 {
                    return Err(invalid(
                        "actuators.carriage_min_gap",
                        format!("must be >= 0, got {}", a.carriage_min_gap),
                    ));
                }
                a.carriage_min_gap
            },
        };
        if file.cables.len() < MIN_CABLES {
            return Err(invalid(
                "cables",
                format!(
                    "a 6-DOF platform needs at least {MIN_CABLES} cables, got {}",
                    file.cables.len()
                ),
            ));
        }

        let mut cables: Vec<Cable> = Vec::with_capacity(file.cables.len());
        let mut rails: Vec<Rail> = Vec::new();
        for (i, c) in file.cables.into_iter().enumerate() {
            let field = |name: &str| format!("cables[{i}].{name}");
            if c.name.trim().is_empty() {
                return Err(invalid(field("name"), "must not be empty"));
            }
            if let Some(j) = cables.iter().position(|other| other.name == c.name) {
                return Err(invalid(
                    field("name"),
                    format!("\"{}\" is already the name of cables[{j}]", c.name),
                ));
            }
            finite(&field("rail_xy"), &c.rail_xy)?;
            finite(&field("attachment_z"), &[c.attachment_z])?;
            finite(&field("anchor"), &c.anchor)?;
            let z_limits = ordered(&field("z_limits"), c.z_limits)?;
            let tension_limits = ordered(&field("tension_limits"), c.tension_limits)?;
            if tension_limits.min < 0.0 {
                return Err(invalid(
                    field("tension_limits"),
                    format!("min {} < 0: a cable cannot push", tension_limits.min),
                ));
            }
            if !(z_limits.min..=z_limits.max).contains(&c.attachment_z) {
                return Err(invalid(
                    field("attachment_z"),
                    format!(
                        "{} is outside z_limits [{}, {}]",
                        c.attachment_z, z_limits.min, z_limits.max
                    ),
                ));
            }
            let rail_xy = Vector2::from(c.rail_xy);
            let rail = match rails
                .iter()
                .position(|r| (r.xy - rail_xy).abs().max() <= SAME_RAIL_TOLERANCE_M)
            {
                Some(r) => r,
                None => {
                    rails.push(Rail {
                        xy: rail_xy,
                        cables: Vec::new(),
                    });
                    rails.len() - 1
                }
            };
            rails[rail].cables.push(i);
            cables.push(Cable {
                name: c.name,
                rail_xy,
                home_z: c.attachment_z,
                z_limits,
                anchor: Vector3::from(c.anchor),
                tension_limits,
                rail,
            });
        }
        for rail in &mut rails {
            rail.cables
                .sort_by(|&a, &b| cables[a].home_z.total_cmp(&cables[b].home_z));
            for pair in rail.cables.windows(2) {
                let (lower, upper) = (&cables[pair[0]], &cables[pair[1]]);
                let gap = upper.home_z - lower.home_z;
                if gap < actuators.carriage_min_gap - GAP_TOLERANCE_M {
                    return Err(invalid(
                        format!("cables[{}].attachment_z", pair[1]),
                        format!(
                            "{} is {gap:.3} m from {} on the same rail; \
                             actuators.carriage_min_gap is {}",
                            upper.home_z, lower.name, actuators.carriage_min_gap
                        ),
                    ));
                }
            }
        }

        Ok(Self {
            name: file.name,
            frame_id: file.frame_id,
            weight_n: file.weight_n,
            external_wrench: Vector6::from(file.external_wrench),
            workspace_box: Aabb {
                min: Vector3::from(file.workspace_box.min),
                max: Vector3::from(file.workspace_box.max),
            },
            actuators,
            cables,
            rails,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::THESIS_YAML;

    fn error_of(yaml: &str) -> String {
        Robot::from_yaml(yaml).unwrap_err().to_string()
    }

    fn thesis_with(from: &str, to: &str) -> String {
        assert!(THESIS_YAML.contains(from), "fixture lacks {from:?}");
        THESIS_YAML.replacen(from, to, 1)
    }

    #[test]
    fn thesis_file_matches_tables_2_and_4() {
        let robot = Robot::from_yaml(THESIS_YAML).unwrap();
        assert_eq!(robot.cable_count(), 8);
        assert_eq!(robot.rails.len(), 4);
        assert_eq!(robot.weight_n, 25.0);
        // Table 4: x, y, z of A_1..A_8.
        let table4 = [
            [0., 0., 7.5],
            [0., 0., 0.5],
            [0., 7., 7.5],
            [0., 7., 0.5],
            [7., 7., 7.5],
            [7., 7., 0.5],
            [7., 0., 7.5],
            [7., 0., 0.5],
        ];
        // Table 2: x, y, z of B_1..B_8 (platform frame).
        let table2 = [
            [-0.15, -0.25, -0.25],
            [-0.25, -0.15, 0.25],
            [-0.15, 0.25, -0.25],
            [-0.25, 0.15, 0.25],
            [0.15, 0.25, -0.25],
            [0.25, 0.15, 0.25],
            [0.15, -0.25, -0.25],
            [0.25, -0.15, 0.25],
        ];
        for (i, c) in robot.cables.iter().enumerate() {
            assert_eq!(
                [c.rail_xy.x, c.rail_xy.y, c.home_z],
                table4[i],
                "A_{}",
                i + 1
            );
            assert_eq!(c.anchor, Vector3::from(table2[i]), "B_{}", i + 1);
            assert_eq!((c.tension_limits.min, c.tension_limits.max), (20.0, 120.0));
            assert_eq!((c.z_limits.min, c.z_limits.max), (0.0, 10.0));
        }
        // Cables 1 and 2 share the rail at the origin, 2 below 1.
        assert_eq!(robot.rails[robot.cables[0].rail].cables, vec![1, 0]);
    }

    #[test]
    fn refuses_inverted_tension_limits_naming_the_field() {
        let yaml = THESIS_YAML.replacen("tension_limits: [20.0, 120.0]", "@KEEP@", 3);
        let yaml = yaml.replacen(
            "tension_limits: [20.0, 120.0]",
            "tension_limits: [130.0, 120.0]",
            1,
        );
        let yaml = yaml.replace("@KEEP@", "tension_limits: [20.0, 120.0]");
        assert_eq!(
            error_of(&yaml),
            "cables[3].tension_limits: min 130 > max 120"
        );
    }

    #[test]
    fn refuses_unknown_keys() {
        let yaml = thesis_with("weight_n: 25.0", "weight_n: 25.0\nmass_kg: 2.5");
        let message = error_of(&yaml);
        assert!(message.contains("unknown field `mass_kg`"), "{message}");
    }

    #[test]
    fn refuses_unknown_keys_inside_a_cable() {
        let yaml = thesis_with("    anchor:", "    anchr: [0, 0, 0]\n    anchor:");
        let message = error_of(&yaml);
        assert!(message.starts_with("cables[0]"), "{message}");
        assert!(message.contains("unknown field `anchr`"), "{message}");
    }

    #[test]
    fn refuses_wrong_types_naming_the_field() {
        let yaml = thesis_with("weight_n: 25.0", "weight_n: heavy");
        let message = error_of(&yaml);
        assert!(message.starts_with("weight_n: invalid type"), "{message}");
        let yaml = thesis_with("anchor: [-0.15, -0.25, -0.25]", "anchor: [-0.15, -0.25]");
        let message = error_of(&yaml);
        assert!(message.starts_with("cables[0].anchor"), "{message}");
    }

    #[test]
    fn refuses_a_document_that_is_not_a_mapping() {
        assert_eq!(
            error_of("- 1\n- 2\n"),
            "(document): invalid type: sequence, expected a robot description (a YAML mapping)"
        );
    }

    #[test]
    fn refuses_missing_keys() {
        let yaml = thesis_with("weight_n: 25.0\n", "");
        assert!(error_of(&yaml).contains("missing field `weight_n`"));
    }

    #[test]
    fn refuses_non_finite_values() {
        let yaml = thesis_with("weight_n: 25.0", "weight_n: .nan");
        assert_eq!(error_of(&yaml), "weight_n: must be a finite number");
        let yaml = thesis_with(
            "anchor: [-0.15, -0.25, -0.25]",
            "anchor: [-0.15, .inf, -0.25]",
        );
        assert_eq!(
            error_of(&yaml),
            "cables[0].anchor[1]: must be a finite number"
        );
    }

    #[test]
    fn refuses_home_height_outside_limits() {
        let yaml = thesis_with("attachment_z: 7.5", "attachment_z: 10.5");
        assert_eq!(
            error_of(&yaml),
            "cables[0].attachment_z: 10.5 is outside z_limits [0, 10]"
        );
    }

    #[test]
    fn refuses_carriages_closer_than_the_gap_on_a_shared_rail() {
        let yaml = thesis_with("attachment_z: 0.5", "attachment_z: 7.45");
        let message = error_of(&yaml);
        assert!(message.starts_with("cables[0].attachment_z: 7.5 is 0.050 m from cable_2"));
    }

    #[test]
    fn refuses_too_few_cables_and_duplicate_names() {
        let start = THESIS_YAML.find("  - name: cable_2").unwrap();
        let yaml = &THESIS_YAML[..start];
        assert_eq!(
            error_of(yaml),
            "cables: a 6-DOF platform needs at least 7 cables, got 1"
        );
        let yaml = thesis_with("name: cable_2", "name: cable_1");
        assert_eq!(
            error_of(&yaml),
            "cables[1].name: \"cable_1\" is already the name of cables[0]"
        );
    }

    #[test]
    fn refuses_bad_box_actuators_and_negative_tension() {
        let yaml = thesis_with("max: [7.0, 7.0, 7.5]", "max: [7.0, -1.0, 7.5]");
        assert_eq!(error_of(&yaml), "workspace_box: y: min 0 must be < max -1");
        let yaml = thesis_with("winch_max_speed: 5.0", "winch_max_speed: 0.0");
        assert_eq!(
            error_of(&yaml),
            "actuators.winch_max_speed: must be > 0, got 0"
        );
        let yaml = thesis_with(
            "tension_limits: [20.0, 120.0]",
            "tension_limits: [-1.0, 120.0]",
        );
        assert_eq!(
            error_of(&yaml),
            "cables[0].tension_limits: min -1 < 0: a cable cannot push"
        );
    }

    #[test]
    fn actuators_section_is_optional() {
        let start = THESIS_YAML.find("actuators:").unwrap();
        let end = THESIS_YAML.find("cables:").unwrap();
        let yaml = format!("{}{}", &THESIS_YAML[..start], &THESIS_YAML[end..]);
        let robot = Robot::from_yaml(&yaml).unwrap();
        assert_eq!(robot.actuators, Actuators::default());
    }
}
