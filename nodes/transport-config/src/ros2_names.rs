//! ROS 2 names of a run: its namespace and the topic names under it.

use crate::ConfigError;

/// Checks a run namespace: empty, or ROS 2 name tokens (a letter or `_`, then letters, digits
/// and `_`, no `__`) joined by `/`, with no leading or trailing `/`.
pub fn validate_namespace(namespace: &str) -> Result<(), ConfigError> {
    let token_ok = |t: &str| {
        let mut chars = t.chars();
        chars.next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
            && !t.contains("__")
    };
    if namespace.is_empty() || namespace.split('/').all(token_ok) {
        return Ok(());
    }
    Err(ConfigError {
        field: "transport.namespace",
        value: format!("{namespace:?}"),
        reason: "must be ROS 2 name tokens (a letter or '_', then letters, digits or '_'; no '__') \
                 joined by '/', e.g. \"rig_a\" or \"lab/rig_a\""
            .into(),
    })
}

/// The ROS 2 name of `topic` in the run's `namespace`: `/<namespace><topic>`, or `topic` itself
/// without a namespace (as `fracsim_transport::ros2::Ros2Node::ros_name` names it).
pub fn ros_topic_name(namespace: &str, topic: &str) -> String {
    if namespace.is_empty() {
        topic.to_string()
    } else {
        format!("/{namespace}{topic}")
    }
}
