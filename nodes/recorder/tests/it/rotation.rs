//! Rotation by size and by duration: the bag directory's files `<stem>_<index>.mcap` together
//! hold every message exactly once, each file is a complete MCAP on its own, gaps are counted
//! across files, and the directory's `metadata.yaml` lists them as one rosbag2 bag.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use crate::common::{decoded, out_path, scenario, RecorderThread};
use fracsim_msgs::{Message, MsdState, SimStatus, Time};
use fracsim_recorder::rosbag2_metadata::{
    BagInformation, MetadataFile, BAG_METADATA_FILE, ROSBAG2_METADATA_NAME, SERIALIZED_METADATA_KEY,
};
use fracsim_recorder::rotation::{RotatingSink, RotationPolicy, ROTATION_METADATA_NAME};
use fracsim_recorder::sink::{SinkOptions, SUMMARY_METADATA_NAME};
use fracsim_recorder::StopReason;
use fracsim_scenario::Compression;
use fracsim_transport::local::LocalBus;
use fracsim_transport::Publisher;

const STEP_NS: u64 = 1_000_000;

fn msd(k: u64) -> MsdState {
    let t = k as f64 * 1e-3;
    let mut m = MsdState { y: t.sin(), dy: t.cos(), u: -t, r: 1.0, ..Default::default() };
    m.set_header(Time::from_tick(k, STEP_NS), k);
    m
}

/// Metadata record `name` of a finalised file.
fn metadata(bytes: &[u8], name: &str) -> BTreeMap<String, String> {
    let summary = mcap::Summary::read(bytes).unwrap().expect("finalised");
    let idx = summary.metadata_indexes.iter().find(|m| m.name == name).unwrap_or_else(|| panic!("no {name}"));
    mcap::read::metadata(bytes, idx).unwrap().metadata
}

#[test]
fn size_rotation_splits_into_complete_files_and_counts_gaps_across_them() {
    let base = out_path("rot-size");
    let options = SinkOptions {
        compression: Compression::None,
        chunk_size_bytes: 1024,
        // Zero: every flush_if_due closes the chunk, so the size check runs after each write.
        flush_interval: Duration::ZERO,
        overwrite: true,
        status_every_ticks: 1,
        clock_every_ticks: 1,
        stream_delivery: fracsim_transport::ros2::Delivery::BestEffort,
        history_depth: fracsim_transport::config::DEFAULT_ROS2_HISTORY_DEPTH,
    };
    let policy = RotationPolicy { max_bytes: Some(8 * 1024), max_duration: None };
    let mut sink = RotatingSink::create(&base, &options, policy).unwrap();
    let h = sink.add_topic::<MsdState>(MsdState::TOPIC).unwrap();
    sink.flush().unwrap();
    const N: u64 = 1000;
    let mut skipped = Vec::new();
    let mut files_seen = 0;
    for k in 0..N {
        // Skip the first tick of every new file (a gap spanning the boundary) and tick 77.
        sink.rotate_if_due().unwrap();
        if sink.file_index() > files_seen || k == 77 {
            files_seen = sink.file_index();
            skipped.push(k);
            continue;
        }
        sink.write(h, &msd(k), 1_000 + k).unwrap();
        sink.flush_if_due(Instant::now()).unwrap();
    }
    let summary = sink.finish(StopReason::Finished, &[0]).unwrap();
    // Uncompressed MSD records are ~87 B; 8 KiB per file gives ~90 messages per file.
    assert!(summary.files.len() >= 8, "{} files", summary.files.len());
    let stem = base.file_stem().unwrap().to_string_lossy().into_owned();
    let mut all_seqs = Vec::new();
    for (i, file) in summary.files.iter().enumerate() {
        assert_eq!(file.path, RotationPolicy::bag_dir(&base).join(format!("{stem}_{i}.mcap")));
        let bytes = std::fs::read(&file.path).unwrap();
        assert_eq!(bytes.len() as u64, file.bytes);
        // Each file alone: summary, schema and channel, decodable messages.
        let got = decoded::<MsdState>(&bytes, MsdState::TOPIC);
        assert_eq!(got.len() as u64, file.messages, "file {i}");
        for (m, _, _) in &got {
            assert_eq!(*m, msd(m.seq()), "file {i} decodes");
        }
        let per_file = metadata(&bytes, SUMMARY_METADATA_NAME);
        assert_eq!(per_file["/fracsim/msd/state.count"], got.len().to_string());
        let last = i + 1 == summary.files.len();
        assert_eq!(per_file["stop_reason"], if last { "finished" } else { "rotated" });
        let rot = metadata(&bytes, ROTATION_METADATA_NAME);
        assert_eq!(rot["file_index"], i.to_string());
        if i > 0 {
            assert_eq!(rot["previous_file"], format!("{stem}_{}.mcap", i - 1));
        }
        // A file closes at the first flush past the limit: it reached 8 KiB only with its last
        // chunk (which started below the limit), then got its summary.
        if !last {
            let chunks = mcap::Summary::read(&bytes).unwrap().unwrap().chunk_indexes;
            let last_chunk = chunks.last().unwrap();
            assert!(last_chunk.chunk_start_offset < 8 * 1024, "file {i}: {last_chunk:?}");
            assert!(file.bytes >= 8 * 1024, "file {i}: {} B", file.bytes);
        }
        all_seqs.extend(got.iter().map(|g| g.0.seq()));
    }
    let want: Vec<u64> = (0..N).filter(|k| !skipped.contains(k)).collect();
    assert_eq!(all_seqs, want, "every message exactly once, in order, across the files");
    eprintln!("size rotation: {} files, {} skipped ticks", summary.files.len(), skipped.len());
    let t = &summary.topics[0];
    assert_eq!(t.count, want.len() as u64);
    // One gap per skipped tick, the boundary ones included (per-file counters cannot see them).
    assert_eq!(t.gaps, skipped.len() as u64);
    assert!(skipped.len() >= summary.files.len(), "{skipped:?}");
    assert_eq!(summary.bytes, summary.files.iter().map(|f| f.bytes).sum::<u64>());
    assert!(summary.to_string().contains(&format!("{stem}_1.mcap")), "{summary}");
    // The bag directory's metadata.yaml: every file in order with its count, the topic's total.
    let text = std::fs::read_to_string(RotationPolicy::bag_dir(&base).join(BAG_METADATA_FILE)).unwrap();
    let bag = yaml_serde::from_str::<MetadataFile>(&text).unwrap().rosbag2_bagfile_information;
    let names: Vec<String> =
        summary.files.iter().map(|f| f.path.file_name().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(bag.relative_file_paths, names);
    let counts: Vec<u64> = bag.files.iter().map(|f| f.message_count).collect();
    assert_eq!(counts, summary.files.iter().map(|f| f.messages).collect::<Vec<_>>());
    assert_eq!((bag.message_count, bag.topics_with_message_count[0].message_count), (t.count, t.count));
    // Each file's own rosbag2 record describes that file alone.
    let first = std::fs::read(&summary.files[0].path).unwrap();
    let own: BagInformation =
        yaml_serde::from_str(&metadata(&first, ROSBAG2_METADATA_NAME)[SERIALIZED_METADATA_KEY]).unwrap();
    assert_eq!((own.relative_file_paths.len(), own.message_count), (1, summary.files[0].messages));
}

#[test]
fn duration_rotation_in_a_recorder_run_loses_nothing() {
    let base = out_path("rot-time");
    let sc = scenario(
        "msd",
        "none",
        &base,
        "rotate_duration_s = 0.15\nflush_interval_ms = 20\noverwrite = true\n",
        &[],
    )
    .unwrap();
    let bus = LocalBus::new(4096);
    let rec = RecorderThread::start(&sc, &bus).unwrap();
    let mut state = bus.publisher::<MsdState>(MsdState::TOPIC).unwrap();
    let mut stat = bus.publisher::<SimStatus>(SimStatus::TOPIC).unwrap();
    // ~0.6 s of 1 kHz states: 4 rotation periods of 0.15 s.
    const N: u64 = 600;
    let start = Instant::now();
    for k in 0..N {
        state.publish(&msd(k)).unwrap();
        let due = start + Duration::from_millis(k + 1);
        std::thread::sleep(due.saturating_duration_since(Instant::now()));
    }
    let mut fin = SimStatus { flags: fracsim_msgs::STATUS_FLAG_FINISHED, ..Default::default() };
    fin.set_header(Time::from_tick(N, STEP_NS), N);
    stat.publish(&fin).unwrap();
    let summary = rec.join().unwrap();
    let elapsed_s = start.elapsed().as_secs_f64();
    // Files of 0.15 s over the publishing time plus the 0.2 s drain after the final status;
    // the VM's stalls stretch the run, so bound from both sides by the measured time.
    let expect = (elapsed_s + 0.2) / 0.15;
    let n = summary.files.len() as f64;
    assert!(n >= 3.0 && n <= expect.ceil() + 1.0, "{n} files over {elapsed_s:.2} s");
    eprintln!("duration rotation: {n} files over {elapsed_s:.2} s");
    let mut seqs = Vec::new();
    for (i, f) in summary.files.iter().enumerate() {
        let bytes = std::fs::read(&f.path).unwrap();
        assert!(mcap::Summary::read(&bytes).unwrap().is_some(), "file {i} finalised");
        seqs.extend(decoded::<MsdState>(&bytes, MsdState::TOPIC).into_iter().map(|g| g.0.seq()));
    }
    assert_eq!(seqs, (0..N).collect::<Vec<_>>(), "every state exactly once across the files");
    assert_eq!(summary.topic(MsdState::TOPIC).unwrap().gaps, 0);
    assert_eq!(summary.stop, StopReason::Finished);
}
