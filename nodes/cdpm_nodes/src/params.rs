//! The parameters several nodes share, and how a choice parameter maps to its enum.

use cdpm_core::carriages::RailModelKind;
use cdpm_core::choice::Choice;
use cdpm_core::{Pose, Robot};
use cdpm_ros::params::{ParamError, ParamSpec, ParamValue, Parameters};

/// A parameter chosen by name: `value` as its default, the enum's names as its choices.
pub fn choice_spec<T: Choice>(
    name: &'static str,
    value: T,
    description: &'static str,
) -> ParamSpec {
    // Declared once per node start; the names live as long as the process.
    let names: &'static [&'static str] = Box::leak(T::names().into_boxed_slice());
    ParamSpec::new(
        name,
        ParamValue::String(value.name().to_owned()),
        description,
    )
    .choices(names)
}

/// The value of a choice parameter as its enum.
pub fn choice_param<T: Choice>(parameters: &Parameters, name: &str) -> Result<T, ParamError> {
    T::from_name(&parameters.string(name)?).map_err(|e| ParamError::Invalid {
        origin: "config".into(),
        name: name.into(),
        reason: e.to_string(),
    })
}

/// The `rail_model` parameter: how the plant's carriages follow their set-points.
pub fn rail_model_spec(value: RailModelKind, description: &'static str) -> ParamSpec {
    choice_spec("rail_model", value, description)
}

/// The `robot_file` parameter every node has.
pub fn robot_file_spec(value: &str) -> ParamSpec {
    ParamSpec::new(
        "robot_file",
        ParamValue::String(value.to_owned()),
        "robot file (YAML), e.g. params/robots/thesis_8cable.yaml",
    )
}

/// The `frame_id` parameter: the world frame of every pose and point published.
pub fn frame_id_spec(value: &str) -> ParamSpec {
    ParamSpec::new(
        "frame_id",
        ParamValue::String(value.to_owned()),
        "world frame of published poses",
    )
}

/// The `human_threshold_m` parameter: how close a cable may come to a person's limb (thesis
/// 5.3: 0.35, 0.45 and 0.5 m in its three runs). A safety parameter, as `threshold_m` is.
pub fn human_threshold_spec(value: f64) -> ParamSpec {
    ParamSpec::new(
        "human_threshold_m",
        ParamValue::Double(value),
        "distance from a cable to a person's limb below which the platform holds and the \
         cable's carriage moves away, m (safety: live only when named in live_parameters)",
    )
    .double_range(0.05, 3.0)
    .safety()
}

/// The `rate_hz` parameter: the plant's tick rate.
pub fn rate_hz_spec(value: f64, description: &'static str) -> ParamSpec {
    ParamSpec::new("rate_hz", ParamValue::Double(value), description).double_range(0.1, 10_000.0)
}

/// A pose parameter: six values x, y, z (m), roll, pitch, yaw (rad).
pub fn pose_param(parameters: &Parameters, name: &str) -> Result<Pose, ParamError> {
    let values = parameters.doubles(name)?;
    match values[..] {
        [x, y, z, roll, pitch, yaw] => Ok(Pose::from_xyz_rpy([x, y, z], [roll, pitch, yaw])),
        _ => Err(ParamError::Invalid {
            origin: "config".into(),
            name: name.into(),
            reason: format!(
                "needs 6 values (x, y, z, roll, pitch, yaw), got {}",
                values.len()
            ),
        }),
    }
}

/// A pose as the six values of a pose parameter.
pub fn pose_values(pose: &Pose) -> Vec<f64> {
    let p = pose.position;
    let [roll, pitch, yaw] = pose.rpy();
    vec![p.x, p.y, p.z, roll, pitch, yaw]
}

/// A string parameter that must be set.
pub fn required_string(parameters: &Parameters, name: &str) -> Result<String, ParamError> {
    let value = parameters.string(name)?;
    if value.is_empty() {
        return Err(ParamError::Invalid {
            origin: "config".into(),
            name: name.into(),
            reason: format!("not set; give it with -p {name}:=…"),
        });
    }
    Ok(value)
}

/// The `robot_file` parameter, checked at start: set, and a valid robot file. A bad file stops
/// the node before it joins the graph, naming the parameter, the file and the field.
pub fn robot_file_param(parameters: &Parameters) -> Result<String, ParamError> {
    let path = required_string(parameters, "robot_file")?;
    cdpm_description::load_robot_param(&path)?;
    Ok(path)
}

/// The robot of `path`, or why not (file and field named).
pub fn load_robot(path: &str) -> Result<Robot, String> {
    Robot::load(path).map_err(|e| format!("robot file {path}: {e}"))
}
