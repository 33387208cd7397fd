//! Rotation for long HIL runs: a [`RotatingSink`] wraps [`McapSink`] and, when
//! `recorder.rotate_size_bytes` or `recorder.rotate_duration_s` is set, writes a rosbag2 bag
//! directory: `recorder.out` without `.mcap` is the directory, holding `<stem>_<index>.mcap`
//! (index 0, 1, 2, …) and a `metadata.yaml` listing every file closed so far (rewritten after
//! each, so a crash leaves a bag of the closed files), which rosbag2 and rosbags open as one
//! bag. Every file is a complete MCAP file on its own (header, every schema and channel
//! re-registered with the same ids, its own `rosbag2` and `fracsim_recorder` metadata records
//! with its per-file counts, summary, footer), plus a [`ROTATION_METADATA_NAME`] record naming
//! its index and neighbours. Sequence continuity and gaps are counted over the whole run, across
//! file boundaries, in the [`RecordingSummary`] (which lists the files). Without rotation the
//! recording is exactly `recorder.out`.
//!
//! A file rotated out is finalised (summary, footer, `fsync`, then `metadata.yaml`) on a thread
//! of its own ([`ClosingFile`]): the drain loop never waits for the disk. Finalising a 600 s
//! file of the 1 h soak (146 MB) takes 89–163 ms, longer than a 1 kHz run's 64-sample iceoryx2
//! queues hold: done inline, it lost 22–66 states at the start of each of files 1–5.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use fracsim_msgs::{Message, RosMessage};
use fracsim_scenario::RecorderSection;

use crate::rosbag2_metadata::{write_metadata_file, BagMetadata, BAG_METADATA_FILE};
use crate::sink::{prepare_output, McapSink, SinkOptions, TopicHandle};
use crate::summary::{RecordedFile, RecordingSummary, StopReason, TickSource, TopicStats};
use crate::NodeError;

/// Name of the metadata record every rotated file carries (`file_index`, `previous_file`,
/// `run_first_file`, and per topic `<topic>.run_count` / `<topic>.run_gaps` so far).
pub const ROTATION_METADATA_NAME: &str = "fracsim_recorder_rotation";

/// When to start a new file (a file without messages is never closed by time).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RotationPolicy {
    /// Bytes on disk after which the file is closed at its next flush (`None`: no size limit).
    pub max_bytes: Option<u64>,
    /// Wall time after which the file is closed (`None`: no time limit).
    pub max_duration: Option<Duration>,
}

impl RotationPolicy {
    /// The policy of a `[recorder]` section (0 = off for either limit).
    pub fn from_section(section: &RecorderSection) -> Self {
        let max_duration = (section.rotate_duration_s > 0.0 && section.rotate_duration_s.is_finite())
            .then(|| Duration::from_secs_f64(section.rotate_duration_s));
        Self { max_bytes: (section.rotate_size_bytes > 0).then_some(section.rotate_size_bytes), max_duration }
    }

    /// Whether the recording is split at all.
    pub fn enabled(&self) -> bool {
        self.max_bytes.is_some() || self.max_duration.is_some()
    }

    /// The path of file `index`: `base` itself without rotation, else `<stem>_<index>.mcap` in
    /// the bag directory ([`RotationPolicy::bag_dir`]).
    pub fn file_path(&self, base: &Path, index: usize) -> PathBuf {
        if !self.enabled() {
            return base.to_path_buf();
        }
        Self::bag_dir(base).join(format!("{}_{index}.mcap", stem_of(base)))
    }

    /// The bag directory of a rotated recording at `base`: `base` without its extension.
    pub fn bag_dir(base: &Path) -> PathBuf {
        base.with_file_name(stem_of(base))
    }
}

/// The file stem of `base` (`recording` if it has none).
fn stem_of(base: &Path) -> String {
    base.file_stem().map_or_else(|| "recording".into(), |s| s.to_string_lossy().into_owned())
}

impl RotationPolicy {
    /// With rotation and `overwrite`, empties the bag directory of an earlier recording's files
    /// (its `.mcap` files and `metadata.yaml`), so the new bag lists only its own. Creating the
    /// directory, and refusing an existing first file without `overwrite`, is
    /// [`prepare_output`]'s, as for every file.
    fn clear_bag_dir(&self, base: &Path, overwrite: bool) -> Result<(), NodeError> {
        let dir = Self::bag_dir(base);
        if !(self.enabled() && overwrite && dir.is_dir()) {
            return Ok(());
        }
        let io = |source: std::io::Error| NodeError::Io { path: dir.clone(), source };
        for entry in std::fs::read_dir(&dir).map_err(io)? {
            let path = entry.map_err(io)?.path();
            let ours = path.extension().is_some_and(|e| e == "mcap")
                || path.file_name().is_some_and(|n| n == BAG_METADATA_FILE);
            if ours {
                std::fs::remove_file(&path).map_err(io)?;
            }
        }
        Ok(())
    }
}

/// (Re)writes the bag directory `dir`'s `metadata.yaml` listing `files`, the files closed so
/// far.
fn write_bag_metadata(dir: &Path, files: &[BagMetadata]) -> Result<(), NodeError> {
    write_metadata_file(dir, files)
        .map(drop)
        .map_err(|source| NodeError::Io { path: dir.join(BAG_METADATA_FILE), source })
}

/// Registers topic `M` with a fresh file (`McapSink::add_topic_ticked::<M>`).
type Register = fn(&mut McapSink, &str, TickSource) -> Result<TopicHandle, NodeError>;

/// A rotated-out file being finalised on its own thread: its path, and the thread, which
/// answers the file as closed and its timed flushes.
struct ClosingFile {
    path: PathBuf,
    thread: JoinHandle<Result<(RecordedFile, u64), NodeError>>,
}

impl ClosingFile {
    /// Waits for the file to be finalised.
    fn join(self) -> Result<(RecordedFile, u64), NodeError> {
        let panicked = std::io::Error::other("the thread finalising this file panicked");
        self.thread.join().unwrap_or(Err(NodeError::Io { path: self.path, source: panicked }))
    }
}

/// The recording: one [`McapSink`] at a time, rotated by [`RotationPolicy`].
pub struct RotatingSink {
    base: PathBuf,
    options: SinkOptions,
    policy: RotationPolicy,
    current: McapSink,
    opened: Instant,
    topics: Vec<(String, Register, TickSource)>,
    run_stats: Vec<TopicStats>,
    files: Vec<RecordedFile>,
    /// The rosbag2 metadata of every closed file (rotation: the bag's `metadata.yaml`).
    bag_files: Vec<BagMetadata>,
    /// The previous file, while its thread finalises it.
    closing: Option<ClosingFile>,
    /// The current file is full: the next write starts a new one.
    rotation_due: bool,
    timed_flushes: u64,
}

impl RotatingSink {
    /// Creates the first file (`base`, or the bag directory and its `<stem>_0.mcap` with
    /// rotation).
    pub fn create(base: &Path, options: &SinkOptions, policy: RotationPolicy) -> Result<Self, NodeError> {
        policy.clear_bag_dir(base, options.overwrite)?;
        let current = McapSink::create(&policy.file_path(base, 0), options)?;
        Ok(Self {
            base: base.to_path_buf(),
            options: *options,
            policy,
            current,
            opened: Instant::now(),
            topics: Vec::new(),
            run_stats: Vec::new(),
            files: Vec::new(),
            bag_files: Vec::new(),
            closing: None,
            rotation_due: false,
            timed_flushes: 0,
        })
    }

    /// Refuses the first file of a recording at `base` if it exists (unless `overwrite`).
    pub fn prepare(base: &Path, policy: RotationPolicy, overwrite: bool) -> Result<(), NodeError> {
        prepare_output(&policy.file_path(base, 0), overwrite)
    }

    /// The file being written now.
    pub fn path(&self) -> &Path {
        self.current.path()
    }

    /// The index of the file being written now (0 for the first; rotations so far).
    pub fn file_index(&self) -> usize {
        self.bag_files.len()
    }

    /// Registers `topic` carrying `M` (ticks from its `seq`) in this and every later file.
    pub fn add_topic<M: Message>(&mut self, topic: &str) -> Result<TopicHandle, NodeError> {
        self.add_topic_ticked::<M>(topic, TickSource::Seq)
    }

    /// Registers `topic` carrying `M` with ticks from `tick` in this and every later file (see
    /// [`McapSink::add_topic_ticked`]).
    pub fn add_topic_ticked<M: RosMessage>(
        &mut self,
        topic: &str,
        tick: TickSource,
    ) -> Result<TopicHandle, NodeError> {
        let register: Register = McapSink::add_topic_ticked::<M>;
        let handle = register(&mut self.current, topic, tick)?;
        let channel_id = self.current.stats().get(handle.index()).map_or(0, |s| s.channel_id);
        let stats = TopicStats::new(topic, M::ROS_TYPE, channel_id, self.options.seq_stride(topic));
        self.run_stats.push(stats.with_tick_source(tick));
        self.topics.push((topic.to_string(), register, tick));
        Ok(handle)
    }

    /// Writes one sample (see [`McapSink::write`]) and counts it for the whole run.
    pub fn write<M: Message>(
        &mut self,
        handle: TopicHandle,
        msg: &M,
        log_time_ns: u64,
    ) -> Result<(), NodeError> {
        self.write_timed(handle, msg, log_time_ns, None)
    }

    /// Writes one sample with its send time (see [`McapSink::write_timed`]) and counts it for
    /// the whole run.
    pub fn write_timed<M: Message>(
        &mut self,
        handle: TopicHandle,
        msg: &M,
        log_time_ns: u64,
        publish_time_ns: Option<u64>,
    ) -> Result<(), NodeError> {
        self.write_sequenced(handle, msg, msg.seq(), log_time_ns, publish_time_ns)
    }

    /// Writes one sample of any serialisable type with its tick `seq` (see
    /// [`McapSink::write_sequenced`]) and counts it for the whole run.
    pub fn write_sequenced<M: serde::Serialize>(
        &mut self,
        handle: TopicHandle,
        msg: &M,
        seq: u64,
        log_time_ns: u64,
        publish_time_ns: Option<u64>,
    ) -> Result<(), NodeError> {
        self.rotate_if_due()?;
        self.current.write_sequenced(handle, msg, seq, log_time_ns, publish_time_ns)?;
        // `write` succeeded, so the handle indexes a registered topic.
        if let Some(stats) = self.run_stats.get_mut(handle.index()) {
            stats.observe(seq, log_time_ns);
        }
        Ok(())
    }

    /// Starts the next file if a flush found the current one full (by size or time): done by
    /// the first write after the limit, so a run's last file is never an empty one opened after
    /// its final message. Returns whether it rotated.
    pub fn rotate_if_due(&mut self) -> Result<bool, NodeError> {
        if !std::mem::take(&mut self.rotation_due) {
            return Ok(false);
        }
        self.rotate()?;
        Ok(true)
    }

    /// Closes the open chunk when the flush interval is due (see [`McapSink::flush_if_due`]);
    /// if the policy says the file is full, the next write starts a new one
    /// ([`RotatingSink::rotate_if_due`]). Returns whether it flushed.
    /// A rotated-out file's finalising error surfaces here, once its thread is done.
    pub fn flush_if_due(&mut self, now: Instant) -> Result<bool, NodeError> {
        if self.closing.as_ref().is_some_and(|c| c.thread.is_finished()) {
            self.join_closing()?;
        }
        let flushed = self.current.flush_if_due(now)?;
        // An idle recorder does not leave a trail of empty files.
        let has_messages = self.current.stats().iter().any(|s| s.count > 0);
        let by_time =
            has_messages && self.policy.max_duration.is_some_and(|d| now.duration_since(self.opened) >= d);
        let by_size = flushed && self.policy.max_bytes.is_some_and(|max| self.bytes_on_disk() >= max);
        self.rotation_due |= by_time || by_size;
        Ok(flushed)
    }

    /// Closes the open chunk and flushes the file.
    pub fn flush(&mut self) -> Result<(), NodeError> {
        self.current.flush()
    }

    fn bytes_on_disk(&self) -> u64 {
        std::fs::metadata(self.current.path()).map_or(0, |m| m.len())
    }

    /// The per-run metadata record of the file being closed.
    fn rotation_record(&self) -> mcap::records::Metadata {
        let index = self.files.len();
        let name = |p: &Path| p.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let mut metadata = BTreeMap::from([
            ("file_index".to_string(), index.to_string()),
            ("run_first_file".to_string(), name(&self.policy.file_path(&self.base, 0))),
            (
                "previous_file".to_string(),
                if index == 0 { String::new() } else { name(&self.policy.file_path(&self.base, index - 1)) },
            ),
        ]);
        for s in &self.run_stats {
            metadata.insert(format!("{}.run_count", s.topic), s.count.to_string());
            metadata.insert(format!("{}.run_gaps", s.topic), s.gaps.missed().to_string());
        }
        mcap::records::Metadata { name: ROTATION_METADATA_NAME.to_string(), metadata }
    }

    /// Writes the rotation record (with rotation) into the current file.
    fn tag_current(&mut self) -> Result<(), NodeError> {
        if self.policy.enabled() {
            let record = self.rotation_record();
            self.current.write_metadata(&record)?;
        }
        Ok(())
    }

    /// Waits for the previous file's thread, if any, and lists the file as closed.
    fn join_closing(&mut self) -> Result<(), NodeError> {
        if let Some(closing) = self.closing.take() {
            let (file, timed_flushes) = closing.join()?;
            self.timed_flushes += timed_flushes;
            self.files.push(file);
        }
        Ok(())
    }

    /// Opens the next file with every topic re-registered and hands the current one to a
    /// thread that finalises it and then rewrites `metadata.yaml` ([`ClosingFile`]).
    fn rotate(&mut self) -> Result<(), NodeError> {
        // Files are finalised in order, one at a time.
        self.join_closing()?;
        let index = self.files.len() + 1;
        let mut next = McapSink::create(&self.policy.file_path(&self.base, index), &self.options)?;
        for (i, (topic, register, tick)) in self.topics.iter().enumerate() {
            let handle = register(&mut next, topic, *tick)?;
            if handle.index() != i {
                return Err(NodeError::Encode {
                    topic: topic.clone(),
                    detail: "re-registered out of order".into(),
                });
            }
        }
        // Schemas and channels reach the disk at once, as in the first file.
        next.flush()?;
        // A rotated file's subscribers have lost nothing of their own: transport losses are
        // reported once, in the last file and the run summary.
        self.tag_current()?;
        let old = std::mem::replace(&mut self.current, next);
        let messages = old.stats().iter().map(|s| s.count).sum();
        self.bag_files.push(old.bag_metadata());
        let path = old.path().to_path_buf();
        let bag =
            self.policy.enabled().then(|| (RotationPolicy::bag_dir(&self.base), self.bag_files.clone()));
        let thread = std::thread::Builder::new()
            .name("recorder-close".into())
            .spawn(move || {
                let started = Instant::now();
                let summary = old.finish(StopReason::Rotated, &[])?;
                if let Some((dir, files)) = bag {
                    write_bag_metadata(&dir, &files)?;
                }
                tracing::info!(
                    "recording: {} finalised ({} B) in {:.1} ms beside the drain loop",
                    summary.path.display(),
                    summary.bytes,
                    started.elapsed().as_secs_f64() * 1e3
                );
                Ok((
                    RecordedFile { path: summary.path, bytes: summary.bytes, messages },
                    summary.timed_flushes,
                ))
            })
            .map_err(|source| NodeError::Io { path: path.clone(), source })?;
        self.closing = Some(ClosingFile { path, thread });
        self.opened = Instant::now();
        Ok(())
    }

    /// Finalises the last file and returns the summary of the whole run (counts and gaps over
    /// every file; `path` is the first file, `bytes` the total). `transport_missed[i]` is what
    /// topic `i`'s subscriber counted lost.
    pub fn finish(
        mut self,
        stop: StopReason,
        transport_missed: &[u64],
    ) -> Result<RecordingSummary, NodeError> {
        // The previous file's error (if its thread had one) is returned, but only once this
        // last file is finalised too.
        let previous = self.join_closing();
        self.tag_current()?;
        let messages = self.current.stats().iter().map(|s| s.count).sum();
        self.bag_files.push(self.current.bag_metadata());
        if self.policy.enabled() {
            write_bag_metadata(&RotationPolicy::bag_dir(&self.base), &self.bag_files)?;
        }
        let Self { current, mut files, timed_flushes, run_stats, .. } = self;
        let last = current.finish(stop, transport_missed)?;
        previous?;
        let timed_flushes = timed_flushes + last.timed_flushes;
        files.push(RecordedFile { path: last.path.clone(), bytes: last.bytes, messages });
        let topics = run_stats
            .iter()
            .enumerate()
            .map(|(i, t)| t.summary(transport_missed.get(i).copied().unwrap_or(0)))
            .collect();
        Ok(RecordingSummary {
            path: files.first().map_or(last.path, |f| f.path.clone()),
            bytes: files.iter().map(|f| f.bytes).sum(),
            stop,
            timed_flushes,
            topics,
            files,
        })
    }
}
