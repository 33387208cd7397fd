//! The lines a node prints on its stdout for its supervisor, which reads them through the
//! node's stdout pipe (and copies every line to the node's log): `fracsim-<node> ready` once
//! its ports are open, `fracsim-sim final: <how the run ended>` just before the sim's final
//! status goes out, `fracsim-foxglove: live view at <url>`, and `fracsim-<node> report: <json>`
//! with what the node did, as it exits.

use fracsim_scenario::NodeKind;

/// What one stdout line of a node says.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NodeLine {
    /// Its ports are open.
    Ready,
    /// The sim's final status, as text (`finished at tick 10000`, ...).
    Final(String),
    /// The live view's address.
    LiveView(String),
    /// What the node did, as JSON.
    Report(String),
    /// Anything else (a summary the node prints).
    Other,
}

/// Reads one stdout line of `node`.
pub fn parse(node: NodeKind, line: &str) -> NodeLine {
    let program = format!("fracsim-{}", node.name());
    let line = line.trim_end();
    if line == format!("{program} ready") {
        return NodeLine::Ready;
    }
    if let Some(rest) = line.strip_prefix(&format!("{program} final: ")) {
        return NodeLine::Final(rest.to_string());
    }
    if let Some(rest) = line.strip_prefix(&format!("{program}: live view at ")) {
        return NodeLine::LiveView(rest.to_string());
    }
    if let Some(rest) = line.strip_prefix(&format!("{program} report: ")) {
        return NodeLine::Report(rest.to_string());
    }
    NodeLine::Other
}

/// Whether the sim's final status text says the run reached its last tick.
pub fn finished(final_text: &str) -> bool {
    final_text.starts_with("finished")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_line_is_read_for_its_own_node_only() {
        use NodeKind::*;
        assert_eq!(parse(Sim, "fracsim-sim ready\n"), NodeLine::Ready);
        assert_eq!(parse(Road, "fracsim-sim ready"), NodeLine::Other);
        assert_eq!(
            parse(Sim, "fracsim-sim final: finished at tick 3000"),
            NodeLine::Final("finished at tick 3000".into())
        );
        assert_eq!(
            parse(Foxglove, "fracsim-foxglove: live view at ws://127.0.0.1:8765"),
            NodeLine::LiveView("ws://127.0.0.1:8765".into())
        );
        assert_eq!(
            parse(Road, "fracsim-road report: {\"skipped\":3}"),
            NodeLine::Report("{\"skipped\":3}".into())
        );
        assert_eq!(parse(Recorder, "recording: x.mcap"), NodeLine::Other);
        assert!(finished("finished at tick 3") && !finished("failed at tick 3"));
    }
}
