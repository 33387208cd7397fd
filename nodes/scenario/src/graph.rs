//! The graph a scenario runs: which topics it carries, which of them the recorder records, and
//! which node subscribes to what. Every node reads it from the same scenario file, so a
//! publisher knows which subscribers to wait for before its first sample (ROS 2 discovery) and
//! the recorder knows what to record, from this one table.

use fracsim_msgs::{
    Command, DacOutput, FaultStatus, Message, ParameterChange, Reference, RoadInput, SimStatus, CLOCK_TOPIC,
};
use fracsim_transport_config::{ros_topic_name, TransportKind};

use crate::{ControllerMode, ModelKind, NodeKind, Scenario, ScenarioError};

/// The state topic of `model`.
pub fn state_topic(model: ModelKind) -> &'static str {
    model.state_topic()
}

/// The measured-state topic the sim publishes when `[faults.state]` sets a fault (the state as
/// the controller's sensors report it; see [`fracsim_msgs::MEASURED_STATE_TOPICS`]), else none.
pub fn measured_state_topic(scenario: &Scenario) -> Option<&'static str> {
    if scenario.faults.state.any() {
        fracsim_msgs::measured_topic_of(state_topic(scenario.sim.model))
    } else {
        None
    }
}

/// The topic the controller reads the plant's state from: the measured state with
/// `[faults.state]`, else the state.
pub fn controller_state_topic(scenario: &Scenario) -> &'static str {
    measured_state_topic(scenario).unwrap_or_else(|| state_topic(scenario.sim.model))
}

/// Every topic of the scenario's graph, in recording (channel) order: the model's state (and
/// its measured state with `[faults.state]`, the DAC output for vdp), the road if the road node
/// runs, reference and command if the controller runs, the sim status, the fault counts when
/// `[faults]` sets any, the parameter changes ([`has_parameters`]) and `/clock` when ros2 is
/// among `[transport] transports` (the sim publishes it on ROS 2 only).
pub fn graph_topics(scenario: &Scenario) -> Vec<&'static str> {
    let nodes = scenario.nodes();
    let mut topics = vec![state_topic(scenario.sim.model)];
    topics.extend(measured_state_topic(scenario));
    if scenario.sim.model == ModelKind::Vdp {
        topics.push(DacOutput::TOPIC);
    }
    if nodes.contains(&NodeKind::Road) {
        topics.push(RoadInput::TOPIC);
    }
    if nodes.contains(&NodeKind::Controller) {
        topics.push(Reference::TOPIC);
        topics.push(Command::TOPIC);
    }
    topics.push(SimStatus::TOPIC);
    if scenario.faults.any() {
        topics.push(FaultStatus::TOPIC);
    }
    if has_parameters(scenario) {
        topics.push(ParameterChange::TOPIC);
    }
    if scenario.transport.uses(TransportKind::Ros2) {
        topics.push(CLOCK_TOPIC);
    }
    topics
}

/// Whether the sim's and the controller's loop threads are pinned to two different CPUs
/// (`fracsim_transport::realtime_knobs::loop_cpus` says which): in a closed loop at pace max,
/// unless the scenario pins the sim itself (`sim.cpu_affinity`). Each tick the sim waits for
/// the controller's command and the controller for the sim's state, both polling; on one CPU
/// every hop is a context switch. Left to the scheduler, the pair shared a CPU in some runs:
/// in-process, quarter-car-active ran at 54 000 to 117 000 ticks/s from one run to the next.
pub fn pins_the_loop(scenario: &Scenario) -> bool {
    scenario.runs_at_max_pace()
        && scenario.nodes().contains(&NodeKind::Controller)
        && scenario.sim.cpu_affinity.is_empty()
}

/// Whether the graph has nodes with ROS 2 parameters, when ros2 is among `[transport]
/// transports`: the road (its speed), and the controller of a law with a design (state
/// feedback, PID). They publish the changes they apply on [`ParameterChange::TOPIC`].
pub fn has_parameters(scenario: &Scenario) -> bool {
    let designed = matches!(scenario.controller.mode, ControllerMode::StateFeedback | ControllerMode::Pid);
    scenario.transport.uses(TransportKind::Ros2) && (scenario.nodes().contains(&NodeKind::Road) || designed)
}

/// The topics to record: [`graph_topics`], filtered by `recorder.topics` when it is not empty,
/// without `/clock` when `recorder.record_clock` is false. A name in `recorder.topics` that is
/// not a topic of the graph (or `/clock` with `record_clock = false`) is a config error naming it.
pub fn recorded_topics(scenario: &Scenario) -> Result<Vec<&'static str>, ScenarioError> {
    let mut graph = graph_topics(scenario);
    let wanted = &scenario.recorder.topics;
    if !scenario.recorder.record_clock {
        if wanted.iter().any(|w| w == CLOCK_TOPIC) {
            return Err(ScenarioError::invalid(
                "recorder",
                "topics",
                CLOCK_TOPIC,
                "listed while recorder.record_clock = false",
            ));
        }
        graph.retain(|t| *t != CLOCK_TOPIC);
    }
    if wanted.is_empty() {
        return Ok(graph);
    }
    if let Some(bad) = wanted.iter().find(|w| !graph.contains(&w.as_str())) {
        return Err(ScenarioError::invalid(
            "recorder",
            "topics",
            bad,
            format!("not a topic of this scenario's graph (one of {})", graph.join(", ")),
        ));
    }
    Ok(graph.into_iter().filter(|t| wanted.iter().any(|w| w == t)).collect())
}

/// The `seq` stride of `topic`: `status_every_ticks` for the sim status and the fault counts
/// ([`fracsim_msgs::STATUS_PERIOD_TOPICS`]), `clock_every_ticks` for `/clock`, `u64::MAX` (no
/// step is a gap) for event topics ([`fracsim_msgs::EVENT_TOPICS`]), else 1.
pub fn seq_stride(topic: &str, status_every_ticks: u64, clock_every_ticks: u64) -> u64 {
    if fracsim_msgs::STATUS_PERIOD_TOPICS.contains(&topic) {
        status_every_ticks
    } else if topic == CLOCK_TOPIC {
        clock_every_ticks
    } else if fracsim_msgs::EVENT_TOPICS.contains(&topic) {
        // Any step is no gap.
        u64::MAX
    } else {
        1
    }
}

/// The topics the live view serves: every topic of [`graph_topics`] but `/clock` (Foxglove
/// keeps time by the messages' log times).
pub fn live_topics(scenario: &Scenario) -> Vec<&'static str> {
    graph_topics(scenario).into_iter().filter(|t| *t != CLOCK_TOPIC).collect()
}

/// The nodes of the graph that subscribe to `topic`: the road to the model's state and the
/// status, the controller to [`controller_state_topic`] and the status, the sim to the road,
/// the command and (MSD) the reference, the recorder to what it records ([`recorded_topics`]),
/// the live view to [`live_topics`].
pub fn subscribers_of(scenario: &Scenario, topic: &str) -> Vec<NodeKind> {
    let nodes = scenario.nodes();
    let state = state_topic(scenario.sim.model);
    let reads = |node: NodeKind| match node {
        NodeKind::Sim => {
            topic == RoadInput::TOPIC
                || topic == Command::TOPIC
                || (topic == Reference::TOPIC && scenario.sim.model == ModelKind::Msd)
        }
        NodeKind::Road => topic == state || topic == SimStatus::TOPIC,
        NodeKind::Controller => topic == controller_state_topic(scenario) || topic == SimStatus::TOPIC,
        NodeKind::Recorder => recorded_topics(scenario).is_ok_and(|r| r.contains(&topic)),
        NodeKind::Foxglove => live_topics(scenario).contains(&topic),
    };
    nodes.into_iter().filter(|&n| reads(n)).collect()
}

/// The nodes of the graph that read `topic` over ROS 2 — the ones its publisher must see
/// matched before the first sample, since DDS topics are volatile: every subscriber when ROS 2
/// carries the graph (`TransportConfig::between_nodes`), the recorder's `/clock` always, else
/// none (ROS 2 then only serves outside tools, and `/clock`, which is ROS 2 only).
pub fn ros2_subscribers_of(scenario: &Scenario, topic: &str) -> Vec<NodeKind> {
    if !scenario.transport.uses(TransportKind::Ros2) {
        return Vec::new();
    }
    if topic == CLOCK_TOPIC || scenario.transport.between_nodes() == Some(TransportKind::Ros2) {
        subscribers_of(scenario, topic)
    } else {
        Vec::new()
    }
}

/// What a publisher of `topic` waits for before its first sample: the topic as the ROS 2 graph
/// shows it (the run's namespace included) and the names of the nodes that read it over ROS 2
/// ([`ros2_subscribers_of`]; none: nothing to wait for). A node passes it, with its port, to
/// `fracsim_transport::matching::wait_for_subscribers`, for at most [`match_timeout`].
pub fn ros2_readers(scenario: &Scenario, topic: &str) -> (String, Vec<&'static str>) {
    let readers = ros2_subscribers_of(scenario, topic).iter().map(|n| n.name()).collect();
    (ros_topic_name(&scenario.transport.namespace, topic), readers)
}

/// How long a publisher waits for its ROS 2 readers to match (`transport.ros2.match_timeout_ms`).
pub fn match_timeout(scenario: &Scenario) -> std::time::Duration {
    std::time::Duration::from_millis(scenario.transport.ros2.match_timeout_ms)
}

/// Refuses a transport set that cannot connect the graph's nodes when each runs as its own
/// process (the node binaries): crossbeam channels only reach threads of one process, so a set
/// whose transport between nodes ([`fracsim_transport_config::TransportConfig::between_nodes`])
/// is crossbeam — `["crossbeam"]`, or `["crossbeam", "ros2"]`, where crossbeam is preferred —
/// would start every node and stall at the first sample.
pub fn check_between_processes(scenario: &Scenario) -> Result<(), ScenarioError> {
    let t = &scenario.transport;
    if t.between_nodes() != Some(TransportKind::Crossbeam) {
        return Ok(());
    }
    let nodes: Vec<&str> = scenario.nodes().iter().map(|n| n.name()).collect();
    let listed: Vec<&str> = t.transports.iter().map(|k| k.name()).collect();
    Err(ScenarioError::invalid(
        "transport",
        "transports",
        format!("{listed:?}"),
        format!(
            "crossbeam only connects threads of one process, and this graph's nodes ({}) would \
             read each other over it (it is preferred to ros2) while they run as separate \
             processes: select \"iceoryx2\" (one host) or \"ros2\" without crossbeam (any host), \
             or run the graph in one process (run.sh --in-process)",
            nodes.join(", ")
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use fracsim_msgs::{MsdState, QuarterCarState};
    use std::path::Path;

    fn scenario(model: &str, extra: &str) -> Scenario {
        let text = format!("[scenario]\nname = \"g\"\nduration_s = 1.0\n[sim]\nmodel = \"{model}\"\n{extra}");
        Scenario::from_toml_str(&text, Path::new("g.toml"), &[]).unwrap()
    }

    #[test]
    fn only_a_closed_loop_at_pace_max_that_does_not_pin_the_sim_pins_its_loop() {
        let max = "mode = \"lockstep\"\npace = \"max\"\n";
        let lqr = "[controller]\nmode = \"state_feedback\"\n";
        assert!(pins_the_loop(&scenario("quarter_car", &format!("{max}{lqr}"))));
        // Real time, or lockstep at wall pace: the scheduler places them.
        let realtime = "mode = \"realtime\"\n";
        assert!(!pins_the_loop(&scenario("quarter_car", &format!("{realtime}{lqr}"))));
        let wall = "mode = \"lockstep\"\npace = \"wall\"\n";
        assert!(!pins_the_loop(&scenario("quarter_car", &format!("{wall}{lqr}"))));
        // No controller: nothing waits for the sim's state every tick.
        assert!(!pins_the_loop(&scenario("quarter_car", max)));
        // The scenario's own pin wins.
        assert!(!pins_the_loop(&scenario("quarter_car", &format!("{max}cpu_affinity = [0]\n{lqr}"))));
    }

    #[test]
    fn each_topic_names_the_nodes_that_read_it() {
        let s = scenario(
            "quarter_car",
            "[controller]\nmode = \"passive\"\n[transport]\ntransports = [\"ros2\"]\n",
        );
        use NodeKind::*;
        assert_eq!(subscribers_of(&s, QuarterCarState::TOPIC), [Road, Controller, Recorder]);
        assert_eq!(subscribers_of(&s, SimStatus::TOPIC), [Road, Controller, Recorder]);
        assert_eq!(subscribers_of(&s, RoadInput::TOPIC), [Sim, Recorder]);
        assert_eq!(subscribers_of(&s, Command::TOPIC), [Sim, Recorder]);
        // Only the MSD's sim reads the reference.
        assert_eq!(subscribers_of(&s, Reference::TOPIC), [Recorder]);
        assert_eq!(subscribers_of(&s, CLOCK_TOPIC), [Recorder]);
        assert_eq!(ros2_subscribers_of(&s, RoadInput::TOPIC), [Sim, Recorder]);
        let msd =
            scenario("msd", "[controller]\nmode = \"pid\"\n[recorder]\ntopics = [\"/fracsim/msd/state\"]\n");
        assert_eq!(subscribers_of(&msd, Reference::TOPIC), [Sim]);
        assert_eq!(subscribers_of(&msd, MsdState::TOPIC), [Controller, Recorder]);
        assert_eq!(subscribers_of(&msd, Command::TOPIC), [Sim]);
        // Over iceoryx2 (+ ROS 2 for tools), only the recorder's /clock is read over ROS 2.
        assert!(ros2_subscribers_of(&msd, MsdState::TOPIC).is_empty());
        assert!(ros2_subscribers_of(&msd, CLOCK_TOPIC).is_empty(), "not recorded");
        // With a state fault the controller reads the measured state, the road the true one.
        let noisy =
            scenario("quarter_car", "[controller]\nmode = \"passive\"\n[faults.state]\nnoise_std = 0.1\n");
        let measured = "/fracsim/quarter_car/measured_state";
        assert_eq!(graph_topics(&noisy)[..2], [QuarterCarState::TOPIC, measured]);
        assert_eq!(subscribers_of(&noisy, QuarterCarState::TOPIC), [Road, Recorder]);
        assert_eq!(subscribers_of(&noisy, measured), [Controller, Recorder]);
        let vdp = scenario("vdp", "");
        assert_eq!(subscribers_of(&vdp, DacOutput::TOPIC), [Recorder]);
        assert_eq!(ros2_subscribers_of(&vdp, CLOCK_TOPIC), [Recorder]);
    }

    #[test]
    fn crossbeam_between_the_nodes_is_refused_between_processes() {
        for refused in ["[\"crossbeam\"]", "[\"crossbeam\", \"ros2\"]", "[\"ros2\", \"crossbeam\"]"] {
            let text = format!("[controller]\nmode = \"pid\"\n[transport]\ntransports = {refused}\n");
            let e = check_between_processes(&scenario("msd", &text)).unwrap_err().to_string();
            assert!(
                e.contains("transports")
                    && e.contains("crossbeam")
                    && e.contains("sim, controller, recorder"),
                "{refused}: {e}"
            );
        }
        for ok in ["[\"crossbeam\", \"iceoryx2\"]", "[\"ros2\"]", "[\"iceoryx2\"]"] {
            let s = scenario("msd", &format!("[transport]\ntransports = {ok}\n"));
            check_between_processes(&s).unwrap_or_else(|e| panic!("{ok}: {e}"));
        }
    }
}
