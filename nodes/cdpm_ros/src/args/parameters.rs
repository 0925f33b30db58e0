//! A node's parameters as the command line gives them: its declared defaults, then every
//! `--params-file` and `-p` in command-line order.
//!
//! As in rclcpp, a params file may be shared by many nodes: a parameter that a wildcard block
//! (`/**`, `/*`) gives and this node does not declare is ignored and named in one warning. Given
//! to the node by name, in its own block or with `-p`, it stays an error, so a typo is caught.

use super::{ParamRule, RosArgs, Scoped};
use crate::params::{
    NodeConfig, ParamError, Parameters, check_declarations, node_pattern_matches, read_params_file,
};
use crate::qos::overrides::{self, is_override};

/// A node's resolved, valid parameters.
#[derive(Debug)]
pub struct Resolved<C> {
    /// The typed config.
    pub config: C,
    /// Every parameter's value.
    pub parameters: Parameters,
    /// What the node ignored: parameters it does not declare, from wildcard blocks.
    pub ignored: Vec<String>,
}

impl<C> Resolved<C> {
    /// The one warning for what was ignored, if anything was.
    pub fn ignored_warning(&self) -> Option<String> {
        (!self.ignored.is_empty()).then(|| {
            format!(
                "ignoring parameters this node does not declare, given to every node by a \
                 wildcard block: {}",
                self.ignored.join(", ")
            )
        })
    }
}

/// Resolves a node's parameters: the defaults, then every `--params-file` and `-p` in
/// command-line order, a later rule winning as in rcl; then builds the config and validates it
/// ([`NodeConfig::validate`]).
///
/// `node_fqn` is the node's fully qualified name (`/cdpm/plant`), matched against the params
/// files' node keys and the node part of a scoped `-p`; rules for other nodes are skipped.
pub fn resolve_parameters<C: NodeConfig>(
    node_fqn: &str,
    args: &RosArgs,
) -> Result<Resolved<C>, ParamError> {
    let specs = C::default().declare();
    check_declarations(&specs)?;
    let mut parameters = Parameters::defaults(specs);
    let mut ignored = Vec::new();
    for rule in &args.param_rules {
        match rule {
            ParamRule::File(file) => {
                let source = format!("params file {}", file.display());
                for given in read_params_file(file, node_fqn)? {
                    if is_override(&given.name) {
                        match parameters.override_qos(&source, &given.name, &given.value) {
                            // As rclcpp, which declares an override only with its topic.
                            Err(ParamError::Invalid { reason, .. }) if given.for_any_node => {
                                match overrides::topic_of(&given.name) {
                                    Some(topic) => parameters.refuse_qos_for(
                                        topic,
                                        &source,
                                        &given.name,
                                        &reason,
                                    ),
                                    None => ignored.push(format!("'{}' ({source})", given.name)),
                                }
                            }
                            result => result?,
                        }
                        continue;
                    }
                    match parameters.set(&source, node_fqn, &given.name, given.value) {
                        Err(ParamError::Unknown { .. }) if given.for_any_node => {
                            ignored.push(format!("'{}' ({source})", given.name));
                        }
                        set => set?,
                    }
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
                    if is_override(name) {
                        parameters.override_qos("-p", name, value)?;
                    } else {
                        parameters.set("-p", node_fqn, name, value.clone())?;
                    }
                }
            }
        }
    }
    let config = C::from_parameters(&parameters)?;
    config.validate()?;
    Ok(Resolved {
        config,
        parameters,
        ignored,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ParamValue;
    use crate::params::test_config::{Demo, params_file};
    use std::path::{Path, PathBuf};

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
        assert_eq!(
            resolve_parameters::<Demo>("/cdpm/demo", &args)
                .unwrap()
                .config
                .rate_hz,
            7.0
        );
        let command_line_last = with_file(f.path(), &[("rate_hz", ParamValue::Double(5.0))]);
        assert_eq!(
            resolve_parameters::<Demo>("/cdpm/demo", &command_line_last)
                .unwrap()
                .config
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
        let rate = |pattern: &str, fqn: &str| {
            resolve_parameters::<Demo>(fqn, &scoped(pattern))
                .unwrap()
                .config
                .rate_hz
        };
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
        let Resolved {
            config, parameters, ..
        } = resolve_parameters::<Demo>("/cdpm/demo", &args).unwrap();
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
        let other = resolve_parameters::<Demo>("/cdpm/other", &with_file(f.path(), &[])).unwrap();
        assert_eq!(other.config.rate_hz, 7.0);
    }

    #[test]
    fn an_unknown_parameter_given_by_name_is_named_with_the_file() {
        for text in [
            "/cdpm/demo:\n  ros__parameters:\n    rate: 5.0\n",
            "/**/demo:\n  ros__parameters:\n    rate: 5.0\n",
            "cdpm:\n  demo:\n    ros__parameters:\n      rate: 5.0\n",
        ] {
            let f = params_file(text);
            let err =
                resolve_parameters::<Demo>("/cdpm/demo", &with_file(f.path(), &[])).unwrap_err();
            assert_eq!(
                err.to_string(),
                format!(
                    "params file {}: unknown parameter 'rate' for node /cdpm/demo \
                     (it has: rate_hz, mode, io.retries, cables)",
                    f.path().display()
                ),
                "{text}"
            );
        }
        let err = command_line_error("rate", ParamValue::Double(5.0));
        assert!(err.starts_with("-p: unknown parameter 'rate'"), "{err}");
    }

    #[test]
    fn an_unknown_parameter_of_a_wildcard_block_is_ignored_in_one_warning() {
        let f = params_file(
            "/**:\n  ros__parameters:\n    rate: 5.0\n    rate_hz: 20.0\n    other.depth: 3\n\
             /cdpm/*:\n  ros__parameters:\n    io:\n      retries: 4\n      delay: 1\n",
        );
        let resolved = resolve_parameters::<Demo>("/cdpm/demo", &with_file(f.path(), &[])).unwrap();
        assert_eq!(
            (resolved.config.rate_hz, resolved.config.retries),
            (20.0, 4)
        );
        let source = format!("params file {}", f.path().display());
        assert_eq!(
            resolved.ignored_warning().unwrap(),
            format!(
                "ignoring parameters this node does not declare, given to every node by a \
                 wildcard block: 'rate' ({source}), 'other.depth' ({source}), 'io.delay' ({source})"
            )
        );
        // A wildcard block's wrong value for a parameter the node does declare is still wrong.
        let f = params_file("/**:\n  ros__parameters:\n    rate_hz: fast\n");
        let err = resolve_parameters::<Demo>("/cdpm/demo", &with_file(f.path(), &[])).unwrap_err();
        assert!(
            err.to_string().contains("expected double, got string"),
            "{err}"
        );
    }

    #[test]
    fn qos_overrides_come_from_files_and_the_command_line_and_bad_ones_are_named() {
        use crate::qos::overrides::Entity;
        use ros2_client::qos::{Durability, Reliability};
        let f = params_file(
            "/**:\n  ros__parameters:\n    qos_overrides:\n      /cdpm/joint_states:\n        \
             subscription:\n          reliability: best_effort\n",
        );
        let args = with_file(
            f.path(),
            &[(
                "qos_overrides./cdpm/joint_states.subscription.durability",
                ParamValue::String("volatile".into()),
            )],
        );
        let resolved = resolve_parameters::<Demo>("/cdpm/demo", &args).unwrap();
        assert!(resolved.ignored.is_empty());
        let (qos, applied) = resolved.parameters.qos_overrides().apply(
            "/cdpm/joint_states",
            Entity::Subscription,
            crate::qos::Purpose::Lockstep.subscription(),
        );
        assert_eq!(
            (qos.reliability, qos.durability, applied.len()),
            (Reliability::BestEffort, Durability::Volatile, 2)
        );
        // A bad one in the node's own block stops it; in a wildcard block, only a node that
        // opens its topic (as in rclcpp, which declares an override with its topic), and one
        // that names no topic at all is ignored with the parameters the node does not declare.
        let bad = "qos_overrides:\n      /cdpm/joint_states:\n        subscription:\n          \
                   reliability: maybe\n      junk: 1\n";
        let said = |f: &tempfile::NamedTempFile| {
            format!(
                "params file {}: parameter 'qos_overrides./cdpm/joint_states.subscription.\
                 reliability': reliability: expected one of reliable, best_effort, \
                 system_default, got \"maybe\"",
                f.path().display()
            )
        };
        let own = params_file(&format!("/cdpm/demo:\n  ros__parameters:\n    {bad}"));
        let err = resolve_parameters::<Demo>("/cdpm/demo", &with_file(own.path(), &[]));
        assert_eq!(err.unwrap_err().to_string(), said(&own));
        let shared = params_file(&format!("/**:\n  ros__parameters:\n    {bad}"));
        let resolved =
            resolve_parameters::<Demo>("/cdpm/demo", &with_file(shared.path(), &[])).unwrap();
        let overrides = resolved.parameters.qos_overrides();
        assert_eq!(
            overrides
                .check("/cdpm/joint_states")
                .unwrap_err()
                .to_string(),
            said(&shared)
        );
        assert_eq!(overrides.check("/cdpm/pose_cmd"), Ok(()));
        assert_eq!(
            resolved.ignored,
            [format!(
                "'qos_overrides.junk' (params file {})",
                shared.path().display()
            )]
        );
    }

    /// The error for `-p name:=value` on the demo node.
    fn command_line_error(name: &str, value: ParamValue) -> String {
        let none = params_file("{}");
        resolve_parameters::<Demo>("/demo", &with_file(none.path(), &[(name, value)]))
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn the_joint_states_writer_is_a_fully_qualified_node_name_or_empty() {
        let writer = |name: &str| {
            let args = RosArgs::default()
                .with_param("joint_states_writer", ParamValue::String(name.into()));
            resolve_parameters::<Demo>("/demo", &args)
                .map(|r| r.parameters.joint_states_writer().map(str::to_owned))
        };
        assert_eq!(writer(""), Ok(None));
        assert_eq!(
            writer("/cdpm/joint_state_broadcaster"),
            Ok(Some("/cdpm/joint_state_broadcaster".to_owned()))
        );
        assert_eq!(
            writer("joint_state_broadcaster").unwrap_err().to_string(),
            "-p: parameter 'joint_states_writer': \"joint_state_broadcaster\" is not a fully \
             qualified node name (/ns/node), or empty"
        );
        assert!(writer("/cdpm//x").is_err() && writer("/a b").is_err());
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
        let err = resolve_parameters::<Demo>("/demo", &with_file(f.path(), &[])).unwrap_err();
        assert_eq!(
            err.to_string(),
            "config: parameter 'rate_hz': realtime mode runs at most 1000 Hz, not 1500"
        );
    }

    #[test]
    fn a_start_is_validated_without_the_rules_for_live_changes() {
        // Demo refuses a live change that more than halves the rate; at start there is no
        // running config to change from.
        let args = RosArgs::default().with_param("rate_hz", ParamValue::Double(1.0));
        let resolved = resolve_parameters::<Demo>("/demo", &args).unwrap();
        assert_eq!(resolved.config.rate_hz, 1.0);
    }
}
