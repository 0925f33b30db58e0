//! The parser of the ROS part of a command line.

use std::path::PathBuf;

use super::name_checks::{check_base_name, check_namespace, check_param_name, check_topic_name};
use super::{ArgsError, CommandLine, LogLevel, ParamRule, Remap, Scoped};
use crate::params::ParamValue;

/// Splits `args` (without the program name) into user and ROS arguments.
pub fn parse(args: impl IntoIterator<Item = String>) -> Result<CommandLine, ArgsError> {
    let mut line = CommandLine::default();
    let mut args = args.into_iter();
    let mut in_ros = false;
    while let Some(arg) = args.next() {
        if !in_ros {
            if arg == "--ros-args" {
                in_ros = true;
            } else {
                line.user_args.push(arg);
            }
            continue;
        }
        let mut value_of = |flag: &str| {
            args.next().ok_or_else(|| ArgsError::MissingValue {
                flag: flag.to_owned(),
            })
        };
        let ros = &mut line.ros;
        match arg.as_str() {
            "--" => in_ros = false,
            "--ros-args" => {}
            "-p" | "--param" => {
                let text = value_of(&arg)?;
                let (node, name, value) = split_assignment(&arg, &text)?;
                check_param_name(&arg, name)?;
                let parsed = ParamValue::from_yaml_text(value).map_err(|reason| {
                    ArgsError::BadParamValue {
                        name: name.to_owned(),
                        value: value.to_owned(),
                        reason,
                    }
                })?;
                ros.param_rules.push(ParamRule::Value(Scoped {
                    node,
                    rule: (name.to_owned(), parsed),
                }));
            }
            "--params-file" => ros
                .param_rules
                .push(ParamRule::File(PathBuf::from(value_of(&arg)?))),
            "-r" | "--remap" => {
                let text = value_of(&arg)?;
                let (node, from, to) = split_assignment(&arg, &text)?;
                match from {
                    "__ns" => {
                        check_namespace(&arg, to)?;
                        ros.namespaces.push(Scoped {
                            node,
                            rule: to.to_owned(),
                        });
                    }
                    "__node" | "__name" => {
                        check_base_name(&arg, to)?;
                        ros.node_names.push(Scoped {
                            node,
                            rule: to.to_owned(),
                        });
                    }
                    _ => {
                        check_topic_name(&arg, from)?;
                        check_topic_name(&arg, to)?;
                        let rule = Remap {
                            from: from.to_owned(),
                            to: to.to_owned(),
                        };
                        ros.remaps.push(Scoped { node, rule });
                    }
                }
            }
            "--log-level" => {
                let text = value_of(&arg)?;
                // `logger:=level` sets one logger; our nodes have one, so the level applies.
                let (logger, level) = match text.split_once(":=") {
                    Some((logger, level)) => (Some(logger.to_owned()), level),
                    None => (None, text.as_str()),
                };
                let level =
                    LogLevel::parse(level).ok_or_else(|| ArgsError::BadLogLevel(text.clone()))?;
                match logger {
                    Some(logger) => ros.logger_levels.push((logger, level)),
                    None => ros.log_level = Some(level),
                }
            }
            "--enable-rosout-logs" => ros.rosout_logs = true,
            "--disable-rosout-logs" => ros.rosout_logs = false,
            "--enable-stdout-logs" => ros.stdout_logs = true,
            "--disable-stdout-logs" => ros.stdout_logs = false,
            "--enable-external-lib-logs" => ros.external_lib_logs = true,
            "--disable-external-lib-logs" => ros.external_lib_logs = false,
            "-e" | "--enclave" | "--log-config-file" | "--log-file-name" => {
                return Err(ArgsError::Unsupported(arg));
            }
            _ => return Err(ArgsError::Unknown(arg)),
        }
    }
    Ok(line)
}

/// `[node:]name:=value` → (node, name, value).
fn split_assignment<'a>(
    flag: &str,
    text: &'a str,
) -> Result<(Option<String>, &'a str, &'a str), ArgsError> {
    let not_assignment = || ArgsError::NotAnAssignment {
        flag: flag.to_owned(),
        text: text.to_owned(),
    };
    let (lhs, value) = text.split_once(":=").ok_or_else(not_assignment)?;
    // A single ':' before ':=' scopes the rule to a node (`talker:rate:=2`).
    let (node, name) = match lhs.split_once(':') {
        Some((node, name)) => {
            check_base_name(flag, node)?;
            (Some(node.to_owned()), name)
        }
        None => (None, lhs),
    };
    if name.is_empty() {
        return Err(not_assignment());
    }
    Ok((node, name, value))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::args::RosArgs;

    fn parse_str(line: &str) -> Result<CommandLine, ArgsError> {
        parse(line.split_whitespace().map(str::to_owned))
    }

    fn error(line: &str) -> String {
        parse_str(line).unwrap_err().to_string()
    }

    #[test]
    fn user_and_ros_arguments_are_separated() {
        let line = parse_str("a --ros-args -p x:=1 -- b --ros-args -r __ns:=/cdpm").unwrap();
        assert_eq!(line.user_args, ["a", "b"]);
        assert_eq!(
            line.ros,
            RosArgs::in_namespace("/cdpm").with_param("x", ParamValue::Integer(1))
        );
    }

    #[test]
    fn parameter_values_are_yaml_typed() {
        let line = parse_str(
            "--ros-args -p a:=true -p b:=3 -p c:=3.5 -p d:=[1.0,2.5] -p e:=text -p f:=[a,b] \
             -p g:='7' -p h:=[1,2]",
        )
        .unwrap();
        let values: Vec<ParamValue> = line
            .ros
            .param_rules
            .into_iter()
            .filter_map(|rule| match rule {
                ParamRule::Value(v) => Some(v.rule.1),
                ParamRule::File(_) => None,
            })
            .collect();
        assert_eq!(
            values,
            [
                ParamValue::Bool(true),
                ParamValue::Integer(3),
                ParamValue::Double(3.5),
                ParamValue::DoubleArray(vec![1.0, 2.5]),
                ParamValue::String("text".into()),
                ParamValue::StringArray(vec!["a".into(), "b".into()]),
                ParamValue::String("7".into()),
                ParamValue::IntegerArray(vec![1, 2]),
            ]
        );
    }

    #[test]
    fn node_scoped_rules_remaps_and_flags() {
        let line = parse_str(
            "--ros-args -p talker:rate_hz:=2.0 -r talker:chatter:=/x -r joint_states:=js \
             -r __node:=plant2 --params-file p.yaml --log-level warn --disable-rosout-logs",
        )
        .unwrap();
        let ros = line.ros;
        let talker_rate = Scoped {
            node: Some("talker".into()),
            rule: ("rate_hz".into(), ParamValue::Double(2.0)),
        };
        assert_eq!(
            ros.param_rules,
            [
                ParamRule::Value(talker_rate),
                ParamRule::File("p.yaml".into())
            ]
        );
        assert_eq!(ros.remaps[0].node.as_deref(), Some("talker"));
        assert_eq!(
            ros.remaps[0].rule,
            Remap {
                from: "chatter".into(),
                to: "/x".into()
            }
        );
        assert_eq!(
            ros.remaps[1].rule,
            Remap {
                from: "joint_states".into(),
                to: "js".into()
            }
        );
        assert_eq!(ros.node_name_for("plant"), Some("plant2"));
        assert_eq!(ros.log_level, Some(LogLevel::Warn));
        assert!(!ros.rosout_logs && ros.stdout_logs);
    }

    #[test]
    fn the_first_namespace_and_name_rule_that_applies_wins() {
        let ros = parse_str("--ros-args -r b:__ns:=/y -r __ns:=/a -r __ns:=/b -r b:__node:=bee")
            .unwrap()
            .ros;
        assert_eq!(ros.namespace_for("a"), Some("/a"));
        assert_eq!(ros.namespace_for("b"), Some("/y"));
        assert_eq!(ros.node_name_for("a"), None);
        assert_eq!(ros.node_name_for("b"), Some("bee"));
    }

    #[test]
    fn missing_value() {
        assert_eq!(error("--ros-args -p"), "ROS argument -p needs a value");
        assert_eq!(
            error("--ros-args --params-file"),
            "ROS argument --params-file needs a value"
        );
    }

    #[test]
    fn not_an_assignment() {
        assert_eq!(
            error("--ros-args -p rate_hz=2"),
            "ROS argument -p \"rate_hz=2\": expected name:=value"
        );
        assert_eq!(
            error("--ros-args -r :=x"),
            "ROS argument -r \":=x\": expected name:=value"
        );
    }

    #[test]
    fn bad_parameter_value() {
        let message = error("--ros-args -p gains:=[1.0,true]");
        assert!(
            message.starts_with("ROS argument -p gains:=[1.0,true]: "),
            "{message}"
        );
        assert!(
            message.ends_with("an array mixes types; ROS arrays hold one type"),
            "{message}"
        );
    }

    #[test]
    fn bad_names() {
        assert!(error("--ros-args -p 2x:=1").contains("a parameter name is letters"));
        assert!(error("--ros-args -r __ns:=cdpm").contains("must be absolute"));
        assert!(error("--ros-args -r __node:=my-node").contains("not a valid node name"));
        assert!(error("--ros-args -r a:=b//c").contains("not a valid topic name"));
    }

    #[test]
    fn a_logger_level_applies_to_that_logger_only() {
        let ros = parse_str(
            "--ros-args --log-level warn --log-level cdpm.plant:=debug --log-level rcl:=error",
        )
        .unwrap()
        .ros;
        assert_eq!(ros.log_level_for("cdpm.plant"), Some(LogLevel::Debug));
        assert_eq!(ros.log_level_for("cdpm.tension"), Some(LogLevel::Warn));
    }

    #[test]
    fn name_errors_say_what_is_wrong_in_words() {
        assert_eq!(
            error("--ros-args -r __ns:=/cdpm/"),
            "ROS argument -r \"/cdpm/\": not a valid namespace: a '/' is out of place (no doubled or trailing '/')"
        );
        assert_eq!(
            error("--ros-args -r __node:=1x"),
            "ROS argument -r \"1x\": not a valid node name: '1' is not allowed (letters, digits and _, not starting with a digit)"
        );
    }

    #[test]
    fn bad_log_level() {
        assert_eq!(
            error("--ros-args --log-level loud"),
            "ROS argument --log-level \"loud\": expected debug, info, warn, error or fatal"
        );
    }

    #[test]
    fn unknown_and_unsupported_flags() {
        assert!(
            error("--ros-args --params x.yaml").starts_with("unknown ROS argument \"--params\"")
        );
        assert_eq!(
            error("--ros-args --enclave /e"),
            "ROS argument --enclave is not supported by cdpm nodes"
        );
    }
}
