//! The checks of the names a command line gives (parameters, nodes, namespaces, topics), with
//! errors that say in words what is wrong.

use super::ArgsError;
use crate::params::param_name_error;

fn bad_name(flag: &str, text: &str, reason: &str) -> ArgsError {
    ArgsError::BadName {
        flag: flag.to_owned(),
        text: text.to_owned(),
        reason: reason.to_owned(),
    }
}

pub(super) fn check_param_name(flag: &str, name: &str) -> Result<(), ArgsError> {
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

pub(super) fn check_base_name(flag: &str, name: &str) -> Result<(), ArgsError> {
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

pub(super) fn check_namespace(flag: &str, namespace: &str) -> Result<(), ArgsError> {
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

pub(super) fn check_topic_name(flag: &str, name: &str) -> Result<(), ArgsError> {
    let name = name.strip_prefix("~/").unwrap_or(name);
    ros2_client::Name::parse(name).map(|_| ()).map_err(|e| {
        bad_name(
            flag,
            name,
            &format!("not a valid topic name: {}", describe_name_error(&e)),
        )
    })
}
