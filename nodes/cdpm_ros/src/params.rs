//! Parameters: values, the ROS 2 params file, and a node's typed, validated configuration.
//!
//! A node declares its parameters once, from its config struct's defaults ([`NodeConfig`]); the
//! runtime resolves them from the defaults, then every params file (in order), then every `-p`
//! (in order), refusing unknown names, wrong types and out-of-range values with a message that
//! names the parameter and where the value came from.

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use ros2_client::ParameterValue as WireValue;
use serde_norway::Value as Yaml;
use thiserror::Error;

use crate::args::{ParamRule, RosArgs, Scoped};

/// A parameter value of one of the ROS 2 parameter types.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    /// `bool`.
    Bool(bool),
    /// `integer` (i64).
    Integer(i64),
    /// `double`.
    Double(f64),
    /// `string`.
    String(String),
    /// `bool[]`.
    BoolArray(Vec<bool>),
    /// `integer[]`.
    IntegerArray(Vec<i64>),
    /// `double[]`.
    DoubleArray(Vec<f64>),
    /// `string[]`.
    StringArray(Vec<String>),
}

impl ParamValue {
    /// The ROS 2 type name, for messages.
    pub fn type_name(&self) -> &'static str {
        match self {
            Self::Bool(_) => "bool",
            Self::Integer(_) => "integer",
            Self::Double(_) => "double",
            Self::String(_) => "string",
            Self::BoolArray(_) => "bool array",
            Self::IntegerArray(_) => "integer array",
            Self::DoubleArray(_) => "double array",
            Self::StringArray(_) => "string array",
        }
    }

    /// Reads a value the way rcl reads `-p name:=value`: as YAML, strings as they are.
    pub fn from_yaml_text(text: &str) -> Result<Self, String> {
        if text.trim().is_empty() {
            return Err("no value".to_owned());
        }
        // rcl reads YAML 1.1 words as bools; YAML 1.2 parsers read them as strings.
        if let Some(value) = yaml_1_1_bool(text.trim()) {
            return Ok(Self::Bool(value));
        }
        let yaml: Yaml = serde_norway::from_str(text).map_err(|e| e.to_string())?;
        match yaml {
            Yaml::Null => Ok(Self::String(text.to_owned())),
            other => Self::from_yaml(&other),
        }
    }

    /// A value from parsed YAML (a params file or a launch file), or why it is not one.
    pub fn from_yaml(yaml: &Yaml) -> Result<Self, String> {
        match yaml {
            Yaml::Bool(b) => Ok(Self::Bool(*b)),
            Yaml::Number(n) => match n.as_i64() {
                Some(i) => Ok(Self::Integer(i)),
                None => n
                    .as_f64()
                    .map(Self::Double)
                    .ok_or_else(|| format!("number {n} too big")),
            },
            Yaml::String(s) => Ok(Self::String(s.clone())),
            Yaml::Sequence(items) => Self::array_from_yaml(items),
            Yaml::Null => Err("empty value".to_owned()),
            Yaml::Mapping(_) => Err("a mapping is not a parameter value".to_owned()),
            Yaml::Tagged(tagged) => Self::from_yaml(&tagged.value),
        }
    }

    fn array_from_yaml(items: &[Yaml]) -> Result<Self, String> {
        let values: Vec<Self> = items
            .iter()
            .map(Self::from_yaml)
            .collect::<Result<_, _>>()?;
        let mixed = || "an array mixes types; ROS arrays hold one type".to_owned();
        let all = |f: fn(&Self) -> bool| values.iter().all(f);
        Ok(if all(|v| matches!(v, Self::Bool(_))) {
            Self::BoolArray(
                values
                    .iter()
                    .map(|v| matches!(v, Self::Bool(true)))
                    .collect(),
            )
        } else if all(|v| matches!(v, Self::Integer(_))) {
            Self::IntegerArray(values.iter().filter_map(Self::as_i64).collect())
        } else if all(|v| matches!(v, Self::Double(_))) {
            Self::DoubleArray(values.iter().filter_map(Self::as_f64).collect())
        } else if all(|v| matches!(v, Self::String(_))) {
            Self::StringArray(
                values
                    .iter()
                    .filter_map(|v| v.as_str().map(str::to_owned))
                    .collect(),
            )
        } else {
            return Err(mixed());
        })
    }

    fn as_i64(&self) -> Option<i64> {
        if let Self::Integer(i) = self {
            Some(*i)
        } else {
            None
        }
    }

    fn as_f64(&self) -> Option<f64> {
        match self {
            Self::Double(d) => Some(*d),
            Self::Integer(i) => Some(*i as f64),
            _ => None,
        }
    }

    fn as_str(&self) -> Option<&str> {
        if let Self::String(s) = self {
            Some(s)
        } else {
            None
        }
    }

    /// This value as the declared type of `like`, if ROS users would expect it to be accepted:
    /// the same type, an integer for a double, or an empty array for any array type.
    fn coerce_to(self, like: &Self) -> Option<Self> {
        use ParamValue::*;
        match (self, like) {
            (Integer(i), Double(_)) => Some(Double(i as f64)),
            (IntegerArray(a), DoubleArray(_)) => {
                Some(DoubleArray(a.into_iter().map(|i| i as f64).collect()))
            }
            (v, like) if std::mem::discriminant(&v) == std::mem::discriminant(like) => Some(v),
            (v, BoolArray(_) | IntegerArray(_) | DoubleArray(_) | StringArray(_))
                if v.is_empty_array() =>
            {
                Some(like.empty_like())
            }
            _ => None,
        }
    }

    fn is_empty_array(&self) -> bool {
        match self {
            Self::BoolArray(a) => a.is_empty(),
            Self::IntegerArray(a) => a.is_empty(),
            Self::DoubleArray(a) => a.is_empty(),
            Self::StringArray(a) => a.is_empty(),
            _ => false,
        }
    }

    fn empty_like(&self) -> Self {
        match self {
            Self::BoolArray(_) => Self::BoolArray(vec![]),
            Self::IntegerArray(_) => Self::IntegerArray(vec![]),
            Self::DoubleArray(_) => Self::DoubleArray(vec![]),
            _ => Self::StringArray(vec![]),
        }
    }
}

impl ParamValue {
    /// The value as `-p name:=TEXT` text that reads back as the same value and type.
    pub fn to_command_line(&self) -> String {
        fn double(v: f64) -> String {
            // `{:?}` keeps a decimal point (`10.0`), so YAML reads a double back.
            format!("{v:?}")
        }
        fn quoted(s: &str) -> String {
            format!("'{}'", s.replace('\'', "''"))
        }
        let list = |items: Vec<String>| format!("[{}]", items.join(","));
        match self {
            Self::Bool(v) => v.to_string(),
            Self::Integer(v) => v.to_string(),
            Self::Double(v) => double(*v),
            Self::String(v) => quoted(v),
            Self::BoolArray(v) => list(v.iter().map(bool::to_string).collect()),
            Self::IntegerArray(v) => list(v.iter().map(i64::to_string).collect()),
            Self::DoubleArray(v) => list(v.iter().map(|d| double(*d)).collect()),
            Self::StringArray(v) => list(v.iter().map(|s| quoted(s)).collect()),
        }
    }
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Bool(v) => write!(f, "{v}"),
            Self::Integer(v) => write!(f, "{v}"),
            Self::Double(v) => write!(f, "{v}"),
            Self::String(v) => write!(f, "{v:?}"),
            Self::BoolArray(v) => write!(f, "{v:?}"),
            Self::IntegerArray(v) => write!(f, "{v:?}"),
            Self::DoubleArray(v) => write!(f, "{v:?}"),
            Self::StringArray(v) => write!(f, "{v:?}"),
        }
    }
}

impl From<ParamValue> for WireValue {
    fn from(value: ParamValue) -> Self {
        match value {
            ParamValue::Bool(v) => Self::Boolean(v),
            ParamValue::Integer(v) => Self::Integer(v),
            ParamValue::Double(v) => Self::Double(v),
            ParamValue::String(v) => Self::String(v),
            ParamValue::BoolArray(v) => Self::BooleanArray(v),
            ParamValue::IntegerArray(v) => Self::IntegerArray(v),
            ParamValue::DoubleArray(v) => Self::DoubleArray(v),
            ParamValue::StringArray(v) => Self::StringArray(v),
        }
    }
}

impl TryFrom<WireValue> for ParamValue {
    type Error = String;

    fn try_from(value: WireValue) -> Result<Self, String> {
        Ok(match value {
            WireValue::Boolean(v) => Self::Bool(v),
            WireValue::Integer(v) => Self::Integer(v),
            WireValue::Double(v) => Self::Double(v),
            WireValue::String(v) => Self::String(v),
            WireValue::BooleanArray(v) => Self::BoolArray(v),
            WireValue::IntegerArray(v) => Self::IntegerArray(v),
            WireValue::DoubleArray(v) => Self::DoubleArray(v),
            WireValue::StringArray(v) => Self::StringArray(v),
            other => return Err(format!("{other:?} is not a type cdpm parameters use")),
        })
    }
}

/// The bool an unquoted YAML 1.1 word stands for, as rcl reads it (`yes`, `On`, `n`, …).
fn yaml_1_1_bool(word: &str) -> Option<bool> {
    const TRUE: [&str; 11] = [
        "y", "Y", "yes", "Yes", "YES", "on", "On", "ON", "true", "True", "TRUE",
    ];
    const FALSE: [&str; 11] = [
        "n", "N", "no", "No", "NO", "off", "Off", "OFF", "false", "False", "FALSE",
    ];
    if TRUE.contains(&word) {
        Some(true)
    } else if FALSE.contains(&word) {
        Some(false)
    } else {
        None
    }
}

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
    pub choices: &'static [&'static str],
    /// Whether it may change while the node runs (through the parameter services).
    pub live: bool,
}

impl ParamSpec {
    /// A parameter with no bounds, fixed at start.
    pub fn new(name: &'static str, default: ParamValue, description: &'static str) -> Self {
        Self {
            name,
            default,
            description,
            range: None,
            choices: &[],
            live: false,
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
    pub fn choices(self, choices: &'static [&'static str]) -> Self {
        Self { choices, ..self }
    }

    /// Allows live changes.
    pub fn live(self) -> Self {
        Self { live: true, ..self }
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

/// A parameter that cannot be used, with the reason and the source of the value.
#[derive(Debug, Error, PartialEq)]
pub enum ParamError {
    /// The params file cannot be read or is not ROS 2 params YAML.
    #[error("params file {file}: {reason}")]
    File {
        /// The file.
        file: String,
        /// Why.
        reason: String,
    },
    /// A name the node does not declare.
    #[error("{origin}: unknown parameter '{name}' for node {node} (it has: {known})")]
    Unknown {
        /// Where the value came from.
        origin: String,
        /// The name.
        name: String,
        /// Node.
        node: String,
        /// The declared names.
        known: String,
    },
    /// A value of the wrong type or out of range.
    #[error("{origin}: parameter '{name}': {reason}")]
    Invalid {
        /// Where the value came from (`params file F`, `-p`, `parameter service`).
        origin: String,
        /// The name.
        name: String,
        /// Why.
        reason: String,
    },
}

/// Checks a node's declarations once: every name valid and unique, not `use_sim_time` (every
/// node has it), and every default within its own bounds.
pub fn check_declarations(specs: &[ParamSpec]) -> Result<(), ParamError> {
    let declared = |name: &str, reason: String| ParamError::Invalid {
        origin: "declaration".to_owned(),
        name: name.to_owned(),
        reason,
    };
    for (index, spec) in specs.iter().enumerate() {
        if let Some(reason) = crate::args::param_name_error(spec.name) {
            return Err(declared(spec.name, reason.to_owned()));
        }
        if spec.name == USE_SIM_TIME || specs[..index].iter().any(|s| s.name == spec.name) {
            return Err(declared(spec.name, "declared twice".to_owned()));
        }
        spec.check(spec.default.clone())
            .map_err(|reason| declared(spec.name, format!("default: {reason}")))?;
    }
    Ok(())
}

/// The resolved parameter values of one node.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameters {
    specs: Vec<ParamSpec>,
    values: BTreeMap<&'static str, ParamValue>,
    use_sim_time: bool,
}

/// `use_sim_time` is on every ROS 2 node; ros2-client declares it, we read it.
pub const USE_SIM_TIME: &str = "use_sim_time";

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

/// The parameters a ROS 2 params file gives the node `node_fqn`, in file order.
///
/// The file is a mapping from node names to `ros__parameters:` mappings. A node key is a fully
/// qualified name (`/cdpm/plant`), a base name (`plant`, read as `/plant`), or a pattern where
/// `*` matches one name token and `**` any number (`/**`, `/**/plant`, `/cdpm/*`). Nested
/// mappings are flattened with `.`.
pub fn read_params_file(
    file: &Path,
    node_fqn: &str,
) -> Result<Vec<(String, ParamValue)>, ParamError> {
    let text = std::fs::read_to_string(file).map_err(|e| ParamError::File {
        file: file.display().to_string(),
        reason: e.to_string(),
    })?;
    read_params_text(&text, &file.display().to_string(), node_fqn)
}

/// The same for the text of a params file named `file` (in errors).
pub fn read_params_text(
    text: &str,
    file: &str,
    node_fqn: &str,
) -> Result<Vec<(String, ParamValue)>, ParamError> {
    let error = |reason: String| ParamError::File {
        file: file.to_owned(),
        reason,
    };
    let yaml: Yaml = serde_norway::from_str(text).map_err(|e| error(e.to_string()))?;
    let Yaml::Mapping(nodes) = yaml else {
        return Err(error(
            "expected a mapping from node names to ros__parameters".to_owned(),
        ));
    };
    let mut found = Vec::new();
    for (key, body) in &nodes {
        let key = key
            .as_str()
            .ok_or_else(|| error(format!("node key {key:?} is not a string")))?;
        visit_node_key(key, body, node_fqn, &mut found).map_err(error)?;
    }
    Ok(found)
}

/// One node key of a params file: either `key: ros__parameters: …`, or a namespace level
/// (`cdpm: plant: ros__parameters: …` is `/cdpm/plant`), as the rcl YAML parser allows.
fn visit_node_key(
    key: &str,
    body: &Yaml,
    node_fqn: &str,
    found: &mut Vec<(String, ParamValue)>,
) -> Result<(), String> {
    let Yaml::Mapping(body) = body else {
        return Err(format!("{key}: expected a mapping with ros__parameters"));
    };
    if let Some(parameters) = body.get("ros__parameters") {
        if let Some(other) = body.keys().find(|k| k.as_str() != Some("ros__parameters")) {
            return Err(format!(
                "{key}: unexpected key {other:?} beside ros__parameters"
            ));
        }
        if node_pattern_matches(key, node_fqn) {
            flatten(parameters, "", found).map_err(|reason| format!("{key}: {reason}"))?;
        }
        return Ok(());
    }
    if body.is_empty() {
        return Err(format!("{key}: no ros__parameters"));
    }
    for (child, child_body) in body {
        let Some(child) = child.as_str() else {
            return Err(format!("{key}: key {child:?} is not a string"));
        };
        if !matches!(child_body, Yaml::Mapping(_)) {
            return Err(format!(
                "{key}: unexpected key {child:?} (expected ros__parameters or a node name)"
            ));
        }
        let path = format!(
            "{}/{}",
            key.trim_end_matches('/'),
            child.trim_start_matches('/')
        );
        visit_node_key(&path, child_body, node_fqn, found)?;
    }
    Ok(())
}

fn flatten(yaml: &Yaml, prefix: &str, out: &mut Vec<(String, ParamValue)>) -> Result<(), String> {
    let Yaml::Mapping(map) = yaml else {
        return Err("ros__parameters must be a mapping".to_owned());
    };
    for (key, value) in map {
        let key = key
            .as_str()
            .ok_or_else(|| format!("parameter key {key:?} is not a string"))?;
        let name = if prefix.is_empty() {
            key.to_owned()
        } else {
            format!("{prefix}.{key}")
        };
        if let Some(reason) = crate::args::param_name_error(&name) {
            return Err(format!("{name:?}: {reason}"));
        }
        match value {
            Yaml::Mapping(_) => flatten(value, &name, out)?,
            _ => {
                let value =
                    ParamValue::from_yaml(value).map_err(|reason| format!("{name}: {reason}"))?;
                out.push((name, value));
            }
        }
    }
    Ok(())
}

/// Whether a params-file node key matches a fully qualified node name.
pub fn node_pattern_matches(pattern: &str, node_fqn: &str) -> bool {
    let pattern = pattern.strip_prefix('/').unwrap_or(pattern);
    let name = node_fqn.strip_prefix('/').unwrap_or(node_fqn);
    let pattern: Vec<&str> = pattern.split('/').collect();
    let name: Vec<&str> = name.split('/').collect();
    tokens_match(&pattern, &name)
}

fn tokens_match(pattern: &[&str], name: &[&str]) -> bool {
    match pattern.split_first() {
        None => name.is_empty(),
        Some((&"**", rest)) => (0..=name.len()).any(|skip| tokens_match(rest, &name[skip..])),
        Some((&token, rest)) => name.split_first().is_some_and(|(first, tail)| {
            (token == "*" || token == *first) && tokens_match(rest, tail)
        }),
    }
}

/// A config with one parameter of each kind, for the tests of this crate.
#[cfg(test)]
pub(crate) mod test_config {
    use super::*;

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
}

#[cfg(test)]
mod tests {
    use super::test_config::Demo;
    use super::*;
    use std::io::Write;
    use std::path::PathBuf;

    fn file(text: &str) -> tempfile::NamedTempFile {
        let mut f = tempfile::NamedTempFile::new().unwrap();
        f.write_all(text.as_bytes()).unwrap();
        f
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
        let f = file("/cdpm/demo:\n  ros__parameters:\n    rate_hz: 7.0\n");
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
        let f = file(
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
    fn node_keys_match_like_rcl() {
        assert!(node_pattern_matches("/**", "/cdpm/plant"));
        assert!(node_pattern_matches("/**/plant", "/cdpm/plant"));
        assert!(node_pattern_matches("/**/plant", "/plant"));
        assert!(node_pattern_matches("/cdpm/*", "/cdpm/plant"));
        assert!(node_pattern_matches("plant", "/plant"));
        assert!(!node_pattern_matches("plant", "/cdpm/plant"));
        assert!(!node_pattern_matches("/cdpm/*", "/a/cdpm/plant"));
        assert!(!node_pattern_matches("/cdpm/plant", "/cdpm/plant2"));
    }

    #[test]
    fn unknown_parameter_in_a_file_is_named_with_the_file() {
        let f = file("/**:\n  ros__parameters:\n    rate: 5.0\n");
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
        let none = file("{}");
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
        let f = file("/**:\n  ros__parameters:\n    mode: realtime\n    rate_hz: 1500.0\n");
        let err = resolve::<Demo>("/demo", &with_file(f.path(), &[])).unwrap_err();
        assert_eq!(
            err.to_string(),
            "config: parameter 'rate_hz': realtime mode runs at most 1000 Hz, not 1500"
        );
    }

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

    /// The error for a params file holding `text`, without the file-name prefix.
    fn file_error(text: &str) -> String {
        let f = file(text);
        let err = read_params_file(f.path(), "/demo").unwrap_err().to_string();
        let prefix = format!("params file {}: ", f.path().display());
        err.strip_prefix(&prefix)
            .unwrap_or_else(|| panic!("{err} lacks {prefix}"))
            .to_owned()
    }

    #[test]
    fn a_params_file_must_map_node_names() {
        assert_eq!(
            file_error("- a\n- b\n"),
            "expected a mapping from node names to ros__parameters"
        );
    }

    #[test]
    fn a_node_entry_holds_only_ros_parameters() {
        assert_eq!(
            file_error("/**:\n  rate_hz: 5\n"),
            "/**: unexpected key \"rate_hz\" (expected ros__parameters or a node name)"
        );
        assert_eq!(file_error("/**: {}\n"), "/**: no ros__parameters");
    }

    #[test]
    fn nested_namespace_keys_name_the_node_as_rcl_reads_them() {
        let f = file(
            "cdpm:\n  demo:\n    ros__parameters:\n      rate_hz: 9.0\n  other:\n    ros__parameters:\n      rate_hz: 1.0\n",
        );
        assert_eq!(
            read_params_file(f.path(), "/cdpm/demo").unwrap(),
            [("rate_hz".to_owned(), ParamValue::Double(9.0))]
        );
        assert!(read_params_file(f.path(), "/demo").unwrap().is_empty());
    }

    #[test]
    fn yaml_1_1_words_are_bools_mixed_numbers_and_empty_values_are_refused() {
        assert_eq!(
            ParamValue::from_yaml_text("yes"),
            Ok(ParamValue::Bool(true))
        );
        assert_eq!(
            ParamValue::from_yaml_text("Off"),
            Ok(ParamValue::Bool(false))
        );
        assert_eq!(
            ParamValue::from_yaml_text("'yes'"),
            Ok(ParamValue::String("yes".into()))
        );
        assert_eq!(
            ParamValue::from_yaml_text("[1, 2.5]"),
            Err("an array mixes types; ROS arrays hold one type".into())
        );
        assert_eq!(ParamValue::from_yaml_text(""), Err("no value".into()));
    }

    #[test]
    fn ros_parameters_must_be_a_mapping() {
        assert_eq!(
            file_error("/**:\n  ros__parameters: 5\n"),
            "/**: ros__parameters must be a mapping"
        );
    }

    #[test]
    fn a_value_must_be_a_ros_parameter_type() {
        assert_eq!(
            file_error("/**:\n  ros__parameters:\n    g: [1, a]\n"),
            "/**: g: an array mixes types; ROS arrays hold one type"
        );
    }

    #[test]
    fn a_parameter_name_must_be_valid() {
        let err = file_error("/**:\n  ros__parameters:\n    a b: 1\n");
        assert_eq!(
            err,
            "/**: \"a b\": a parameter name is letters, digits and _ joined by '.'"
        );
    }

    #[test]
    fn yaml_syntax_errors_give_the_position() {
        let err = file_error("/**: {ros__parameters: {a: 1}\n");
        assert!(
            err.contains("did not find expected") && err.contains("line 1"),
            "{err}"
        );
    }

    #[test]
    fn a_missing_file_is_named() {
        let err = read_params_file(Path::new("/nonexistent/p.yaml"), "/demo").unwrap_err();
        assert!(
            err.to_string()
                .starts_with("params file /nonexistent/p.yaml: No such file")
        );
    }

    #[test]
    fn declarations_are_checked_once() {
        let bad_default =
            ParamSpec::new("rate", ParamValue::Double(0.0), "").double_range(1.0, 2.0);
        let twice = ParamSpec::new("a", ParamValue::Bool(true), "");
        let reserved = ParamSpec::new(USE_SIM_TIME, ParamValue::Bool(true), "");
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

    #[test]
    fn command_line_text_reads_back_as_the_same_value() {
        let values = [
            ParamValue::Bool(false),
            ParamValue::Integer(-3),
            ParamValue::Double(10.0),
            ParamValue::Double(0.132),
            ParamValue::String("7".into()),
            ParamValue::String("it's".into()),
            ParamValue::DoubleArray(vec![3.0, 3.5, 4.0]),
            ParamValue::StringArray(vec!["a b".into(), "true".into()]),
            ParamValue::IntegerArray(vec![1, 2]),
            ParamValue::BoolArray(vec![true]),
        ];
        for value in values {
            assert_eq!(
                ParamValue::from_yaml_text(&value.to_command_line()).unwrap(),
                value
            );
        }
    }

    #[test]
    fn values_cross_to_ros2_client_and_back() {
        let values = [
            ParamValue::Bool(true),
            ParamValue::Integer(-4),
            ParamValue::Double(2.5),
            ParamValue::String("s".into()),
            ParamValue::BoolArray(vec![true, false]),
            ParamValue::IntegerArray(vec![1, 2]),
            ParamValue::DoubleArray(vec![0.5]),
            ParamValue::StringArray(vec!["a".into()]),
        ];
        for v in values {
            assert_eq!(ParamValue::try_from(WireValue::from(v.clone())).unwrap(), v);
        }
    }
}
