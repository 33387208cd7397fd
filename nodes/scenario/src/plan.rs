//! The graph plan of a scenario, computed once: which node processes run, in which order they
//! start and stop, which namespace and iceoryx2 file prefix isolate the run, where it records,
//! and where it records. The supervisor (`fracsim-run`) reads this
//! plan; the nodes read the topic facts of [`crate::graph`] from the same scenario.

use std::path::PathBuf;

use fracsim_transport_config::TransportKind;

use crate::{Mode, NodeKind, Scenario};

/// What a scenario's graph is, for whoever starts and supervises it.
#[derive(Debug, Clone, PartialEq)]
pub struct GraphPlan {
    /// The scenario's name (`scenario.name`).
    pub name: String,
    /// The sim's mode.
    pub mode: Mode,
    /// The nodes in the order they start ([`start_order`]).
    pub start_order: Vec<NodeKind>,
    /// `transport.namespace` (empty: none).
    pub namespace: String,
    /// `transport.iceoryx2.file_prefix` (`None`: iceoryx2's default).
    pub iox_file_prefix: Option<String>,
    /// `transport.transports`.
    pub transports: Vec<TransportKind>,
    /// `recorder.out`, if the scenario names the recording.
    pub recording: Option<PathBuf>,
}

/// The scenario's nodes in the order they start: the live view first (its port may be taken),
/// then the recorder (it must see every sample), the controller, the road, the sim last (its
/// first state starts the run).
pub fn start_order(scenario: &Scenario) -> Vec<NodeKind> {
    let mut nodes = scenario.nodes();
    nodes.sort_by_key(|n| match n {
        NodeKind::Foxglove => 0,
        NodeKind::Recorder => 1,
        NodeKind::Controller => 2,
        NodeKind::Road => 3,
        NodeKind::Sim => 4,
    });
    nodes
}

/// The order nodes are stopped in: the sim (so its final status goes out), the road, the
/// controller, the live view, the recorder last (it records everything the others sent).
pub const STOP_ORDER: [NodeKind; 5] =
    [NodeKind::Sim, NodeKind::Road, NodeKind::Controller, NodeKind::Foxglove, NodeKind::Recorder];

impl GraphPlan {
    /// The plan of `scenario` as loaded (every override applied).
    pub fn of(scenario: &Scenario) -> Self {
        let t = &scenario.transport;
        Self {
            name: scenario.scenario.name.clone(),
            mode: scenario.sim.mode,
            start_order: start_order(scenario),
            namespace: t.namespace.clone(),
            iox_file_prefix: t.iceoryx2.file_prefix.clone(),
            transports: t.transports.clone(),
            recording: scenario.recorder.out.clone(),
        }
    }

    /// Whether `node` is in the graph.
    pub fn has(&self, node: NodeKind) -> bool {
        self.start_order.contains(&node)
    }

    /// The graph's nodes in [`STOP_ORDER`].
    pub fn stop_order(&self) -> Vec<NodeKind> {
        STOP_ORDER.into_iter().filter(|n| self.has(*n)).collect()
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;

    fn scenario(text: &str, sets: &[&str]) -> Scenario {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let text = format!("[scenario]\nname = \"p\"\nduration_s = 1.0\n{text}");
        Scenario::from_toml_str(&text, Path::new("p.toml"), &sets).unwrap()
    }

    #[test]
    fn nodes_start_recorder_first_and_sim_last_and_stop_sim_first_and_recorder_last() {
        use NodeKind::*;
        let active = scenario(
            "[sim]\nmodel = \"quarter_car\"\nmode = \"realtime\"\n[controller]\nmode = \"state_feedback\"\n",
            &[],
        );
        let plan = GraphPlan::of(&active);
        assert_eq!(plan.start_order, [Foxglove, Recorder, Controller, Road, Sim]);
        assert_eq!(plan.stop_order(), [Sim, Road, Controller, Foxglove, Recorder]);
        let vdp = GraphPlan::of(&scenario("[sim]\nmodel = \"vdp\"\n", &[]));
        assert_eq!(
            (vdp.start_order.as_slice(), vdp.stop_order().as_slice()),
            (&[Recorder, Sim][..], &[Sim, Recorder][..])
        );
    }
}
