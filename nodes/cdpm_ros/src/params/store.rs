//! A node's resolved parameter values with their typed getters, and the [`NodeConfig`] trait
//! that turns them into the node's one typed config.

use std::collections::BTreeMap;

use crate::qos::overrides::QosOverrides;

use super::{
    BUILTIN, JOINT_STATES_WRITER, LIVE_PARAMETERS, ParamError, ParamSpec, ParamValue, USE_SIM_TIME,
};

/// The resolved parameter values of one node.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameters {
    specs: Vec<ParamSpec>,
    values: BTreeMap<&'static str, ParamValue>,
    use_sim_time: bool,
    /// The safety parameters named live at start.
    live_safety: Vec<String>,
    /// The `qos_overrides` given at start.
    qos_overrides: QosOverrides,
    /// `joint_states_writer`.
    joint_states_writer: String,
}

impl Parameters {
    /// The declared defaults.
    pub fn defaults(specs: Vec<ParamSpec>) -> Self {
        let values = specs.iter().map(|s| (s.name, s.default.clone())).collect();
        Self {
            specs,
            values,
            use_sim_time: false,
            live_safety: Vec::new(),
            qos_overrides: QosOverrides::default(),
            joint_states_writer: String::new(),
        }
    }

    /// The node whose `joint_states` this node takes per tick, if not the plant
    /// ([`JOINT_STATES_WRITER`]).
    pub fn joint_states_writer(&self) -> Option<&str> {
        (!self.joint_states_writer.is_empty()).then_some(self.joint_states_writer.as_str())
    }

    /// The `qos_overrides` given at start.
    pub fn qos_overrides(&self) -> &QosOverrides {
        &self.qos_overrides
    }

    /// Adds the QoS override `name := value` from `source`, which only a start may give: they
    /// are read-only, as in rclcpp.
    pub fn override_qos(
        &mut self,
        source: &str,
        name: &str,
        value: &ParamValue,
    ) -> Result<(), ParamError> {
        self.qos_overrides
            .add(name, value)
            .map_err(|reason| ParamError::Invalid {
                origin: source.to_owned(),
                name: name.to_owned(),
                reason,
            })
    }

    /// Keeps the override `name` that a wildcard block at `source` gave and that is refused
    /// for `reason`: an error only if the node opens `topic`.
    pub fn refuse_qos_for(&mut self, topic: &str, source: &str, name: &str, reason: &str) {
        self.qos_overrides.refuse(topic, source, name, reason);
    }

    /// The declared parameters.
    pub fn specs(&self) -> &[ParamSpec] {
        &self.specs
    }

    /// Whether the node runs on `/clock`.
    pub fn use_sim_time(&self) -> bool {
        self.use_sim_time
    }

    /// Sets `name` from `source`, checking name, type and bounds.
    pub fn set(
        &mut self,
        source: &str,
        node: &str,
        name: &str,
        value: ParamValue,
    ) -> Result<(), ParamError> {
        if name == USE_SIM_TIME {
            return match value {
                ParamValue::Bool(on) => {
                    self.use_sim_time = on;
                    Ok(())
                }
                other => Err(ParamError::Invalid {
                    origin: source.to_owned(),
                    name: name.to_owned(),
                    reason: format!("expected bool, got {}", other.type_name()),
                }),
            };
        }
        if name == LIVE_PARAMETERS {
            return self.name_live_safety(source, value);
        }
        if name == JOINT_STATES_WRITER {
            let invalid = |reason: String| ParamError::Invalid {
                origin: source.to_owned(),
                name: name.to_owned(),
                reason,
            };
            let ParamValue::String(writer) = value else {
                return Err(invalid(format!(
                    "expected string, got {}",
                    value.type_name()
                )));
            };
            let token_ok =
                |t: &str| !t.is_empty() && t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
            let fully_qualified = writer.starts_with('/') && writer[1..].split('/').all(token_ok);
            if !(writer.is_empty() || fully_qualified) {
                return Err(invalid(format!(
                    "{writer:?} is not a fully qualified node name (/ns/node), or empty"
                )));
            }
            self.joint_states_writer = writer;
            return Ok(());
        }
        let Some(spec) = self.specs.iter().find(|s| s.name == name) else {
            let known: Vec<&str> = self.specs.iter().map(|s| s.name).collect();
            return Err(ParamError::Unknown {
                origin: source.to_owned(),
                name: name.to_owned(),
                node: node.to_owned(),
                known: known.join(", "),
            });
        };
        let value = spec.check(value).map_err(|reason| ParamError::Invalid {
            origin: source.to_owned(),
            name: name.to_owned(),
            reason,
        })?;
        self.values.insert(spec.name, value);
        Ok(())
    }

    /// `live_parameters`: each name a safety parameter of this node.
    fn name_live_safety(&mut self, source: &str, value: ParamValue) -> Result<(), ParamError> {
        let invalid = |reason: String| ParamError::Invalid {
            origin: source.to_owned(),
            name: LIVE_PARAMETERS.to_owned(),
            reason,
        };
        let names = ParamSpec::new(LIVE_PARAMETERS, ParamValue::StringArray(Vec::new()), "")
            .check(value)
            .map_err(invalid)?;
        let ParamValue::StringArray(names) = names else {
            unreachable!("checked as a string array")
        };
        let safety: Vec<&str> = self
            .specs
            .iter()
            .filter(|s| s.safety)
            .map(|s| s.name)
            .collect();
        if let Some(other) = names.iter().find(|n| !safety.contains(&n.as_str())) {
            return Err(invalid(format!(
                "'{other}' is not a safety parameter of this node (they are: {})",
                if safety.is_empty() {
                    "none".to_owned()
                } else {
                    safety.join(", ")
                }
            )));
        }
        self.live_safety = names;
        Ok(())
    }

    /// The value of `name` (the [`BUILTIN`] ones included), if declared.
    pub fn value(&self, name: &str) -> Option<ParamValue> {
        match name {
            USE_SIM_TIME => Some(ParamValue::Bool(self.use_sim_time)),
            LIVE_PARAMETERS => Some(ParamValue::StringArray(self.live_safety.clone())),
            JOINT_STATES_WRITER => Some(ParamValue::String(self.joint_states_writer.clone())),
            _ => self.values.get(name).cloned(),
        }
    }

    /// Every declared name, the [`BUILTIN`] ones included, sorted.
    pub fn names(&self) -> Vec<&str> {
        let mut names: Vec<&str> = self.values.keys().copied().chain(BUILTIN).collect();
        names.sort_unstable();
        names
    }

    /// Whether `name` may change while the node runs: declared live, and if a safety
    /// parameter, named in `live_parameters`.
    pub fn is_live(&self, name: &str) -> bool {
        name == USE_SIM_TIME
            || self.specs.iter().any(|s| {
                s.name == name
                    && s.live
                    && (!s.safety || self.live_safety.iter().any(|n| n == name))
            })
    }

    /// Whether `name` is a safety parameter.
    pub fn is_safety(&self, name: &str) -> bool {
        self.specs.iter().any(|s| s.name == name && s.safety)
    }

    fn get(&self, name: &str) -> Result<&ParamValue, ParamError> {
        self.values.get(name).ok_or_else(|| ParamError::Invalid {
            origin: "code".to_owned(),
            name: name.to_owned(),
            reason: "read but never declared".to_owned(),
        })
    }

    fn wrong_type(&self, name: &str, wanted: &str) -> ParamError {
        ParamError::Invalid {
            origin: "code".to_owned(),
            name: name.to_owned(),
            reason: format!("read as {wanted} but declared otherwise"),
        }
    }

    /// A double parameter.
    pub fn double(&self, name: &str) -> Result<f64, ParamError> {
        match self.get(name)? {
            ParamValue::Double(v) => Ok(*v),
            _ => Err(self.wrong_type(name, "double")),
        }
    }

    /// An integer parameter.
    pub fn integer(&self, name: &str) -> Result<i64, ParamError> {
        match self.get(name)? {
            ParamValue::Integer(v) => Ok(*v),
            _ => Err(self.wrong_type(name, "integer")),
        }
    }

    /// A bool parameter.
    pub fn bool(&self, name: &str) -> Result<bool, ParamError> {
        match self.get(name)? {
            ParamValue::Bool(v) => Ok(*v),
            _ => Err(self.wrong_type(name, "bool")),
        }
    }

    /// A string parameter.
    pub fn string(&self, name: &str) -> Result<String, ParamError> {
        match self.get(name)? {
            ParamValue::String(v) => Ok(v.clone()),
            _ => Err(self.wrong_type(name, "string")),
        }
    }

    /// A string array parameter.
    pub fn strings(&self, name: &str) -> Result<Vec<String>, ParamError> {
        match self.get(name)? {
            ParamValue::StringArray(v) => Ok(v.clone()),
            _ => Err(self.wrong_type(name, "string array")),
        }
    }

    /// A double array parameter.
    pub fn doubles(&self, name: &str) -> Result<Vec<f64>, ParamError> {
        match self.get(name)? {
            ParamValue::DoubleArray(v) => Ok(v.clone()),
            _ => Err(self.wrong_type(name, "double array")),
        }
    }
}

/// A node's configuration: one typed struct whose defaults are the declared parameters.
pub trait NodeConfig: Default + Clone + Send + Sync + 'static {
    /// The parameters, with `self`'s fields as their defaults.
    fn declare(&self) -> Vec<ParamSpec>;

    /// The config from resolved values, naming the parameter at fault if one cannot be used.
    fn from_parameters(parameters: &Parameters) -> Result<Self, ParamError>;

    /// Checks what single-parameter bounds cannot (relations between values), naming the
    /// parameter at fault. Runs after [`from_parameters`](Self::from_parameters) at start; a
    /// refusal stops the node before it touches the network.
    fn validate(&self) -> Result<(), ParamError> {
        Ok(())
    }

    /// Checks a live change (`ros2 param set`) from the running config `previous` to `self`
    /// before it is accepted; a refusal answers the request with its text and changes nothing.
    /// By default the same check as at start; an override that adds rules about the change
    /// itself should still call [`validate`](Self::validate).
    fn validate_as_update(&self, _previous: &Self) -> Result<(), ParamError> {
        self.validate()
    }
}

/// A node without parameters of its own (it still has `use_sim_time`).
impl NodeConfig for () {
    fn declare(&self) -> Vec<ParamSpec> {
        Vec::new()
    }

    fn from_parameters(_: &Parameters) -> Result<Self, ParamError> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::test_config::Demo;

    #[test]
    fn integers_serve_for_doubles_and_empty_arrays_for_any_array() {
        let mut p = Parameters::defaults(Demo::default().declare());
        p.set("-p", "/d", "rate_hz", ParamValue::Integer(20))
            .unwrap();
        p.set("-p", "/d", "cables", ParamValue::IntegerArray(vec![]))
            .unwrap();
        assert_eq!(p.double("rate_hz").unwrap(), 20.0);
        assert_eq!(p.strings("cables").unwrap(), Vec::<String>::new());
        assert!(
            p.set("-p", "/d", "cables", ParamValue::IntegerArray(vec![1]))
                .is_err()
        );
    }

    #[test]
    fn a_live_change_is_validated_as_a_start_unless_the_config_says_otherwise() {
        #[derive(Clone, Default)]
        struct AlwaysRefused;

        impl NodeConfig for AlwaysRefused {
            fn declare(&self) -> Vec<ParamSpec> {
                Vec::new()
            }

            fn from_parameters(_: &Parameters) -> Result<Self, ParamError> {
                Ok(Self)
            }

            fn validate(&self) -> Result<(), ParamError> {
                Err(ParamError::Invalid {
                    origin: "config".into(),
                    name: "any".into(),
                    reason: "never valid".into(),
                })
            }
        }

        assert_eq!(
            AlwaysRefused.validate_as_update(&AlwaysRefused),
            AlwaysRefused.validate()
        );
        assert_eq!(().validate_as_update(&()), Ok(()));
    }
}
