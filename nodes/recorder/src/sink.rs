//! The MCAP file (DESIGN §6, §8): header profile `ros2`, one `ros2msg` schema per type, `cdr`
//! channels with `offered_qos_profiles`, chunks closed by size and by a flush interval, and a
//! `fracsim_recorder` metadata record with the per-topic counts and gaps at the end.
//! Channels also carry `topic_type_hash` (RIHS01, [`crate::type_hash`]); the end of the file
//! holds the `rosbag2` metadata record ([`crate::rosbag2_metadata`]) that `ros2 bag` reads.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use fracsim_transport::preflight::probe_writable;

use fracsim_msgs::{ros2msg_schema, Message, RosMessage};
use fracsim_scenario::{Compression, Scenario, ScenarioError};
use fracsim_transport::ros2::{Delivery, TopicQos};

use crate::rosbag2_metadata::{
    qos_profiles_yaml, BagMetadata, QosProfile, TopicInformation, TopicMetadata, ROSBAG2_METADATA_NAME,
    SERIALIZED_METADATA_KEY,
};
use crate::summary::{RecordedFile, RecordingSummary, StopReason, TickSource, TopicStats};
use crate::type_hash::type_hash_of;
use crate::NodeError;

use fracsim_recording::cdr::encode_cdr_into;
/// CDR encapsulation header for little-endian plain CDR, before every message payload.
pub use fracsim_recording::CDR_LE_HEADER;
/// MCAP header profile.
pub const PROFILE: &str = "ros2";
/// Schema encoding of every schema.
pub const SCHEMA_ENCODING: &str = "ros2msg";
/// Message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "cdr";
/// Channel metadata key holding the publisher's QoS as rosbag2 writes it (YAML).
pub const QOS_METADATA_KEY: &str = "offered_qos_profiles";
/// Channel metadata key holding the ROS 2 type hash (`RIHS01_…`) as rosbag2 writes it.
pub const TYPE_HASH_METADATA_KEY: &str = "topic_type_hash";
/// Name of the metadata record with the per-topic summary, written at finalisation.
pub const SUMMARY_METADATA_NAME: &str = "fracsim_recorder";
/// Output buffer between the MCAP writer and the file (bytes).
pub const FILE_BUFFER_BYTES: usize = 256 * 1024;
/// zstd level of the chunks: 1, the fastest of the standard levels (the writer's default is 3).
pub const ZSTD_LEVEL: u32 = 1;

/// How the file is written (from the `[recorder]` section).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SinkOptions {
    /// Chunk compression.
    pub compression: Compression,
    /// Uncompressed chunk size at which a chunk is closed (bytes).
    pub chunk_size_bytes: u64,
    /// A non-empty chunk is closed at least this often.
    pub flush_interval: Duration,
    /// Replace an existing file.
    pub overwrite: bool,
    /// Ticks between two SimStatus messages (gap counting on the status topic; 1 = every tick).
    pub status_every_ticks: u64,
    /// Ticks between two `/clock` samples (gap counting on `/clock`; 1 = every tick).
    pub clock_every_ticks: u64,
    /// How the graph offers its state/sensor streams over ROS 2 (the QoS recorded for them;
    /// `[transport.ros2] stream_delivery`).
    pub stream_delivery: Delivery,
    /// The least keep-last depth of the graph's DDS writers (`[transport.ros2] history_depth`):
    /// the depth recorded is the one offered.
    pub history_depth: usize,
}

impl SinkOptions {
    /// The options of a scenario's `[recorder]` section, with the status period from its sim
    /// section and the streams' delivery from its ROS 2 settings.
    pub fn from_scenario(scenario: &Scenario) -> Self {
        let section = &scenario.recorder;
        Self {
            compression: section.compression,
            chunk_size_bytes: section.chunk_size_bytes,
            flush_interval: Duration::from_millis(section.flush_interval_ms),
            overwrite: section.overwrite,
            status_every_ticks: scenario.sim.status_every_ticks(),
            clock_every_ticks: scenario.clock_every_ticks(),
            stream_delivery: scenario.transport.ros2.effective_stream_delivery(),
            history_depth: scenario.transport.ros2.history_depth,
        }
    }

    /// The `seq` stride of `topic`: the status period for the sim status, the `/clock` period
    /// for `/clock`, else 1.
    pub fn seq_stride(&self, topic: &str) -> u64 {
        seq_stride(topic, self.status_every_ticks, self.clock_every_ticks)
    }
}

pub use fracsim_scenario::graph::seq_stride;

/// Index of a topic registered with [`McapSink::add_topic`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TopicHandle(usize);

impl TopicHandle {
    /// Registration order of the topic (0 for the first [`McapSink::add_topic`]).
    pub fn index(self) -> usize {
        self.0
    }
}

/// The channel's `offered_qos_profiles` metadata (rosbag2 ≥ 9: a YAML sequence of one profile)
/// of a topic whose writer offers `qos`.
pub fn offered_qos_yaml(qos: TopicQos) -> String {
    qos_profiles_yaml(&[QosProfile::offered(qos)])
}

/// Refuses an existing `path` unless `overwrite`.
fn refuse_existing(path: &Path, overwrite: bool) -> Result<(), NodeError> {
    if path.exists() && !overwrite {
        return Err(ScenarioError::invalid(
            "recorder",
            "out",
            path.display(),
            "file exists (choose another --out or set recorder.overwrite = true)",
        )
        .into());
    }
    Ok(())
}

/// What [`prepare_output`] and creating the file would refuse, found without creating
/// anything: an existing `path` unless `overwrite`, and a directory that cannot take a new file
/// (its nearest existing ancestor is probed, so a read-only filesystem or a missing permission
/// is named before the run, with the OS's words).
pub fn check_output(path: &Path, overwrite: bool) -> Result<(), NodeError> {
    refuse_existing(path, overwrite)?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let existing = dir
        .ancestors()
        .map(|d| if d.as_os_str().is_empty() { Path::new(".") } else { d })
        .find(|d| d.exists())
        .unwrap_or(Path::new("/"));
    let refuse = |reason: String| ScenarioError::invalid("recorder", "out", path.display(), reason);
    if !existing.is_dir() {
        return Err(refuse(format!("{} is not a directory", existing.display())).into());
    }
    probe_writable(existing)
        .map_err(|e| refuse(format!("directory {} cannot take a new file: {e}", existing.display())))?;
    Ok(())
}

/// Refuses an existing `path` unless `overwrite`; creates its parent directory.
pub fn prepare_output(path: &Path, overwrite: bool) -> Result<(), NodeError> {
    refuse_existing(path, overwrite)?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| NodeError::Io { path: dir.to_path_buf(), source })?;
    }
    Ok(())
}

/// An open MCAP recording.
pub struct McapSink {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    topics: Vec<TopicStats>,
    /// Per topic (same order): its offered QoS and `topic_type_hash` metadata.
    channel_meta: Vec<(QosProfile, String)>,
    buf: Vec<u8>,
    flush_interval: Duration,
    status_every_ticks: u64,
    clock_every_ticks: u64,
    /// The streams' ROS 2 delivery (their recorded QoS).
    stream_delivery: Delivery,
    /// The DDS writers' least history depth (their recorded depth).
    history_depth: usize,
    last_flush: Instant,
    unflushed: bool,
    timed_flushes: u64,
}

impl McapSink {
    /// Creates `path` (and its parent directory) and writes the MCAP header.
    pub fn create(path: &Path, options: &SinkOptions) -> Result<Self, NodeError> {
        prepare_output(path, options.overwrite)?;
        let file = File::create(path).map_err(|source| NodeError::Io { path: path.to_path_buf(), source })?;
        let compression = match options.compression {
            Compression::Zstd => Some(mcap::Compression::Zstd),
            Compression::None => None,
        };
        let writer = mcap::WriteOptions::new()
            .profile(PROFILE)
            .library(concat!("fracsim-recorder/", env!("CARGO_PKG_VERSION")))
            .compression(compression)
            .compression_threads(0)
            .compression_level(ZSTD_LEVEL)
            .chunk_size(Some(options.chunk_size_bytes))
            .create(BufWriter::with_capacity(FILE_BUFFER_BYTES, file))
            .map_err(|source| NodeError::Mcap { path: path.to_path_buf(), source })?;
        Ok(Self {
            path: path.to_path_buf(),
            writer,
            topics: Vec::new(),
            channel_meta: Vec::new(),
            buf: Vec::with_capacity(256),
            flush_interval: options.flush_interval,
            status_every_ticks: options.status_every_ticks,
            clock_every_ticks: options.clock_every_ticks,
            stream_delivery: options.stream_delivery,
            history_depth: options.history_depth,
            last_flush: Instant::now(),
            unflushed: false,
            timed_flushes: 0,
        })
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn mcap_err(&self, source: mcap::McapError) -> NodeError {
        NodeError::Mcap { path: self.path.clone(), source }
    }

    /// Registers `topic` carrying `M`, whose tick is its `seq`: its schema (once per type) and a
    /// channel with `offered_qos_profiles` and `topic_type_hash` metadata.
    pub fn add_topic<M: Message>(&mut self, topic: &str) -> Result<TopicHandle, NodeError> {
        self.add_topic_ticked::<M>(topic, TickSource::Seq)
    }

    /// Registers `topic` carrying `M` (any ROS 2 type, e.g. `rosgraph_msgs/msg/Clock`) whose
    /// tick comes from `tick` (see [`McapSink::add_topic`]); write it with
    /// [`McapSink::write_sequenced`].
    pub fn add_topic_ticked<M: RosMessage>(
        &mut self,
        topic: &str,
        tick: TickSource,
    ) -> Result<TopicHandle, NodeError> {
        let hash = type_hash_of::<M>()
            .map_err(|e| NodeError::Encode { topic: topic.to_string(), detail: format!("type hash: {e}") })?;
        let schema_id = self
            .writer
            .add_schema(M::ROS_TYPE, SCHEMA_ENCODING, ros2msg_schema::<M>().as_bytes())
            .map_err(|e| self.mcap_err(e))?;
        let qos = TopicQos::for_type_with::<M>(self.stream_delivery).offered(self.history_depth);
        let metadata = BTreeMap::from([
            (QOS_METADATA_KEY.to_string(), offered_qos_yaml(qos)),
            (TYPE_HASH_METADATA_KEY.to_string(), hash.clone()),
        ]);
        let channel_id = self
            .writer
            .add_channel(schema_id, topic, MESSAGE_ENCODING, &metadata)
            .map_err(|e| self.mcap_err(e))?;
        let stats = TopicStats::new(
            topic,
            M::ROS_TYPE,
            channel_id,
            seq_stride(topic, self.status_every_ticks, self.clock_every_ticks),
        );
        self.topics.push(stats.with_tick_source(tick));
        self.channel_meta.push((QosProfile::offered(qos), hash));
        Ok(TopicHandle(self.topics.len() - 1))
    }

    /// Writes one sample on `handle`'s channel, received at `log_time_ns` (ns since the UNIX
    /// epoch), which is also its publish time ([`McapSink::write_timed`] with no send time).
    pub fn write<M: Message>(
        &mut self,
        handle: TopicHandle,
        msg: &M,
        log_time_ns: u64,
    ) -> Result<(), NodeError> {
        self.write_timed(handle, msg, log_time_ns, None)
    }

    /// Writes one sample on `handle`'s channel: MCAP log time = `log_time_ns` (when it was
    /// received), publish time = `publish_time_ns` (when it was sent) or, if the transport
    /// did not say, the log time. Both in ns since the UNIX epoch.
    pub fn write_timed<M: Message>(
        &mut self,
        handle: TopicHandle,
        msg: &M,
        log_time_ns: u64,
        publish_time_ns: Option<u64>,
    ) -> Result<(), NodeError> {
        self.write_sequenced(handle, msg, msg.seq(), log_time_ns, publish_time_ns)
    }

    /// Writes one sample of any serialisable type whose tick is `seq` (MCAP sequence, gap
    /// counting), with log and publish times as in [`McapSink::write_timed`].
    pub fn write_sequenced<M: serde::Serialize>(
        &mut self,
        handle: TopicHandle,
        msg: &M,
        seq: u64,
        log_time_ns: u64,
        publish_time_ns: Option<u64>,
    ) -> Result<(), NodeError> {
        let Some(stats) = self.topics.get_mut(handle.0) else {
            return Err(NodeError::Encode {
                topic: format!("#{}", handle.0),
                detail: "unknown topic handle".into(),
            });
        };
        encode_cdr_into(&mut self.buf, msg)
            .map_err(|detail| NodeError::Encode { topic: stats.topic.clone(), detail })?;
        let header = mcap::records::MessageHeader {
            channel_id: stats.channel_id,
            // MCAP sequence numbers are 32 bit; the tick index wraps after 2^32 ticks (~50 days at 1 kHz).
            sequence: seq as u32,
            log_time: log_time_ns,
            publish_time: publish_time_ns.unwrap_or(log_time_ns),
        };
        stats.observe(seq, log_time_ns);
        let result = self.writer.write_to_known_channel(&header, &self.buf);
        result.map_err(|e| self.mcap_err(e))?;
        self.unflushed = true;
        Ok(())
    }

    /// Closes the open chunk and flushes the file if the flush interval has passed since the
    /// last flush and something was written since. Returns whether it flushed.
    pub fn flush_if_due(&mut self, now: Instant) -> Result<bool, NodeError> {
        if !self.unflushed || now.duration_since(self.last_flush) < self.flush_interval {
            return Ok(false);
        }
        self.flush()?;
        self.timed_flushes += 1;
        Ok(true)
    }

    /// Closes the open chunk and flushes the file: everything written so far survives a crash.
    pub fn flush(&mut self) -> Result<(), NodeError> {
        self.writer.flush().map_err(|e| self.mcap_err(e))?;
        self.last_flush = Instant::now();
        self.unflushed = false;
        Ok(())
    }

    /// Writes a metadata record (e.g. the rotation record) into the file.
    pub fn write_metadata(&mut self, record: &mcap::records::Metadata) -> Result<(), NodeError> {
        let result = self.writer.write_metadata(record);
        result.map_err(|e| self.mcap_err(e))
    }

    /// Statistics of every topic so far, in channel order.
    pub fn stats(&self) -> &[TopicStats] {
        &self.topics
    }

    /// rosbag2's metadata of the file so far: topics in channel order with their counts, start
    /// and duration from the log times.
    pub fn bag_metadata(&self) -> BagMetadata {
        let written = || self.topics.iter().filter(|t| t.count > 0);
        let start = written().map(|t| t.first_log_ns).min().unwrap_or(0);
        let end = written().map(|t| t.last_log_ns).max().unwrap_or(start);
        let topics = self
            .topics
            .iter()
            .zip(&self.channel_meta)
            .map(|(t, (qos, hash))| TopicInformation {
                topic_metadata: TopicMetadata {
                    name: t.topic.clone(),
                    type_name: t.ros_type.clone(),
                    serialization_format: MESSAGE_ENCODING.to_string(),
                    offered_qos_profiles: vec![*qos],
                    type_description_hash: hash.clone(),
                },
                message_count: t.count,
            })
            .collect();
        BagMetadata::of_file(&self.path, start, end, topics)
    }

    /// Writes the `rosbag2` and summary metadata records and the MCAP summary and footer, and
    /// closes the file.
    /// `transport_missed[i]` is what topic `i`'s subscriber counted lost.
    pub fn finish(
        mut self,
        stop: StopReason,
        transport_missed: &[u64],
    ) -> Result<RecordingSummary, NodeError> {
        let topics: Vec<_> = self
            .topics
            .iter()
            .enumerate()
            .map(|(i, t)| t.summary(transport_missed.get(i).copied().unwrap_or(0)))
            .collect();
        let mut metadata = BTreeMap::from([("stop_reason".to_string(), stop.name().to_string())]);
        for t in &topics {
            let seq = |s: Option<u64>| s.map_or_else(String::new, |s| s.to_string());
            metadata.insert(format!("{}.count", t.topic), t.count.to_string());
            metadata.insert(format!("{}.first_seq", t.topic), seq(t.first_seq));
            metadata.insert(format!("{}.last_seq", t.topic), seq(t.last_seq));
            metadata.insert(format!("{}.gaps", t.topic), t.gaps.to_string());
            metadata.insert(format!("{}.tick_source", t.topic), t.tick_source.to_string());
        }
        let bag = mcap::records::Metadata {
            name: ROSBAG2_METADATA_NAME.to_string(),
            metadata: BTreeMap::from([(SERIALIZED_METADATA_KEY.to_string(), self.bag_metadata().to_yaml())]),
        };
        let result = self.writer.write_metadata(&bag);
        result.map_err(|e| self.mcap_err(e))?;
        let record = mcap::records::Metadata { name: SUMMARY_METADATA_NAME.to_string(), metadata };
        let result = self.writer.write_metadata(&record);
        result.map_err(|e| self.mcap_err(e))?;
        let result = self.writer.finish();
        result.map_err(|e| self.mcap_err(e))?;
        let mut out = self.writer.into_inner();
        std::io::Write::flush(&mut out)
            .map_err(|source| NodeError::Io { path: self.path.clone(), source })?;
        let file = out
            .into_inner()
            .map_err(|e| NodeError::Io { path: self.path.clone(), source: e.into_error() })?;
        file.sync_all().map_err(|source| NodeError::Io { path: self.path.clone(), source })?;
        let bytes =
            file.metadata().map_err(|source| NodeError::Io { path: self.path.clone(), source })?.len();
        let messages = topics.iter().map(|t| t.count).sum();
        let files = vec![RecordedFile { path: self.path.clone(), bytes, messages }];
        Ok(RecordingSummary {
            path: self.path,
            bytes,
            stop,
            timed_flushes: self.timed_flushes,
            topics,
            files,
        })
    }
}

#[cfg(test)]
#[path = "sink_tests.rs"]
mod tests;
