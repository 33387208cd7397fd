//! `recover`: a good recording cut at many offsets is rewritten into a finalised file holding
//! exactly the messages of the chunks that were complete before the cut (counted independently
//! through the original file's chunk index), and bad invocations name the file with exit code 2.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command as Process;
use std::time::Duration;

use crate::common::out_path;
use fracsim_msgs::{Message, MsdState, SimStatus, Time};
use fracsim_recorder::recover::{recover, RecoverError, EXIT_RECOVER_USAGE};
use fracsim_recorder::rosbag2_metadata::{
    parse_qos_profiles, BagInformation, QosProfile, ROSBAG2_METADATA_NAME, SERIALIZED_METADATA_KEY,
};
use fracsim_recorder::sink::{
    McapSink, SinkOptions, QOS_METADATA_KEY, SUMMARY_METADATA_NAME, TYPE_HASH_METADATA_KEY,
};
use fracsim_recorder::StopReason;
use fracsim_scenario::Compression;

const BIN: &str = env!("CARGO_BIN_EXE_fracsim-recorder");
const STEP_NS: u64 = 1_000_000;
const T0_NS: u64 = 1_700_000_000_000_000_000;

/// A finalised recording of `n` MSD states (1 kHz) and a status every 10 ticks, in small
/// chunks (1 KiB) so a cut falls between many chunks.
fn good_file(name: &str, n: u64) -> Vec<u8> {
    let path = out_path(name);
    let options = SinkOptions {
        compression: Compression::Zstd,
        chunk_size_bytes: 1024,
        flush_interval: Duration::from_secs(3600),
        overwrite: true,
        status_every_ticks: 1,
        clock_every_ticks: 1,
        stream_delivery: fracsim_transport::ros2::Delivery::BestEffort,
        history_depth: fracsim_transport::config::DEFAULT_ROS2_HISTORY_DEPTH,
    };
    let mut sink = McapSink::create(&path, &options).unwrap();
    let state = sink.add_topic::<MsdState>(MsdState::TOPIC).unwrap();
    let status = sink.add_topic::<SimStatus>(SimStatus::TOPIC).unwrap();
    sink.flush().unwrap();
    for k in 0..n {
        let t = k as f64 * 1e-3;
        let mut m = MsdState { y: t.sin(), dy: t.cos(), u: 1.0, r: 1.0, ..Default::default() };
        m.set_header(Time::from_tick(k, STEP_NS), k);
        sink.write(state, &m, T0_NS + k * STEP_NS).unwrap();
        if k % 10 == 0 {
            let mut s = SimStatus { overruns: k, ..Default::default() };
            s.set_header(Time::from_tick(k, STEP_NS), k);
            sink.write(status, &s, T0_NS + k * STEP_NS + 1).unwrap();
        }
    }
    sink.finish(StopReason::Finished, &[0, 0]).unwrap();
    std::fs::read(&path).unwrap()
}

/// (topic, sequence, log time, payload) of every message, in file order.
type Msg = (String, u32, u64, Vec<u8>);

fn messages_of(bytes: &[u8]) -> Vec<Msg> {
    mcap::MessageStream::new(bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .map(|m| (m.channel.topic.clone(), m.sequence, m.log_time, m.data.into_owned()))
        .collect()
}

/// The messages of the chunks that end at or before `cut`, read through the original file's
/// summary (chunk index + seeking), independent of the linear reading `recover` does. Also the
/// end offset of the last such chunk.
fn expected(good: &[u8], summary: &mcap::Summary, cut: u64) -> (Vec<Msg>, u64) {
    let mut out = Vec::new();
    let mut last_end = 0;
    for idx in &summary.chunk_indexes {
        let end = idx.chunk_start_offset + idx.chunk_length;
        if end > cut {
            break;
        }
        last_end = end;
        for m in summary.stream_chunk(good, idx).unwrap() {
            let m = m.unwrap();
            out.push((m.channel.topic.clone(), m.sequence, m.log_time, m.data.into_owned()));
        }
    }
    (out, last_end)
}

#[test]
fn truncated_at_many_offsets_recovers_exactly_the_complete_chunks() {
    let good = good_file("recover-good", 2000);
    let summary = mcap::Summary::read(&good).unwrap().unwrap();
    // Enough chunks that the cuts below land before, inside and between many of them.
    assert!(summary.chunk_indexes.len() > 30, "{} chunks", summary.chunk_indexes.len());
    let first_chunk = summary.chunk_indexes[0].chunk_start_offset;
    let data_end = summary.chunk_indexes.last().map(|c| c.chunk_start_offset + c.chunk_length).unwrap();
    let input = out_path("recover-cut");
    let output = out_path("recover-out");
    let mut cuts: Vec<u64> = (first_chunk..good.len() as u64).step_by(211).collect();
    // Exactly at chunk boundaries and one byte short of them.
    for idx in summary.chunk_indexes.iter().step_by(7) {
        let end = idx.chunk_start_offset + idx.chunk_length;
        cuts.extend([end - 1, end]);
    }
    cuts.push(good.len() as u64);
    let mut full_recoveries = 0;
    for &cut in &cuts {
        std::fs::write(&input, &good[..cut as usize]).unwrap();
        let report = recover(&input, &output, true).unwrap();
        let out = std::fs::read(&output).unwrap();
        // Finalised: a summary with a chunk index a seeking reader uses.
        assert!(mcap::Summary::read(&out).unwrap().is_some(), "cut {cut}: no summary");
        let (want, last_chunk_end) = expected(&good, &summary, cut);
        let got = messages_of(&out);
        assert_eq!(got.len(), want.len(), "cut {cut}: message count");
        assert!(got == want, "cut {cut}: messages differ from the complete chunks'");
        assert_eq!(report.messages(), want.len() as u64, "cut {cut}");
        assert_eq!(report.input_bytes, cut);
        // What was kept reaches at least the last complete chunk and never past the cut.
        assert!(report.kept_bytes >= last_chunk_end && report.kept_bytes <= cut, "cut {cut}: {report:?}");
        if cut < data_end {
            assert_eq!(report.dropped_tail_bytes, cut - report.kept_bytes, "cut {cut}");
            assert!(!report.input_finalised);
        }
        if let Some(last) = want.last() {
            // States and statuses are written in log-time order, so the last one is the latest.
            assert_eq!(report.last_log_time_ns(), Some(last.2), "cut {cut}");
        }
        if cut == good.len() as u64 {
            assert!(report.input_finalised && report.tail_error.is_none());
            assert_eq!(report.dropped_tail_bytes, 0);
            // The finalised input ends with the rosbag2 and the recorder's summary records: the
            // summary record is copied, the rosbag2 one replaced by the rebuilt one.
            assert_eq!((report.metadata_records, report.rosbag2_replaced), (1, 1));
            let meta = mcap::Summary::read(&out).unwrap().unwrap();
            let index = meta.metadata_indexes.iter().find(|i| i.name == SUMMARY_METADATA_NAME).unwrap();
            let rec = mcap::read::metadata(&out, index).unwrap();
            assert_eq!(rec.metadata["/fracsim/msd/state.count"], "2000");
            full_recoveries += 1;
        }
    }
    assert_eq!(full_recoveries, 1);
    eprintln!(
        "recover: {} cuts of a {} B file with {} chunks",
        cuts.len(),
        good.len(),
        summary.chunk_indexes.len()
    );
    // The whole file back: every state and status, with channel metadata kept.
    std::fs::write(&input, &good).unwrap();
    recover(&input, &output, true).unwrap();
    let out = std::fs::read(&output).unwrap();
    let got = messages_of(&out);
    assert_eq!(got.iter().filter(|m| m.0 == MsdState::TOPIC).count(), 2000);
    assert_eq!(got.iter().filter(|m| m.0 == SimStatus::TOPIC).count(), 200);
    let meta = mcap::Summary::read(&out).unwrap().unwrap();
    let orig = &summary.channels;
    for (id, ch) in &meta.channels {
        assert_eq!(ch.metadata, orig[id].metadata, "channel {} metadata kept", ch.topic);
        assert_eq!(ch.topic, orig[id].topic);
    }
    let header = crate::common::header_profile(&out);
    assert_eq!(header, "ros2");
}

#[test]
fn a_cut_inside_the_header_is_not_mcap_and_bad_invocations_name_the_file() {
    let good = good_file("recover-hdr", 50);
    let input = out_path("recover-hdr-cut");
    let output = out_path("recover-hdr-out");
    for cut in [0usize, 4, 8, 12, 20] {
        std::fs::write(&input, &good[..cut]).unwrap();
        let err = recover(&input, &output, true).unwrap_err();
        assert!(matches!(err, RecoverError::NotMcap { .. }), "cut {cut}: {err}");
        assert_eq!(err.exit_code(), EXIT_RECOVER_USAGE);
        assert!(err.to_string().contains(&input.display().to_string()), "{err}");
    }
    std::fs::write(&input, b"not an mcap file at all, just text\n").unwrap();
    assert!(matches!(recover(&input, &output, true), Err(RecoverError::NotMcap { .. })));
    let missing = Path::new("/nonexistent/dir/in.mcap");
    let err = recover(missing, &output, true).unwrap_err();
    assert!(
        matches!(err, RecoverError::Input { .. }) && err.to_string().contains("/nonexistent/dir/in.mcap")
    );
    // OUT exists: refused without --force, untouched.
    std::fs::write(&input, &good).unwrap();
    std::fs::write(&output, b"precious").unwrap();
    let err = recover(&input, &output, false).unwrap_err();
    assert!(matches!(err, RecoverError::OutputExists { .. }), "{err}");
    assert_eq!(err.exit_code(), EXIT_RECOVER_USAGE);
    assert_eq!(std::fs::read(&output).unwrap(), b"precious");
    assert!(matches!(recover(&input, &input, true), Err(RecoverError::SameFile { .. })));
}

#[test]
fn binary_recover_subcommand_prints_what_it_recovered_and_exits_2_on_errors() {
    let good = good_file("recover-bin", 500);
    let input = out_path("recover-bin-cut");
    let output = out_path("recover-bin-out");
    let summary = mcap::Summary::read(&good).unwrap().unwrap();
    // Cut in the middle of the 5th chunk: chunks 0..4 survive.
    let fifth = &summary.chunk_indexes[4];
    let cut = fifth.chunk_start_offset + fifth.chunk_length / 2;
    std::fs::write(&input, &good[..cut as usize]).unwrap();
    let (want, _) = expected(&good, &summary, cut);
    let run = Process::new(BIN).arg("recover").arg(&input).arg(&output).output().unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "{stdout}{}", String::from_utf8_lossy(&run.stderr));
    assert!(stdout.contains(&format!("{} messages in 4 chunks", want.len())), "{stdout}");
    assert!(stdout.contains(&format!("dropped at the tail {}", cut - fifth.chunk_start_offset)), "{stdout}");
    assert!(stdout.contains("/fracsim/msd/state") && stdout.contains("last log time"), "{stdout}");
    assert_eq!(messages_of(&std::fs::read(&output).unwrap()), want);
    // OUT exists now: exit 2 naming it; --force replaces it.
    let again = Process::new(BIN).arg("recover").arg(&input).arg(&output).output().unwrap();
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains(&output.display().to_string()));
    let forced = Process::new(BIN).args(["recover", "--force"]).arg(&input).arg(&output).status().unwrap();
    assert!(forced.success());
    let missing = Process::new(BIN).args(["recover", "/nonexistent/x.mcap"]).arg(&output).output().unwrap();
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent/x.mcap"));
    // --help shows both modes.
    let help = Process::new(BIN).arg("--help").output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout);
    assert!(help.contains("recover") && help.contains("--scenario"), "{help}");
    let none = Process::new(BIN).output().unwrap();
    assert_eq!(none.status.code(), Some(2), "neither --scenario nor a subcommand");
}

/// One topic of a `serialized_metadata` YAML.
#[derive(Debug, Default, PartialEq)]
struct BagEntry {
    type_name: String,
    format: String,
    qos: Vec<QosProfile>,
    hash: String,
    count: u64,
}

/// The file's one `rosbag2` record read back as rosbag2's typed version 9 document (unknown or
/// missing keys fail): per topic its entry, and the top-level (message_count, starting time,
/// duration).
fn bag_record(bytes: &[u8]) -> (BTreeMap<String, BagEntry>, (u64, u64, u64)) {
    let s = mcap::Summary::read(bytes).unwrap().unwrap();
    let indexes: Vec<_> = s.metadata_indexes.iter().filter(|i| i.name == ROSBAG2_METADATA_NAME).collect();
    assert_eq!(indexes.len(), 1, "exactly one rosbag2 record");
    let yaml = mcap::read::metadata(bytes, indexes[0]).unwrap().metadata[SERIALIZED_METADATA_KEY].clone();
    let bag: BagInformation = yaml_serde::from_str(&yaml).unwrap_or_else(|e| panic!("{e}:\n{yaml}"));
    let topics = bag
        .topics_with_message_count
        .into_iter()
        .map(|t| {
            let m = t.topic_metadata;
            let entry = BagEntry {
                type_name: m.type_name,
                format: m.serialization_format,
                qos: m.offered_qos_profiles,
                hash: m.type_description_hash,
                count: t.message_count,
            };
            (m.name, entry)
        })
        .collect();
    assert_eq!(bag.files.len(), 1);
    assert_eq!(bag.files[0].message_count, bag.message_count, "the one file holds every message");
    (topics, (bag.message_count, bag.starting_time.nanoseconds_since_epoch, bag.duration.nanoseconds))
}

#[test]
fn recovered_file_has_a_rosbag2_record_counting_what_it_holds() {
    let good = good_file("recover-bag", 2000);
    let summary = mcap::Summary::read(&good).unwrap().unwrap();
    let input = out_path("recover-bag-cut");
    let output = out_path("recover-bag-out");
    // Cut inside a chunk about 60 % in, then the whole (finalised) file.
    let idx = &summary.chunk_indexes[summary.chunk_indexes.len() * 3 / 5];
    let cuts = [idx.chunk_start_offset + idx.chunk_length / 2, good.len() as u64];
    for cut in cuts {
        std::fs::write(&input, &good[..cut as usize]).unwrap();
        let report = recover(&input, &output, true).unwrap();
        let out = std::fs::read(&output).unwrap();
        let msgs = messages_of(&out);
        let (topics, (total, start, duration)) = bag_record(&out);
        // Counts per topic, total, start and duration: computed here from the messages in OUT.
        let mut counts: BTreeMap<String, u64> = BTreeMap::new();
        for m in &msgs {
            *counts.entry(m.0.clone()).or_default() += 1;
        }
        let got: BTreeMap<String, u64> = topics.iter().map(|(t, e)| (t.clone(), e.count)).collect();
        assert_eq!(got, counts, "cut {cut}: per-topic counts");
        assert_eq!(total, msgs.len() as u64, "cut {cut}");
        let first = msgs.iter().map(|m| m.2).min().unwrap();
        let last = msgs.iter().map(|m| m.2).max().unwrap();
        assert_eq!((start, duration), (first, last - first), "cut {cut}: start, duration");
        // Type, format, QoS and hash are the channels' own.
        let out_summary = mcap::Summary::read(&out).unwrap().unwrap();
        for ch in out_summary.channels.values() {
            let want = BagEntry {
                type_name: ch.schema.as_ref().unwrap().name.clone(),
                format: ch.message_encoding.clone(),
                qos: parse_qos_profiles(&ch.metadata[QOS_METADATA_KEY]).unwrap(),
                hash: ch.metadata[TYPE_HASH_METADATA_KEY].clone(),
                count: counts[&ch.topic],
            };
            assert_eq!(topics[&ch.topic], want, "cut {cut}: {}", ch.topic);
        }
        let whole = cut == good.len() as u64;
        assert_eq!(report.rosbag2_replaced, u64::from(whole), "cut {cut}");
        if whole {
            assert_eq!((counts[MsdState::TOPIC], counts[SimStatus::TOPIC]), (2000, 200));
        } else {
            assert!(counts[MsdState::TOPIC] < 2000 && counts[MsdState::TOPIC] > 1000, "{counts:?}");
        }
        assert!(report.to_string().contains("rosbag2 metadata record rebuilt"), "{report}");
    }
}

#[test]
fn the_input_under_another_name_is_refused_even_with_force_and_left_whole() {
    let good = good_file("recover-links", 500);
    let input = out_path("recover-links-in");
    std::fs::write(&input, &good).unwrap();
    let hard = out_path("recover-links-hard");
    std::fs::hard_link(&input, &hard).unwrap();
    let soft = out_path("recover-links-soft");
    std::os::unix::fs::symlink(&input, &soft).unwrap();
    let dotted = input.parent().unwrap().join(".").join(input.file_name().unwrap());
    for other in [&hard, &soft, &dotted] {
        let err = recover(&input, other, true).unwrap_err();
        assert!(matches!(err, RecoverError::SameFile { .. }), "{}: {err}", other.display());
        assert_eq!(err.exit_code(), EXIT_RECOVER_USAGE);
        assert!(err.to_string().contains(&other.display().to_string()), "{err}");
    }
    // The bytes are untouched (a hard link once got the input truncated to 1/5).
    assert_eq!(std::fs::read(&input).unwrap(), good);
    let run = Process::new(BIN).args(["recover", "--force"]).arg(&input).arg(&hard).output().unwrap();
    assert_eq!(run.status.code(), Some(2), "{}", String::from_utf8_lossy(&run.stderr));
    assert_eq!(std::fs::read(&input).unwrap(), good);
}
