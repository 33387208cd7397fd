use super::{dropped_text, incomplete_reason, topic_stats, TopicStats};
use crate::recording::CDR_LE_HEADER;
use crate::scan::{ConflictCheck, Scan, ScanResult};
use byteorder::LittleEndian;
use fracsim_msgs::{
    Message, ParameterChange, RoadInput, SimStatus, Time, PARAMETER_NODE_ROAD, STATUS_FLAG_FINISHED,
    STATUS_FLAG_INPUT_LOST, STATUS_FLAG_STOPPED,
};

#[test]
fn only_a_finished_final_status_is_a_complete_run() {
    let status = |seq, flags| SimStatus { seq, flags, ..SimStatus::default() };
    assert_eq!(incomplete_reason(Some(&status(10_000, STATUS_FLAG_FINISHED | STATUS_FLAG_INPUT_LOST))), None);
    assert_eq!(
        incomplete_reason(Some(&status(1234, STATUS_FLAG_STOPPED))).as_deref(),
        Some("the sim was stopped by a signal at tick 1234")
    );
    assert_eq!(
        incomplete_reason(Some(&status(900, 0))).as_deref(),
        Some("the recording ends at the sim's tick 900 without a final status")
    );
    assert_eq!(incomplete_reason(None).as_deref(), Some("no sim status recorded"));
}

/// Both passes of the summary over `messages` (topic, record seq, data), as over a file.
fn passes(messages: &[(&str, u32, Vec<u8>)]) -> (ScanResult, Vec<TopicStats>) {
    let mut scan = Scan::default();
    for (topic, seq, data) in messages {
        scan.add(topic, "", *seq, data).unwrap();
    }
    let scan = scan.finish();
    let mut check = ConflictCheck::default();
    for (topic, seq, data) in messages {
        check.add(&scan, topic, *seq, data);
    }
    let stats = topic_stats(&scan, &check.conflicting());
    (scan, stats)
}

fn counts(stats: &[TopicStats], topic: &str) -> (u64, u64, u64) {
    let t = stats.iter().find(|t| t.topic == topic).unwrap();
    (t.count, t.duplicates, t.conflicting)
}

#[test]
fn only_repeats_with_different_contents_conflict() {
    let road = |seq, byte| (RoadInput::TOPIC, seq, vec![byte]);
    // seq 1 repeated identically (a restarted road), seq 2 twice with other contents, then
    // a third time: three repeats, one conflicting tick.
    let messages = [road(0, 0), road(1, 1), road(1, 1), road(2, 2), road(2, 9), road(2, 7), road(3, 3)];
    let (_, stats) = passes(&messages);
    assert_eq!(counts(&stats, RoadInput::TOPIC), (7, 3, 1));
    assert!(stats[0].mixed());
    let (_, stats) = passes(&messages[..3]);
    assert_eq!(counts(&stats, RoadInput::TOPIC), (3, 1, 0));
    assert!(!stats[0].mixed());
    // A repeat far from its first (a second run started from tick 0 later) is found too.
    let far: Vec<_> = (0..5000).map(|s| road(s, s as u8)).chain([road(0, 77)]).collect();
    assert_eq!(counts(&passes(&far).1, RoadInput::TOPIC), (5001, 1, 1));
}

fn status_message(seq: u64, flags: u32) -> (&'static str, u32, Vec<u8>) {
    let mut data = CDR_LE_HEADER.to_vec();
    cdr_encoding::to_writer::<_, LittleEndian, _>(
        &mut data,
        &SimStatus { seq, flags, ..SimStatus::default() },
    )
    .unwrap();
    (SimStatus::TOPIC, seq as u32, data)
}

#[test]
fn a_final_status_repeating_the_last_periodic_tick_belongs_to_the_run() {
    // Stopped right after the periodic status of tick 1000: the final status has tick 1000 too.
    let run = [status_message(900, 0), status_message(1000, 0), status_message(1000, STATUS_FLAG_STOPPED)];
    let (scan, stats) = passes(&run);
    assert_eq!(counts(&stats, SimStatus::TOPIC), (3, 0, 0));
    // And the run's last status is the final one, not the periodic one of the same tick.
    let last = scan.last_status.unwrap();
    assert_eq!((last.seq, last.flags), (1000, STATUS_FLAG_STOPPED));
    // Anywhere else, or two finals, or on another topic, the repeat counts.
    let mixed = [status_message(1000, 0), status_message(1000, STATUS_FLAG_STOPPED), status_message(1100, 0)];
    assert_eq!(counts(&passes(&mixed).1, SimStatus::TOPIC), (3, 1, 1));
    let finals = [status_message(1000, STATUS_FLAG_FINISHED), status_message(1000, STATUS_FLAG_STOPPED)];
    assert_eq!(counts(&passes(&finals).1, SimStatus::TOPIC), (2, 1, 1));
    let on_road: Vec<_> = run.iter().map(|(_, seq, data)| (RoadInput::TOPIC, *seq, data.clone())).collect();
    assert_eq!(counts(&passes(&on_road).1, RoadInput::TOPIC), (3, 1, 1));
}

#[test]
fn ticks_lost_at_the_ends_of_a_finished_run_are_counted_and_shown() {
    let road = |seq| (RoadInput::TOPIC, seq, vec![seq as u8]);
    // The run finished at tick 10; the road was recorded for ticks 2..=7 only, one gap (5).
    let mut messages: Vec<_> = [2, 3, 4, 6, 7].map(road).to_vec();
    messages.push(status_message(10, STATUS_FLAG_FINISHED));
    let (_, stats) = passes(&messages);
    let t = stats.iter().find(|t| t.topic == RoadInput::TOPIC).unwrap();
    assert_eq!((t.missing, t.missing_at_ends), (1, (2, 3)));
    let s = stats.iter().find(|t| t.topic == SimStatus::TOPIC).unwrap();
    assert_eq!(s.missing_at_ends, (0, 0), "the status has its own period");
    let summary = super::Summary {
        path: "x.mcap".into(),
        size_bytes: 0,
        finalised: true,
        truncated: None,
        topics: stats,
        model: None,
        metrics: None,
        last_status: None,
        last_faults: None,
        input_topics: Vec::new(),
        incomplete: None,
        changed_while_running: Vec::new(),
        recorder_gaps: Default::default(),
    };
    let text = summary.to_string();
    assert!(text.contains("missing 1 "), "{text}");
    assert!(text.contains("+ 2 not recorded at the start and 3 at the end"), "{text}");
    // Without a final status the ends are unknown: nothing is claimed.
    let (_, stats) = passes(&[2, 3, 4].map(road));
    assert_eq!(stats[0].missing_at_ends, (0, 0));
}

#[test]
fn parameter_changes_are_events_and_a_change_while_running_is_named() {
    let change = |name: &str, value: f64, seq: u64| {
        let msg = ParameterChange::new(PARAMETER_NODE_ROAD, name, &[value], Time::default(), seq);
        let mut data = CDR_LE_HEADER.to_vec();
        cdr_encoding::to_writer::<_, LittleEndian, _>(&mut data, &msg).unwrap();
        (ParameterChange::TOPIC, seq as u32, data)
    };
    // The start-up values (two at tick 0), then one change at tick 810.
    let messages = [
        change("speed_kmh", 60.0, 0),
        change("harmonic.amplitude_m", 0.05, 0),
        // A second value at the start-up tick is still the start (an LQR's two weights each
        // came with a `gains` record at tick 0 once).
        change("harmonic.amplitude_m", 0.05, 0),
        change("speed_kmh", 30.0, 810),
    ];
    let (scan, stats) = passes(&messages);
    assert_eq!(scan.changed_while_running, ["road speed_kmh = [30.0] from tick 810"]);
    let t = stats.iter().find(|t| t.topic == ParameterChange::TOPIC).unwrap();
    assert_eq!(
        (t.missing, t.missing_at_ends, t.duplicates, t.conflicting),
        (0, (0, 0), 0, 0),
        "events, not ticks"
    );
}

#[test]
fn the_drop_count_names_the_publishers_that_dropped() {
    let none = SimStatus { dropped: 0, ..Default::default() };
    assert_eq!(dropped_text(&none), "0");
    let some = SimStatus { dropped: 36_708, dropped_clock: 36_700, dropped_state: 8, ..Default::default() };
    assert_eq!(dropped_text(&some), "36708 (state 8, /clock 36700)");
}
