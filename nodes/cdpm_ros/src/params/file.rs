//! The ROS 2 params file: which of its node keys name a node, and the parameters it gives that
//! node, nested mappings flattened into `.`-joined names.

use std::path::Path;

use serde_norway::Value as Yaml;

use super::{ParamError, ParamValue, param_name_error};

/// One parameter a params file gives a node.
#[derive(Clone, Debug, PartialEq)]
pub struct FileParameter {
    /// Its name, nested mappings joined with `.`.
    pub name: String,
    /// Its value.
    pub value: ParamValue,
    /// Whether it came under a node key that names no node: one whose last token is a wildcard
    /// (`/**`, `/*`, `/cdpm/*`), a block shared by every node. rclcpp ignores a parameter such a
    /// block gives that the node does not declare; given by name, it is a typo.
    pub for_any_node: bool,
}

/// The parameters a ROS 2 params file gives the node `node_fqn`, in file order.
///
/// The file is a mapping from node names to `ros__parameters:` mappings. A node key is a fully
/// qualified name (`/cdpm/plant`), a base name (`plant`, read as `/plant`), or a pattern where
/// `*` matches one name token and `**` any number (`/**`, `/**/plant`, `/cdpm/*`). Nested
/// mappings are flattened with `.`.
pub fn read_params_file(file: &Path, node_fqn: &str) -> Result<Vec<FileParameter>, ParamError> {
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
) -> Result<Vec<FileParameter>, ParamError> {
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
    found: &mut Vec<FileParameter>,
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
            let mut flat = Vec::new();
            flatten(parameters, "", &mut flat).map_err(|reason| format!("{key}: {reason}"))?;
            let for_any_node = key
                .rsplit('/')
                .next()
                .is_some_and(|last| last.contains('*'));
            found.extend(flat.into_iter().map(|(name, value)| FileParameter {
                name,
                value,
                for_any_node,
            }));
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
        if let Some(reason) = param_name_error(&name) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::test_config::params_file;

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

    /// The error for a params file holding `text`, without the file-name prefix.
    fn file_error(text: &str) -> String {
        let f = params_file(text);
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
        let f = params_file(
            "cdpm:\n  demo:\n    ros__parameters:\n      rate_hz: 9.0\n  other:\n    ros__parameters:\n      rate_hz: 1.0\n",
        );
        assert_eq!(
            read_params_file(f.path(), "/cdpm/demo").unwrap(),
            [FileParameter {
                name: "rate_hz".to_owned(),
                value: ParamValue::Double(9.0),
                for_any_node: false
            }]
        );
        assert!(read_params_file(f.path(), "/demo").unwrap().is_empty());
    }

    #[test]
    fn a_block_whose_last_token_is_a_wildcard_is_for_any_node() {
        let f = params_file(
            "/**:\n  ros__parameters:\n    a: 1\n/cdpm/*:\n  ros__parameters:\n    b: 2\n\
             /**/demo:\n  ros__parameters:\n    c: 3\n/cdpm/demo:\n  ros__parameters:\n    d: 4\n",
        );
        let scopes: Vec<(String, bool)> = read_params_file(f.path(), "/cdpm/demo")
            .unwrap()
            .into_iter()
            .map(|p| (p.name, p.for_any_node))
            .collect();
        let expected = [("a", true), ("b", true), ("c", false), ("d", false)];
        assert_eq!(scopes, expected.map(|(n, any)| (n.to_owned(), any)));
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
}
