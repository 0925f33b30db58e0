//! The ROS 2 command line: everything between `--ros-args` and `--` (or the end).
//!
//! Supported, as rcl does: `-p/--param [node:]name:=value`, `--params-file FILE`,
//! `-r/--remap [node:]from:=to` (including `__ns` and `__node`), `--log-level [logger:=]LEVEL`,
//! `--enable-/--disable-rosout-logs`, `--enable-/--disable-stdout-logs`,
//! `--enable-/--disable-external-lib-logs`. Parameter values are YAML, as in rcl
//! (`true`, `3`, `3.0`, `[1.0, 2.0]`, `text`). Anything else is an error that names it.

use std::path::PathBuf;

use thiserror::Error;

use crate::params::ParamValue;

/// A rule that applies to every node, or only to the node of that name.
#[derive(Clone, Debug, PartialEq)]
pub struct Scoped<T> {
    /// The node base name the rule is limited to (`node:` prefix), if any.
    pub node: Option<String>,
    /// The rule.
    pub rule: T,
}

/// A name remapping `from:=to`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Remap {
    /// Name as the node's code spells it (relative or absolute).
    pub from: String,
    /// Name to use instead.
    pub to: String,
}

/// Log severities, as rcutils orders them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum LogLevel {
    /// Debug.
    Debug,
    /// Info (the default).
    Info,
    /// Warn.
    Warn,
    /// Error.
    Error,
    /// Fatal.
    Fatal,
}

impl LogLevel {
    fn parse(text: &str) -> Option<Self> {
        Some(match text.to_ascii_lowercase().as_str() {
            "debug" => Self::Debug,
            "info" => Self::Info,
            "warn" | "warning" => Self::Warn,
            "error" => Self::Error,
            "fatal" => Self::Fatal,
            _ => return None,
        })
    }
}

/// A source of parameter values: a params file, or one `-p`.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamRule {
    /// `--params-file FILE`.
    File(PathBuf),
    /// `-p [node:]name:=value`; the node part is a node-name pattern as in params files.
    Value(Scoped<(String, ParamValue)>),
}

/// What the ROS part of a command line asks for.
#[derive(Clone, Debug, PartialEq)]
pub struct RosArgs {
    /// `--params-file` and `-p`, in command-line order: as in rcl, a later rule wins.
    pub param_rules: Vec<ParamRule>,
    /// `-r` remaps other than `__ns` and `__node`, in order (the first match wins).
    pub remaps: Vec<Scoped<Remap>>,
    /// `-r [node:]__ns:=/ns`, in order (the first that applies wins).
    pub namespaces: Vec<Scoped<String>>,
    /// `-r [node:]__node:=name`, in order (the first that applies wins).
    pub node_names: Vec<Scoped<String>>,
    /// `--log-level LEVEL`: every logger's level.
    pub log_level: Option<LogLevel>,
    /// `--log-level LOGGER:=LEVEL`: one logger's level (a node's logger is its name with `.`
    /// for `/`, e.g. `cdpm.cdpm_plant`); later rules win.
    pub logger_levels: Vec<(String, LogLevel)>,
    /// Publish log lines on `/rosout` (default true).
    pub rosout_logs: bool,
    /// Write log lines to stderr (default true).
    pub stdout_logs: bool,
    /// Let DDS library logs through (default false).
    pub external_lib_logs: bool,
}

impl Default for RosArgs {
    fn default() -> Self {
        Self {
            param_rules: Vec::new(),
            remaps: Vec::new(),
            namespaces: Vec::new(),
            node_names: Vec::new(),
            log_level: None,
            logger_levels: Vec::new(),
            rosout_logs: true,
            stdout_logs: true,
            external_lib_logs: false,
        }
    }
}

impl RosArgs {
    /// The level of logger `logger`: its own `--log-level logger:=…`, else `--log-level …`.
    pub fn log_level_for(&self, logger: &str) -> Option<LogLevel> {
        self.logger_levels
            .iter()
            .rev()
            .find(|(name, _)| name == logger)
            .map(|(_, level)| *level)
            .or(self.log_level)
    }

    /// Arguments that put every node in `namespace`.
    pub fn in_namespace(namespace: &str) -> Self {
        Self {
            namespaces: vec![Scoped {
                node: None,
                rule: namespace.to_owned(),
            }],
            ..Self::default()
        }
    }

    /// These arguments and `-p name:=value` after them.
    pub fn with_param(mut self, name: &str, value: ParamValue) -> Self {
        self.param_rules.push(ParamRule::Value(Scoped {
            node: None,
            rule: (name.to_owned(), value),
        }));
        self
    }

    /// The namespace of the node that the code names `node`: the first `__ns` rule for it.
    pub fn namespace_for(&self, node: &str) -> Option<&str> {
        first_for(&self.namespaces, node)
    }

    /// The name of the node that the code names `node`: the first `__node` rule for it.
    pub fn node_name_for(&self, node: &str) -> Option<&str> {
        first_for(&self.node_names, node)
    }
}

fn first_for<'a>(rules: &'a [Scoped<String>], node: &str) -> Option<&'a str> {
    rules
        .iter()
        .find(|r| r.node.as_deref().is_none_or(|n| n == node))
        .map(|r| r.rule.as_str())
}

/// A command line split into the program's own arguments and the ROS ones.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CommandLine {
    /// Arguments outside every `--ros-args … --` section, program name excluded.
    pub user_args: Vec<String>,
    /// The ROS arguments.
    pub ros: RosArgs,
}

/// A malformed ROS command line.
#[derive(Debug, Error, PartialEq)]
pub enum ArgsError {
    /// A flag that takes a value was last.
    #[error("ROS argument {flag} needs a value")]
    MissingValue {
        /// The flag.
        flag: String,
    },
    /// `-p` or `-r` without `:=`.
    #[error("ROS argument {flag} {text:?}: expected name:=value")]
    NotAnAssignment {
        /// The flag.
        flag: String,
        /// What followed it.
        text: String,
    },
    /// A parameter value YAML cannot read.
    #[error("ROS argument -p {name}:={value}: {reason}")]
    BadParamValue {
        /// Parameter.
        name: String,
        /// Value text.
        value: String,
        /// Why.
        reason: String,
    },
    /// A name that ROS does not allow.
    #[error("ROS argument {flag} {text:?}: {reason}")]
    BadName {
        /// The flag.
        flag: String,
        /// The text.
        text: String,
        /// Why.
        reason: String,
    },
    /// An unknown log level.
    #[error("ROS argument --log-level {0:?}: expected debug, info, warn, error or fatal")]
    BadLogLevel(String),
    /// A flag rcl has that we do not implement.
    #[error("ROS argument {0} is not supported by cdpm nodes")]
    Unsupported(String),
    /// Not a ROS flag at all.
    #[error(
        "unknown ROS argument {0:?} (expected -p, -r, --params-file, --log-level, \
         --enable-/--disable-rosout-logs, --enable-/--disable-stdout-logs)"
    )]
    Unknown(String),
}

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

fn bad_name(flag: &str, text: &str, reason: &str) -> ArgsError {
    ArgsError::BadName {
        flag: flag.to_owned(),
        text: text.to_owned(),
        reason: reason.to_owned(),
    }
}

/// Why `name` is not a parameter name, if it is not: names are tokens of `[A-Za-z0-9_]`, not
/// starting with a digit, joined by `.`.
pub fn param_name_error(name: &str) -> Option<&'static str> {
    let token_ok = |t: &str| {
        !t.is_empty()
            && !t.starts_with(|c: char| c.is_ascii_digit())
            && t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
    };
    (!name.split('.').all(token_ok))
        .then_some("a parameter name is letters, digits and _ joined by '.'")
}

fn check_param_name(flag: &str, name: &str) -> Result<(), ArgsError> {
    param_name_error(name).map_or(Ok(()), |reason| Err(bad_name(flag, name, reason)))
}

/// What is wrong with a name, in words (ros2-client's own messages are Rust debug output).
pub fn describe_name_error(error: &ros2_client::names::NameError) -> String {
    use ros2_client::names::NameError;
    match error {
        NameError::Empty => "a name must not be empty".to_owned(),
        NameError::BadChar(c) => {
            format!("{c:?} is not allowed (letters, digits and _, not starting with a digit)")
        }
        NameError::BadSlash(..) => "a '/' is out of place (no doubled or trailing '/')".to_owned(),
    }
}

fn check_base_name(flag: &str, name: &str) -> Result<(), ArgsError> {
    ros2_client::NodeName::new("/", name)
        .map(|_| ())
        .map_err(|e| {
            bad_name(
                flag,
                name,
                &format!("not a valid node name: {}", describe_name_error(&e)),
            )
        })
}

fn check_namespace(flag: &str, namespace: &str) -> Result<(), ArgsError> {
    if !namespace.starts_with('/') {
        return Err(bad_name(
            flag,
            namespace,
            "a namespace must be absolute (start with '/')",
        ));
    }
    ros2_client::NodeName::new(namespace, "n")
        .map(|_| ())
        .map_err(|e| {
            bad_name(
                flag,
                namespace,
                &format!("not a valid namespace: {}", describe_name_error(&e)),
            )
        })
}

fn check_topic_name(flag: &str, name: &str) -> Result<(), ArgsError> {
    let name = name.strip_prefix("~/").unwrap_or(name);
    ros2_client::Name::parse(name).map(|_| ()).map_err(|e| {
        bad_name(
            flag,
            name,
            &format!("not a valid topic name: {}", describe_name_error(&e)),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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
