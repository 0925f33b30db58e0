//! What a node declares about each parameter (default, meaning, bounds, choices, whether it may
//! change live), the check of a value against it, and what makes a parameter name.

use super::{BUILTIN, ParamError, ParamValue};

/// Inclusive numeric bounds of a parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Range {
    /// For integers.
    Integer {
        /// Smallest allowed.
        min: i64,
        /// Largest allowed.
        max: i64,
    },
    /// For doubles (and each element of a double array).
    Double {
        /// Smallest allowed.
        min: f64,
        /// Largest allowed.
        max: f64,
    },
}

/// One declared parameter: its default, what it means, its bounds, whether it may change live.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSpec {
    /// Name (`.`-separated tokens).
    pub name: &'static str,
    /// Default value; it also fixes the type.
    pub default: ParamValue,
    /// What it means, with units.
    pub description: &'static str,
    /// Bounds, if any.
    pub range: Option<Range>,
    /// Allowed strings, for a string parameter that is a choice.
    pub choices: Vec<&'static str>,
    /// Whether it may change while the node runs (through the parameter services).
    pub live: bool,
    /// A safety parameter: live only when named in `live_parameters` at start.
    pub safety: bool,
}

impl ParamSpec {
    /// A parameter with no bounds, fixed at start.
    pub fn new(name: &'static str, default: ParamValue, description: &'static str) -> Self {
        Self {
            name,
            default,
            description,
            range: None,
            choices: Vec::new(),
            live: false,
            safety: false,
        }
    }

    /// Adds inclusive bounds for a double.
    pub fn double_range(self, min: f64, max: f64) -> Self {
        Self {
            range: Some(Range::Double { min, max }),
            ..self
        }
    }

    /// Adds inclusive bounds for an integer.
    pub fn integer_range(self, min: i64, max: i64) -> Self {
        Self {
            range: Some(Range::Integer { min, max }),
            ..self
        }
    }

    /// Limits a string to these values.
    pub fn choices(self, choices: impl Into<Vec<&'static str>>) -> Self {
        Self {
            choices: choices.into(),
            ..self
        }
    }

    /// Allows live changes.
    pub fn live(self) -> Self {
        Self { live: true, ..self }
    }

    /// Marks a safety parameter (a timeout, a threshold): within its bounds, which are the
    /// hard limits of what is safe, and fixed while the node runs unless named in
    /// `live_parameters` at start, so that no peer on the network can loosen it unasked.
    pub fn safety(self) -> Self {
        Self {
            live: true,
            safety: true,
            ..self
        }
    }

    /// `value` as this parameter's type, within its bounds.
    pub fn check(&self, value: ParamValue) -> Result<ParamValue, String> {
        let found = value.type_name();
        let value = value
            .coerce_to(&self.default)
            .ok_or_else(|| format!("expected {}, got {found}", self.default.type_name()))?;
        match (&value, self.range) {
            (ParamValue::Integer(v), Some(Range::Integer { min, max }))
                if !(min..=max).contains(v) =>
            {
                return Err(format!("{v} is outside [{min}, {max}]"));
            }
            (ParamValue::Double(v), Some(Range::Double { min, max })) => {
                check_double(*v, min, max)?
            }
            (ParamValue::DoubleArray(vs), Some(Range::Double { min, max })) => {
                vs.iter().try_for_each(|v| check_double(*v, min, max))?;
            }
            (ParamValue::Double(v), None) if !v.is_finite() => {
                return Err(format!("{v} is not a finite number"));
            }
            _ => {}
        }
        if let ParamValue::String(s) = &value
            && !self.choices.is_empty()
            && !self.choices.contains(&s.as_str())
        {
            return Err(format!("{s:?} is not one of {}", self.choices.join(", ")));
        }
        Ok(value)
    }
}

fn check_double(v: f64, min: f64, max: f64) -> Result<(), String> {
    // NaN fails this test too.
    if v >= min && v <= max {
        Ok(())
    } else {
        Err(format!("{v} is outside [{min}, {max}]"))
    }
}

/// Checks a node's declarations once: every name valid and unique, none of [`BUILTIN`] (every
/// node has them), and every default within its own bounds.
pub fn check_declarations(specs: &[ParamSpec]) -> Result<(), ParamError> {
    let declared = |name: &str, reason: String| ParamError::Invalid {
        origin: "declaration".to_owned(),
        name: name.to_owned(),
        reason,
    };
    for (index, spec) in specs.iter().enumerate() {
        if let Some(reason) = param_name_error(spec.name) {
            return Err(declared(spec.name, reason.to_owned()));
        }
        let builtin = BUILTIN.contains(&spec.name);
        if builtin || specs[..index].iter().any(|s| s.name == spec.name) {
            return Err(declared(spec.name, "declared twice".to_owned()));
        }
        spec.check(spec.default.clone())
            .map_err(|reason| declared(spec.name, format!("default: {reason}")))?;
    }
    Ok(())
}

/// Why `name` is not a parameter name, if it is not: names are tokens of `[A-Za-z0-9_]`, not
/// starting with a digit, joined by `.`.
pub fn param_name_error(name: &str) -> Option<&'static str> {
    // A QoS override names a topic, with its `/`s; its own parser checks it.
    if crate::qos::overrides::is_override(name) {
        return None;
    }
    let token_ok = |t: &str| {
        !t.is_empty()
            && !t.starts_with(|c: char| c.is_ascii_digit())
            && t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
    };
    (!name.split('.').all(token_ok))
        .then_some("a parameter name is letters, digits and _ joined by '.'")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::NodeConfig;
    use crate::params::test_config::Demo;

    #[test]
    fn declarations_are_checked_once() {
        let bad_default =
            ParamSpec::new("rate", ParamValue::Double(0.0), "").double_range(1.0, 2.0);
        let twice = ParamSpec::new("a", ParamValue::Bool(true), "");
        let reserved = ParamSpec::new(crate::params::USE_SIM_TIME, ParamValue::Bool(true), "");
        let cases = [
            (
                vec![bad_default],
                "declaration: parameter 'rate': default: 0 is outside [1, 2]",
            ),
            (
                vec![twice.clone(), twice],
                "declaration: parameter 'a': declared twice",
            ),
            (
                vec![reserved],
                "declaration: parameter 'use_sim_time': declared twice",
            ),
        ];
        for (specs, message) in cases {
            assert_eq!(check_declarations(&specs).unwrap_err().to_string(), message);
        }
        check_declarations(&Demo::default().declare()).unwrap();
    }
}
