//! The controllers' carriage prediction ([`cdpm_core::carriages`]) fed from a tick's messages:
//! where the carriages will be once `rail_cmd(k)` is applied, from `joint_states(k)`.

use cdpm_core::Robot;
use cdpm_core::carriages::{CarriagePrediction, RailModel, RailModelKind};
use cdpm_msgs::cdpm::RailCommand;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_ros::params::{ParamError, ParamSpec, Parameters};

use crate::joints::RateEstimate;
use crate::params;

/// What a controller must know of the plant to predict its carriages: the parameters
/// `rail_model` and `rate_hz`, which must be the plant's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantCarriages {
    /// How the plant's carriages follow their set-points.
    pub rail_model: RailModelKind,
    /// The plant's tick rate, Hz.
    pub rate_hz: f64,
}

impl Default for PlantCarriages {
    fn default() -> Self {
        Self {
            rail_model: RailModelKind::Ideal,
            rate_hz: 10.0,
        }
    }
}

impl PlantCarriages {
    /// The two parameters, with these values as defaults.
    pub fn declare(&self) -> [ParamSpec; 2] {
        [
            params::rail_model_spec(
                self.rail_model,
                "the plant's carriages, predicted one tick ahead from joint_states: ideal or second_order",
            ),
            params::rate_hz_spec(
                self.rate_hz,
                "the plant's tick rate, Hz (the carriage prediction's horizon)",
            ),
        ]
    }

    /// The two parameters' values.
    pub fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        Ok(Self {
            rail_model: params::choice_param(p, "rail_model")?,
            rate_hz: p.double("rate_hz")?,
        })
    }

    /// The prediction of the plant's carriages, one tick ahead.
    pub fn prediction(&self, robot: &Robot) -> CarriagesAhead {
        let dt = crate::stamp::tick_nanos(self.rate_hz) as f64 / 1e9;
        CarriagesAhead {
            prediction: CarriagePrediction::new(robot, RailModel::of(self.rail_model, robot), dt),
            rates: RateEstimate::default(),
        }
    }
}

/// Where the plant's carriages will be after a tick: the rail model's prediction from each tick's
/// measured heights and rates (estimated where `joint_states` has none).
#[derive(Debug)]
pub struct CarriagesAhead {
    prediction: CarriagePrediction,
    rates: RateEstimate,
}

impl CarriagesAhead {
    /// The carriage heights after tick `rail`, from the state of the same tick, or why the
    /// tick's inputs cannot be used.
    pub fn after_tick(
        &mut self,
        robot: &Robot,
        rail: &RailCommand,
        state: &JointState,
    ) -> Result<&[f64], String> {
        robot
            .check_heights(&rail.height)
            .map_err(|e| format!("rail_cmd: {e}"))?;
        let measured = self.rates.measured(robot, state)?;
        Ok(self.prediction.after(
            robot,
            &measured.heights,
            &measured.height_rates,
            &rail.height,
        ))
    }
}
