//! What the tests of this crate share: a config with one parameter of each kind, and a params
//! file to read.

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

impl NodeConfig for Demo {
    fn declare(&self) -> Vec<ParamSpec> {
        vec![
            ParamSpec::new("rate_hz", ParamValue::Double(self.rate_hz), "tick rate, Hz")
                .double_range(0.1, 2000.0)
                .live(),
            ParamSpec::new("mode", ParamValue::String(self.mode.clone()), "tick mode")
                .choices(&["lockstep", "realtime"]),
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
        let config = Self {
            rate_hz: p.double("rate_hz")?,
            mode: p.string("mode")?,
            retries: p.integer("io.retries")?,
            cables: p.strings("cables")?,
        };
        if config.mode == "realtime" && config.rate_hz > 1000.0 {
            return Err(ParamError::Invalid {
                origin: "config".into(),
                name: "rate_hz".into(),
                reason: format!("realtime mode runs at most 1000 Hz, not {}", config.rate_hz),
            });
        }
        Ok(config)
    }
}

/// A params file holding `text`, removed when dropped.
pub(crate) fn params_file(text: &str) -> tempfile::NamedTempFile {
    let mut file = tempfile::NamedTempFile::new().unwrap();
    file.write_all(text.as_bytes()).unwrap();
    file
}
