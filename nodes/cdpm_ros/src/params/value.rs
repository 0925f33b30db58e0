//! The value of a parameter: one of the ROS 2 parameter types, read from YAML (params files,
//! launch files, `-p`), written back as `-p` text, and crossed to and from ros2-client's wire type.

use std::fmt;

use ros2_client::ParameterValue as WireValue;
use serde_norway::Value as Yaml;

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
    pub(super) fn coerce_to(self, like: &Self) -> Option<Self> {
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

#[cfg(test)]
mod tests {
    use super::*;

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
