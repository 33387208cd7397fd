//! The live view judged by the Foxglove WebSocket protocol's own client (@foxglove/ws-protocol,
//! run with node) and the ROS 2 decoder Foxglove uses (@foxglove/rosmsg2-serialization): a
//! real-time half-car run is watched from its first tick, and what the client decoded from the
//! advertised schemas must be, sample for sample, what the recorder wrote.

use std::collections::BTreeMap;
use std::time::Duration;

use fracsim_msgs::{
    HalfCarState, Message, RoadInput, RosMessage, SimStatus, STATUS_FLAGS_FINAL, STATUS_FLAG_FINISHED,
};
use fracsim_plot::recording::Recording;
use fracsim_plot::series::by_tick;
use fracsim_tests::graph::{wait_until, GraphRun};
use fracsim_tests::live_view::{start_live_client, start_live_view, summary_row};
use serde_json::Value;

const STATE: &str = HalfCarState::TOPIC;

fn realtime_half_car(tag: &str, duration_s: f64) -> GraphRun {
    GraphRun::new(tag, "half-car")
        .unwrap()
        .set("sim.mode=\"realtime\"")
        .duration(duration_s)
        .external("foxglove")
}

/// The client's decoded messages of `topic`, in arrival order.
fn received<'a>(result: &'a Value, topic: &str) -> &'a Vec<Value> {
    result["messages"][topic].as_array().unwrap_or_else(|| panic!("no {topic} in the client's result"))
}

/// Every field the client decoded equals the recorded message's (numbers exactly: f64 → CDR →
/// JavaScript double → JSON → f64 is lossless).
fn same_fields(decoded: &Value, recorded: &Value, what: &str) {
    let (d, r) = (decoded.as_object().unwrap(), recorded.as_object().unwrap());
    assert_eq!(d.keys().collect::<Vec<_>>(), r.keys().collect::<Vec<_>>(), "{what}: fields");
    for (k, rv) in r {
        match (rv, &d[k]) {
            (Value::Object(_), dv) => same_fields(dv, rv, &format!("{what}.{k}")),
            (rv, dv) => assert_eq!(dv.as_f64(), rv.as_f64(), "{what}.{k}: decoded {dv}, recorded {rv}"),
        }
    }
}

#[test]
fn a_foxglove_protocol_client_decodes_every_half_car_state_of_a_real_time_run_as_recorded() {
    let run = realtime_half_car("live", 2.0);
    let (view, url) = start_live_view(&run).unwrap();
    assert!(url.starts_with("ws://127.0.0.1:"), "{url}");
    let out = run.dir.join("client.json");
    let topics = [STATE, RoadInput::TOPIC, SimStatus::TOPIC];
    let client = start_live_client(&url, &out, &topics, &run.dir.join("client.err")).unwrap();
    run.run().unwrap();
    let (view_ok, view_out) = view.wait(Duration::from_secs(30)).unwrap();
    assert!(view_ok, "fracsim-foxglove failed: {view_out:?}");
    let (client_ok, client_out) = client.wait(Duration::from_secs(30)).unwrap();
    let err = std::fs::read_to_string(run.dir.join("client.err")).unwrap_or_default();
    assert!(client_ok, "the client failed: {client_out:?} {err}");
    let result: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();

    // The server says what it serves: this run, and each topic of the graph with the
    // recording's schema name and encodings.
    let info = &result["serverInfo"]["metadata"];
    assert_eq!(
        (info["scenario"].as_str(), info["namespace"].as_str()),
        (Some("half-car"), Some(run.id.as_str()))
    );
    let channels: BTreeMap<&str, (&str, &str, &str)> = result["channels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let s = |k: &str| c[k].as_str().unwrap();
            (s("topic"), (s("encoding"), s("schemaEncoding"), s("schemaName")))
        })
        .collect();
    let want = BTreeMap::from([
        (STATE, ("cdr", "ros2msg", HalfCarState::ROS_TYPE)),
        (RoadInput::TOPIC, ("cdr", "ros2msg", RoadInput::ROS_TYPE)),
        (SimStatus::TOPIC, ("cdr", "ros2msg", SimStatus::ROS_TYPE)),
    ]);
    assert_eq!(channels, want);

    let rec = Recording::open(&run.recording).unwrap();
    let recorded: BTreeMap<u64, HalfCarState> =
        by_tick::<HalfCarState>(&rec).unwrap().into_iter().map(|s| (s.seq, s)).collect();
    assert_eq!(recorded.len(), 2001, "the recording misses states");
    let states = received(&result, STATE);
    // Subscribed before the sim's first tick: at least 90 % of the 2001 states (a loaded VM
    // may stall the live view past its 64-sample queue; that loss is counted below).
    assert!(states.len() * 10 >= 2001 * 9, "the client got {} of 2001 states", states.len());
    let mut last_seq = None;
    for s in states {
        let msg = &s["msg"];
        let seq = msg["seq"].as_u64().unwrap();
        assert!(last_seq.is_none_or(|l| seq > l), "seq {seq} after {last_seq:?}: out of order or repeated");
        last_seq = Some(seq);
        let want = serde_json::to_value(recorded[&seq]).unwrap();
        same_fields(msg, &want, &format!("state {seq}"));
    }
    let statuses = received(&result, SimStatus::TOPIC);
    let last = &statuses.last().unwrap()["msg"];
    assert_eq!(
        last["flags"].as_u64().unwrap() & u64::from(STATUS_FLAGS_FINAL),
        u64::from(STATUS_FLAG_FINISHED)
    );
    assert!(received(&result, RoadInput::TOPIC).len() * 10 >= 2001 * 9);

    // The node's own count: every state received or counted lost, and all it served reached
    // this (fast) client.
    let (got, served, lost) = summary_row(&view_out, STATE).unwrap_or_else(|| panic!("{view_out:?}"));
    assert_eq!(got + lost, 2001, "{view_out:?}");
    assert_eq!(served as usize, states.len(), "{view_out:?}");
    eprintln!("live view: the protocol client decoded {} of 2001 half-car states as recorded ({lost} lost before the live view)", states.len());
}

#[test]
fn a_stalled_live_view_never_holds_the_run_back_and_counts_what_it_missed() {
    let run = realtime_half_car("livestall", 3.0);
    let (view, url) = start_live_view(&run).unwrap();
    let out = run.dir.join("client.json");
    let client = start_live_client(&url, &out, &[STATE], &run.dir.join("client.err")).unwrap();
    let graph = run.spawn().unwrap();
    let started =
        wait_until(Duration::from_secs(60), || graph.output_so_far().1.contains("fracsim-sim ready"));
    assert!(started, "{:?}", graph.output_so_far());
    // Half a second without the live view (SIGSTOP): the publishers overwrite its queue.
    std::thread::sleep(Duration::from_millis(800));
    let pid = view.child.id().to_string();
    assert!(std::process::Command::new("kill").args(["-STOP", &pid]).status().unwrap().success());
    std::thread::sleep(Duration::from_millis(500));
    assert!(std::process::Command::new("kill").args(["-CONT", &pid]).status().unwrap().success());
    let output = graph.wait_with_output().unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let (view_ok, view_out) = view.wait(Duration::from_secs(30)).unwrap();
    assert!(view_ok, "{view_out:?}");
    let (client_ok, _) = client.wait(Duration::from_secs(30)).unwrap();
    assert!(client_ok);

    // The run did not notice: every state recorded, nothing dropped by the sim.
    let rec = Recording::open(&run.recording).unwrap();
    assert_eq!(by_tick::<HalfCarState>(&rec).unwrap().len(), 3001);
    let status = *by_tick::<SimStatus>(&rec).unwrap().last().unwrap();
    assert_eq!((status.flags & STATUS_FLAGS_FINAL, status.dropped), (STATUS_FLAG_FINISHED, 0), "{status:?}");
    // The live view lost about the 500 ms it was stopped less its 64-sample queue, and knows it:
    // received + lost = every tick.
    let (got, _, lost) = summary_row(&view_out, STATE).unwrap_or_else(|| panic!("{view_out:?}"));
    assert_eq!(got + lost, 3001, "{view_out:?}");
    assert!((300..=1200).contains(&lost), "lost {lost} states in a 500 ms stop: {view_out:?}");
    // ... and told the client, which saw the gap in seq.
    let result: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let warned =
        result["statuses"].as_array().unwrap().iter().any(|s| {
            s["level"].as_u64() == Some(1) && s["message"].as_str().is_some_and(|m| m.contains(STATE))
        });
    assert!(warned, "no warning status: {}", result["statuses"]);
    let seqs: Vec<u64> = received(&result, STATE).iter().map(|s| s["msg"]["seq"].as_u64().unwrap()).collect();
    let missing =
        seqs[0] + seqs.windows(2).map(|w| w[1] - w[0] - 1).sum::<u64>() + (3000 - seqs[seqs.len() - 1]);
    assert!(missing >= lost, "the client misses {missing} ticks, the live view lost {lost}");
    eprintln!("stalled live view: lost {lost} of 3001 states (counted and told), the run recorded all and dropped none");
}
