//! The predictive rule's parameters.

use crate::carriages::RailModelKind;
use crate::reconfig::ConfigError;

/// Parameters of the predictive rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictiveConfig {
    /// No pair may come closer than this (m).
    pub threshold_m: f64,
    /// Clearance aimed for above the threshold (m); half of it is the trigger band.
    pub margin_m: f64,
    /// How far ahead the commanded motion is checked (s).
    pub horizon_s: f64,
    /// Return toward the home heights once clear of everything ahead by two margins.
    pub return_home: bool,
    /// How the carriages follow their set-points (the plant's `rail_model`): the rule predicts
    /// where they will really be along the motion ahead.
    pub rails: RailModelKind,
}

impl PredictiveConfig {
    /// Defaults for a threshold: 0.1 mm margin, 2 s ahead, no return home, ideal rails. The
    /// margin is small because clearance is dear: where crossed cables come close, near the
    /// platform, a metre of carriage travel buys about a millimetre (thesis robot).
    pub fn new(threshold_m: f64) -> Self {
        Self {
            threshold_m,
            margin_m: 1e-4,
            horizon_s: 2.0,
            return_home: false,
            rails: RailModelKind::Ideal,
        }
    }

    /// Refuses non-finite or non-positive values, naming the parameter.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (field, value) in [
            ("threshold", self.threshold_m),
            ("margin", self.margin_m),
            ("horizon", self.horizon_s),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ConfigError {
                    field,
                    reason: format!("must be a finite number > 0, got {value}"),
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_senseless_parameter_is_refused_by_name() {
        let bad = PredictiveConfig {
            horizon_s: 0.0,
            ..PredictiveConfig::new(0.132)
        };
        assert_eq!(bad.validate().unwrap_err().field, "horizon");
        let nan = PredictiveConfig {
            margin_m: f64::NAN,
            ..PredictiveConfig::new(0.132)
        };
        assert_eq!(nan.validate().unwrap_err().field, "margin");
        assert!(PredictiveConfig::new(0.132).validate().is_ok());
    }
}
