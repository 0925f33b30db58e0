//! The controllers' carriage prediction ([`cdpm_core::carriages`]) fed from a tick's messages:
//! where the carriages will be once `rail_cmd(k)` is applied, from `joint_states(k)`.

use cdpm_core::Robot;
use cdpm_core::carriages::{CarriagePrediction, RailModel, RailModelKind};
use cdpm_msgs::cdpm::RailCommand;
use cdpm_msgs::sensor_msgs::JointState;

/// The prediction of the plant's carriages moving as `kind` says, ticking at `rate_hz`.
pub fn prediction(robot: &Robot, kind: RailModelKind, rate_hz: f64) -> CarriagePrediction {
    let dt = crate::stamp::tick_nanos(rate_hz) as f64 / 1e9;
    CarriagePrediction::new(robot, RailModel::of(kind, robot), dt)
}

/// The carriage heights after tick `rail`, from the state of the same tick, or why the tick's
/// inputs cannot be used.
pub fn after_tick<'a>(
    prediction: &'a mut CarriagePrediction,
    robot: &Robot,
    rail: &RailCommand,
    state: &JointState,
) -> Result<&'a [f64], String> {
    robot
        .check_heights(&rail.height)
        .map_err(|e| format!("rail_cmd: {e}"))?;
    let measured = crate::joints::measured(robot, state)?;
    Ok(prediction.after(
        robot,
        &measured.heights,
        &measured.height_rates,
        &rail.height,
    ))
}
