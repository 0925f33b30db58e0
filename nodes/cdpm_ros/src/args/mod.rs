//! The ROS 2 command line: everything between `--ros-args` and `--` (or the end).
//!
//! Supported, as rcl does: `-p/--param [node:]name:=value`, `--params-file FILE`,
//! `-r/--remap [node:]from:=to` (including `__ns` and `__node`), `--log-level [logger:=]LEVEL`,
//! `--enable-/--disable-rosout-logs`, `--enable-/--disable-stdout-logs`,
//! `--enable-/--disable-external-lib-logs`. Parameter values are YAML, as in rcl
//! (`true`, `3`, `3.0`, `[1.0, 2.0]`, `text`). Anything else is an error that names it.
//!
//! The parameters the command line gives a node are resolved here too
//! ([`resolve_parameters`]): `-p` and `--params-file` are command-line rules over the node's
//! declarations in [`params`](crate::params).

mod name_checks;
mod parameters;
mod parser;

use std::path::PathBuf;

use thiserror::Error;

use crate::params::ParamValue;

pub use name_checks::describe_name_error;
pub use parameters::{Resolved, resolve_parameters};
pub use parser::parse;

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
