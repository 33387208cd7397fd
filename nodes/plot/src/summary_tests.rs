use super::{conflicting_seqs, incomplete_reason, missing_seqs, own_messages};
use crate::recording::{RecordedMessage, Recording, TopicRecording, CDR_LE_HEADER};
use crate::series::by_tick;
use byteorder::LittleEndian;
use fracsim_msgs::{
    Message, RoadInput, SimStatus, STATUS_FLAG_FINISHED, STATUS_FLAG_INPUT_LOST, STATUS_FLAG_STOPPED,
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

#[test]
fn per_tick_topic_counts_each_hole() {
    // 0..=9 without 3, 4 and 7: three missing.
    assert_eq!(missing_seqs(&[0, 1, 2, 5, 6, 8, 9]), 3);
    assert_eq!(missing_seqs(&[]), 0);
    assert_eq!(missing_seqs(&[42]), 0);
}

#[test]
fn decimated_topic_counts_on_its_stride() {
    // A 10 Hz status of a 1 kHz sim: every 100th tick, a final status at 1234; 400 is lost.
    let seqs = [0, 100, 200, 300, 500, 600, 700, 800, 900, 1000, 1100, 1200, 1234];
    assert_eq!(missing_seqs(&seqs), 1);
    let whole: Vec<u32> = (0..=12).map(|k| k * 100).chain([1234]).collect();
    assert_eq!(missing_seqs(&whole), 0);
}

#[test]
fn only_repeats_with_different_contents_conflict() {
    let m =
        |sequence, byte| RecordedMessage { log_time_ns: 0, publish_time_ns: 0, sequence, data: vec![byte] };
    // seq 1 repeated identically (a restarted road), seq 2 twice with other contents, then
    // a third time: one conflicting tick.
    let messages = [m(0, 0), m(1, 1), m(1, 1), m(2, 2), m(2, 9), m(2, 7), m(3, 3)];
    assert_eq!(conflicting_seqs(&messages), 1);
    assert_eq!(conflicting_seqs(&messages[..3]), 0);
}

fn status_message(seq: u64, flags: u32) -> RecordedMessage {
    let mut data = CDR_LE_HEADER.to_vec();
    cdr_encoding::to_writer::<_, LittleEndian, _>(
        &mut data,
        &SimStatus { seq, flags, ..SimStatus::default() },
    )
    .unwrap();
    RecordedMessage { log_time_ns: 0, publish_time_ns: 0, sequence: seq as u32, data }
}

#[test]
fn a_final_status_repeating_the_last_periodic_tick_belongs_to_the_run() {
    // Stopped right after the periodic status of tick 1000: the final status has tick 1000 too.
    let run = [status_message(900, 0), status_message(1000, 0), status_message(1000, STATUS_FLAG_STOPPED)];
    let own = own_messages(SimStatus::TOPIC, &run);
    assert_eq!((own.len(), conflicting_seqs(own)), (2, 0));
    // Anywhere else, or two finals, or on another topic, the repeat counts.
    let mixed = [status_message(1000, 0), status_message(1000, STATUS_FLAG_STOPPED), status_message(1100, 0)];
    assert_eq!(conflicting_seqs(own_messages(SimStatus::TOPIC, &mixed)), 1);
    let finals = [status_message(1000, STATUS_FLAG_FINISHED), status_message(1000, STATUS_FLAG_STOPPED)];
    assert_eq!(conflicting_seqs(own_messages(SimStatus::TOPIC, &finals)), 1);
    assert_eq!(conflicting_seqs(own_messages(RoadInput::TOPIC, &run)), 1);
    // And the run's last status is the final one, not the periodic one of the same tick.
    let topic = TopicRecording { messages: run.to_vec(), ..TopicRecording::default() };
    let rec = Recording {
        path: "stopped.mcap".into(),
        size_bytes: 0,
        profile: "ros2".into(),
        topics: [(SimStatus::TOPIC.to_string(), topic)].into(),
        finalised: true,
        truncated: None,
        recorder_stop: None,
    };
    let last = *by_tick::<SimStatus>(&rec).unwrap().last().unwrap();
    assert_eq!((last.seq, last.flags), (1000, STATUS_FLAG_STOPPED));
}
