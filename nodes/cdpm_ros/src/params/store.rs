//! A node's resolved parameter values with their typed getters, the [`NodeConfig`] trait that
//! turns them into the node's one typed config, and their resolution from the command line.

use std::collections::BTreeMap;

use super::{
    ParamError, ParamSpec, ParamValue, USE_SIM_TIME, check_declarations, node_pattern_matches,
    read_params_file,
};
use crate::args::{ParamRule, RosArgs, Scoped};

/// The resolved parameter values of one node.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameters {
    specs: Vec<ParamSpec>,
    values: BTreeMap<&'static str, ParamValue>,
    use_sim_time: bool,
}

impl Parameters {
    /// The declared defaults.
    pub fn defaults(specs: Vec<ParamSpec>) -> Self {
        let values = specs.iter().map(|s| (s.name, s.default.clone())).collect();
        Self {
            specs,
            values,
            use_sim_time: false,
        }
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

    /// The value of `name` (`use_sim_time` included), if declared.
    pub fn value(&self, name: &str) -> Option<ParamValue> {
        if name == USE_SIM_TIME {
            return Some(ParamValue::Bool(self.use_sim_time));
        }
        self.values.get(name).cloned()
    }

    /// Every declared name, `use_sim_time` included, sorted.
    pub fn names(&self) -> Vec<&str> {
        let mut names: Vec<&str> = self.values.keys().copied().chain([USE_SIM_TIME]).collect();
        names.sort_unstable();
        names
    }

    /// Whether `name` may change while the node runs.
    pub fn is_live(&self, name: &str) -> bool {
        name == USE_SIM_TIME || self.specs.iter().any(|s| s.name == name && s.live)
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

    /// The config from resolved values; checks what single-parameter bounds cannot
    /// (relations between parameters), naming the parameter at fault.
    fn from_parameters(parameters: &Parameters) -> Result<Self, ParamError>;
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

/// Resolves a node's parameters: the defaults, then every `--params-file` and `-p` in
/// command-line order, a later rule winning as in rcl.
///
/// `node_fqn` is the node's fully qualified name (`/cdpm/plant`), matched against the params
/// files' node keys and the node part of a scoped `-p`; rules for other nodes are skipped.
pub fn resolve<C: NodeConfig>(
    node_fqn: &str,
    args: &RosArgs,
) -> Result<(C, Parameters), ParamError> {
    let specs = C::default().declare();
    check_declarations(&specs)?;
    let mut parameters = Parameters::defaults(specs);
    for rule in &args.param_rules {
        match rule {
            ParamRule::File(file) => {
                let source = format!("params file {}", file.display());
                for (name, value) in read_params_file(file, node_fqn)? {
                    parameters.set(&source, node_fqn, &name, value)?;
                }
            }
            // As rcl: `-p node:name:=value` names the node like a params-file key does.
            ParamRule::Value(Scoped {
                node,
                rule: (name, value),
            }) => {
                if node
                    .as_deref()
                    .is_none_or(|pattern| node_pattern_matches(pattern, node_fqn))
                {
                    parameters.set("-p", node_fqn, name, value.clone())?;
                }
            }
        }
    }
    let config = C::from_parameters(&parameters)?;
    Ok((config, parameters))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::test_config::{Demo, params_file};
    use std::path::{Path, PathBuf};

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

    /// `--params-file path` followed by `-p` for each of `params`.
    fn with_file(path: &Path, params: &[(&str, ParamValue)]) -> RosArgs {
        let mut args = RosArgs {
            param_rules: vec![ParamRule::File(PathBuf::from(path))],
            ..RosArgs::default()
        };
        for (name, value) in params {
            args = args.with_param(name, value.clone());
        }
        args
    }

    #[test]
    fn a_later_rule_wins_whether_file_or_command_line() {
        let f = params_file("/cdpm/demo:\n  ros__parameters:\n    rate_hz: 7.0\n");
        let file_last = RosArgs::default()
            .with_param("rate_hz", ParamValue::Double(5.0))
            .param_rules
            .into_iter()
            .chain([ParamRule::File(f.path().into())])
            .collect();
        let args = RosArgs {
            param_rules: file_last,
            ..RosArgs::default()
        };
        assert_eq!(resolve::<Demo>("/cdpm/demo", &args).unwrap().0.rate_hz, 7.0);
        let command_line_last = with_file(f.path(), &[("rate_hz", ParamValue::Double(5.0))]);
        assert_eq!(
            resolve::<Demo>("/cdpm/demo", &command_line_last)
                .unwrap()
                .0
                .rate_hz,
            5.0
        );
    }

    #[test]
    fn a_scoped_p_names_the_node_as_a_params_file_key_does() {
        let scoped = |pattern: &str| RosArgs {
            param_rules: vec![ParamRule::Value(Scoped {
                node: Some(pattern.into()),
                rule: ("rate_hz".into(), ParamValue::Double(42.0)),
            })],
            ..RosArgs::default()
        };
        let rate =
            |pattern: &str, fqn: &str| resolve::<Demo>(fqn, &scoped(pattern)).unwrap().0.rate_hz;
        assert_eq!(rate("demo", "/demo"), 42.0);
        assert_eq!(
            rate("demo", "/cdpm/demo"),
            10.0,
            "`demo` is `/demo`, as in rcl"
        );
        assert_eq!(rate("/cdpm/demo", "/cdpm/demo"), 42.0);
        assert_eq!(rate("/**/demo", "/cdpm/demo"), 42.0);
    }

    #[test]
    fn files_then_command_line_override_defaults_in_order() {
        let f = params_file(
            "/**:\n  ros__parameters:\n    rate_hz: 50\n    use_sim_time: true\n\
             /cdpm/demo:\n  ros__parameters:\n    mode: realtime\n    io:\n      retries: 5\n\
             /cdpm/other:\n  ros__parameters:\n    rate_hz: 7.0\n",
        );
        let args = with_file(f.path(), &[("rate_hz", ParamValue::Double(100.0))]);
        let (config, parameters) = resolve::<Demo>("/cdpm/demo", &args).unwrap();
        assert_eq!(
            config,
            Demo {
                rate_hz: 100.0,
                mode: "realtime".into(),
                retries: 5,
                cables: vec![]
            }
        );
        assert!(parameters.use_sim_time());
        let (config, _) = resolve::<Demo>("/cdpm/other", &with_file(f.path(), &[])).unwrap();
        assert_eq!(config.rate_hz, 7.0);
    }

    #[test]
    fn unknown_parameter_in_a_file_is_named_with_the_file() {
        let f = params_file("/**:\n  ros__parameters:\n    rate: 5.0\n");
        let err = resolve::<Demo>("/cdpm/demo", &with_file(f.path(), &[])).unwrap_err();
        assert_eq!(
            err.to_string(),
            format!(
                "params file {}: unknown parameter 'rate' for node /cdpm/demo \
                 (it has: rate_hz, mode, io.retries, cables)",
                f.path().display()
            )
        );
    }

    /// The error for `-p name:=value` on the demo node.
    fn command_line_error(name: &str, value: ParamValue) -> String {
        let none = params_file("{}");
        resolve::<Demo>("/demo", &with_file(none.path(), &[(name, value)]))
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn a_value_of_the_wrong_type_is_refused() {
        assert_eq!(
            command_line_error("rate_hz", ParamValue::String("fast".into())),
            "-p: parameter 'rate_hz': expected double, got string"
        );
        assert_eq!(
            command_line_error("io.retries", ParamValue::Double(1.0)),
            "-p: parameter 'io.retries': expected integer, got double"
        );
        assert_eq!(
            command_line_error("use_sim_time", ParamValue::Integer(1)),
            "-p: parameter 'use_sim_time': expected bool, got integer"
        );
    }

    #[test]
    fn a_value_out_of_range_is_refused() {
        assert_eq!(
            command_line_error("rate_hz", ParamValue::Double(0.0)),
            "-p: parameter 'rate_hz': 0 is outside [0.1, 2000]"
        );
        assert_eq!(
            command_line_error("rate_hz", ParamValue::Double(f64::NAN)),
            "-p: parameter 'rate_hz': NaN is outside [0.1, 2000]"
        );
        assert_eq!(
            command_line_error("io.retries", ParamValue::Integer(11)),
            "-p: parameter 'io.retries': 11 is outside [0, 10]"
        );
    }

    #[test]
    fn a_string_outside_its_choices_is_refused() {
        assert_eq!(
            command_line_error("mode", ParamValue::String("fast".into())),
            "-p: parameter 'mode': \"fast\" is not one of lockstep, realtime"
        );
    }

    #[test]
    fn relations_between_parameters_are_checked_by_the_config() {
        let f = params_file("/**:\n  ros__parameters:\n    mode: realtime\n    rate_hz: 1500.0\n");
        let err = resolve::<Demo>("/demo", &with_file(f.path(), &[])).unwrap_err();
        assert_eq!(
            err.to_string(),
            "config: parameter 'rate_hz': realtime mode runs at most 1000 Hz, not 1500"
        );
    }
}
