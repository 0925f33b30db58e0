//! What the commands share: a robot at a pose, number lists, carriage heights, named choices
//! and the flag a parameter is set by.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use cdpm_core::choice::Choice;
use cdpm_core::robot::MAX_MAGNITUDE;
use cdpm_core::{CableGeometry, Pose, Robot};
use clap::builder::{PossibleValue, TypedValueParser};
use clap::error::{ContextKind, ContextValue, ErrorKind};

/// A rule or grid parameter's name as the command-line flag that sets it.
pub fn flag(field: &str) -> String {
    format!("--{}", field.replace('_', "-"))
}

/// Reads a [`Choice`] by its name, or by the same name in kebab case as flags are spelled
/// (`min-norm` for `min_norm`). Help and errors show the names only, help also what each
/// choice does.
#[derive(Clone)]
pub struct ChoiceParser<T> {
    describe: fn(T) -> &'static str,
}

impl<T> ChoiceParser<T> {
    /// A parser whose help says what each choice does with `describe`.
    pub fn new(describe: fn(T) -> &'static str) -> Self {
        Self { describe }
    }
}

impl<T: Choice + Send + Sync> TypedValueParser for ChoiceParser<T> {
    type Value = T;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &OsStr,
    ) -> Result<T, clap::Error> {
        let text = value.to_string_lossy();
        T::from_name(&text.replace('-', "_")).map_err(|unknown| {
            let mut error = clap::Error::new(ErrorKind::InvalidValue).with_cmd(cmd);
            let arg = arg.map_or_else(|| "...".to_owned(), ToString::to_string);
            error.insert(ContextKind::InvalidArg, ContextValue::String(arg));
            // As typed, not as looked up.
            let typed = text.into_owned();
            error.insert(ContextKind::InvalidValue, ContextValue::String(typed));
            let choices = unknown.choices.into_iter().map(String::from).collect();
            error.insert(ContextKind::ValidValue, ContextValue::Strings(choices));
            error
        })
    }

    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = PossibleValue> + '_>> {
        let choices = T::ALL.iter();
        Some(Box::new(choices.map(|&c| {
            PossibleValue::new(c.name()).help((self.describe)(c))
        })))
    }
}

/// A robot file, a platform pose and carriage heights: what `ik` and `tension` act on.
#[derive(clap::Args)]
pub struct RobotAtPose {
    /// Robot description (YAML).
    #[arg(long)]
    robot: PathBuf,
    /// Platform pose x,y,z[,roll,pitch,yaw] (m, rad; R = Rz(yaw)·Ry(pitch)·Rx(roll)).
    #[arg(long, allow_hyphen_values = true)]
    pose: String,
    /// Carriage heights z1,..,zn (m); default: the robot's home heights.
    #[arg(long, allow_hyphen_values = true)]
    rails: Option<String>,
}

impl RobotAtPose {
    /// Loads and checks everything, and computes the inverse kinematics.
    pub fn load(&self) -> Result<(Robot, Pose, Vec<f64>, CableGeometry)> {
        let robot = load_robot(&self.robot)?;
        let pose = parse_pose("--pose", &self.pose)?;
        let z = heights(&robot, self.rails.as_deref())?;
        let geometry = CableGeometry::compute(&robot, &pose, &z);
        Ok((robot, pose, z, geometry))
    }
}

/// Parses `a,b,c`, naming the option in errors.
pub fn parse_numbers(option: &str, text: &str) -> Result<Vec<f64>> {
    text.split(',')
        .enumerate()
        .map(|(k, item)| {
            let item = item.trim();
            match item.parse::<f64>() {
                Ok(v) if v.is_finite() && v.abs() <= MAX_MAGNITUDE => Ok(v),
                Ok(v) if v.is_finite() => bail!(
                    "{option}: item {} is {v:e}, beyond the sanity bound of ±{MAX_MAGNITUDE:e}",
                    k + 1
                ),
                _ => bail!("{option}: item {} is not a finite number: {item:?}", k + 1),
            }
        })
        .collect()
}

/// Parses a pose `x,y,z` (level) or `x,y,z,roll,pitch,yaw`, naming the option in errors.
pub fn parse_pose(option: &str, text: &str) -> Result<Pose> {
    let v = parse_numbers(option, text)?;
    match v.len() {
        3 => Ok(Pose::from_xyz_rpy([v[0], v[1], v[2]], [0.0; 3])),
        6 => Ok(Pose::from_xyz_rpy([v[0], v[1], v[2]], [v[3], v[4], v[5]])),
        n => bail!("{option}: expected x,y,z or x,y,z,roll,pitch,yaw, got {n} numbers"),
    }
}

/// One value per cable, named after `option`.
pub fn parse_per_cable(robot: &Robot, option: &str, text: &str) -> Result<Vec<f64>> {
    let v = parse_numbers(option, text)?;
    if v.len() != robot.cable_count() {
        bail!(
            "{option}: {} values given, robot {} has {} cables",
            v.len(),
            robot.name,
            robot.cable_count()
        );
    }
    Ok(v)
}

/// The carriage heights `--rails` gives, or the robot's home heights, checked against its
/// limits.
pub fn heights(robot: &Robot, rails: Option<&str>) -> Result<Vec<f64>> {
    let z = match rails {
        Some(text) => parse_per_cable(robot, "--rails", text)?,
        None => robot.home_heights(),
    };
    robot
        .check_heights(&z)
        .map_err(|e| anyhow::anyhow!("--{e}"))?;
    Ok(z)
}

/// Reads and validates a robot file, naming it in errors.
pub fn load_robot(path: &Path) -> Result<Robot> {
    Robot::load(path).with_context(|| format!("robot file {}", path.display()))
}
