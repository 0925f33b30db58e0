//! What the tests of this crate share: a config with one parameter of each kind, whose
//! relations are checked at start and on live changes, and a params file to read.

use std::io::Write;

use super::{NodeConfig, ParamError, ParamSpec, ParamValue, Parameters};

#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Demo {
    pub rate_hz: f64,
    pub mode: String,
    pub retries: i64,
    pub cables: Vec<String>,
}

impl Default for Demo {
    fn default() -> Self {
        Self {
            rate_hz: 10.0,
            mode: "lockstep".into(),
            retries: 3,
            cables: vec![],
        }
    }
}

fn rate_refused(reason: String) -> ParamError {
    ParamError::Invalid {
        origin: "config".into(),
        name: "rate_hz".into(),
        reason,
    }
}

impl NodeConfig for Demo {
    fn declare(&self) -> Vec<ParamSpec> {
        vec![
            ParamSpec::new("rate_hz", ParamValue::Double(self.rate_hz), "tick rate, Hz")
                .double_range(0.1, 2000.0)
                .live(),
            ParamSpec::new("mode", ParamValue::String(self.mode.clone()), "tick mode")
                .choices(["lockstep", "realtime"]),
            ParamSpec::new("io.retries", ParamValue::Integer(self.retries), "retries")
                .integer_range(0, 10),
            ParamSpec::new(
                "cables",
                ParamValue::StringArray(self.cables.clone()),
                "cables",
            ),
        ]
    }

    fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        Ok(Self {
            rate_hz: p.double("rate_hz")?,
            mode: p.string("mode")?,
            retries: p.integer("io.retries")?,
            cables: p.strings("cables")?,
        })
    }

    fn validate(&self) -> Result<(), ParamError> {
        if self.mode == "realtime" && self.rate_hz > 1000.0 {
            return Err(rate_refused(format!(
                "realtime mode runs at most 1000 Hz, not {}",
                self.rate_hz
            )));
        }
        Ok(())
    }

    /// A rule about the change itself: the rate at most halves in one step.
    fn validate_as_update(&self, previous: &Self) -> Result<(), ParamError> {
        self.validate()?;
        if self.rate_hz < previous.rate_hz / 2.0 {
            return Err(rate_refused(format!(
                "a live change at most halves it, not {} to {}",
                previous.rate_hz, self.rate_hz
            )));
        }
        Ok(())
    }
}

/// A params file holding `text`, removed when dropped.
pub(crate) fn params_file(text: &str) -> tempfile::NamedTempFile {
    let mut file = tempfile::NamedTempFile::new().unwrap();
    file.write_all(text.as_bytes()).unwrap();
    file
}
