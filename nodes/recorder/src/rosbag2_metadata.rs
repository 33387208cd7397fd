//! rosbag2's bag metadata, version 9 (Jazzy and newer), as typed structs written through a YAML
//! serializer: the `rosbag2` metadata record of each MCAP file (key `serialized_metadata`,
//! which rosbag2_storage_mcap writes when it closes a file and reads back to rebuild the bag for
//! `ros2 bag info` / `ros2 bag play`), and a rotated bag's `metadata.yaml` (the same document
//! under `rosbag2_bagfile_information`, listing every file).
//!
//! The layout is rosbag2_storage's `BagMetadata` encoding at version 9: version,
//! storage_identifier, duration {nanoseconds}, starting_time {nanoseconds_since_epoch},
//! message_count, topics_with_message_count [{topic_metadata {name, type, serialization_format,
//! offered_qos_profiles, type_description_hash}, message_count}], compression_format,
//! compression_mode, relative_file_paths, files [{path, starting_time, duration,
//! message_count}], custom_data, ros_distro. From version 9 on, `offered_qos_profiles` is a
//! YAML sequence of QoS mappings with string enums (rosbag2's YAML decoder reads it as
//! `std::vector<rclcpp::QoS>`; versions 4–8 held one YAML string there). Each channel's
//! `offered_qos_profiles` metadata stays that sequence as YAML text, as rosbag2 writes it.
//! Times are the messages' log (receive) times, as rosbag2 computes them.

use std::collections::BTreeMap;
use std::path::Path;

use fracsim_transport::ros2::{Delivery, TopicQos};
use serde::{Deserialize, Serialize};

/// Name of the metadata record rosbag2_storage_mcap reads.
pub const ROSBAG2_METADATA_NAME: &str = "rosbag2";
/// Key of the YAML `BagMetadata` in that record.
pub const SERIALIZED_METADATA_KEY: &str = "serialized_metadata";
/// rosbag2 metadata version written (9: QoS profiles as a sequence with string enums, Jazzy).
pub const BAG_METADATA_VERSION: u32 = 9;
/// rosbag2 storage plugin id of MCAP files.
pub const STORAGE_IDENTIFIER: &str = "mcap";
/// The ROS 2 distribution whose bag format (metadata version 9) we write.
pub const ROS_DISTRO: &str = "jazzy";
/// File name of a bag directory's metadata.
pub const BAG_METADATA_FILE: &str = "metadata.yaml";
/// Top-level key of `metadata.yaml`.
pub const BAG_INFORMATION_KEY: &str = "rosbag2_bagfile_information";
/// Key of [`BagInformation::custom_data`] naming the program that wrote the bag.
pub const RECORDED_BY_KEY: &str = "recorded_by";

/// A QoS duration as rosbag2 stores it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QosTime {
    /// Seconds.
    pub sec: u64,
    /// Nanoseconds.
    pub nsec: u64,
}

impl QosTime {
    /// ROS 2's "infinite" duration (no deadline, lifespan or lease): i64::MAX ns split.
    pub const INFINITE: Self = Self { sec: 9_223_372_036, nsec: 854_775_807 };
}

/// QoS history kind (rosbag2 ≥ 9 writes the rmw names in snake case).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum History {
    /// The middleware's default.
    SystemDefault,
    /// Keep the last `depth` samples.
    KeepLast,
    /// Keep every sample.
    KeepAll,
    /// Not known.
    Unknown,
}

/// QoS reliability.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reliability {
    /// The middleware's default.
    SystemDefault,
    /// Lost samples are resent.
    Reliable,
    /// Lost samples stay lost.
    BestEffort,
    /// Not known.
    Unknown,
    /// Whatever the matched endpoints offer.
    BestAvailable,
}

/// QoS durability.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Durability {
    /// The middleware's default.
    SystemDefault,
    /// Late joiners get the history.
    TransientLocal,
    /// Late joiners get only new samples.
    Volatile,
    /// Not known.
    Unknown,
    /// Whatever the matched endpoints offer.
    BestAvailable,
}

/// QoS liveliness.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Liveliness {
    /// The middleware's default.
    SystemDefault,
    /// Asserted by the middleware.
    Automatic,
    /// Asserted by each publish.
    ManualByTopic,
    /// Not known.
    Unknown,
    /// Whatever the matched endpoints offer.
    BestAvailable,
}

/// One offered QoS profile, as rosbag2 (version ≥ 9) stores it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QosProfile {
    /// History kind.
    pub history: History,
    /// Keep-last depth.
    pub depth: u64,
    /// Reliability.
    pub reliability: Reliability,
    /// Durability.
    pub durability: Durability,
    /// Deadline.
    pub deadline: QosTime,
    /// Lifespan.
    pub lifespan: QosTime,
    /// Liveliness.
    pub liveliness: Liveliness,
    /// Liveliness lease duration.
    pub liveliness_lease_duration: QosTime,
    /// Whether the topic name skips the `rt/` prefix.
    pub avoid_ros_namespace_conventions: bool,
}

impl QosProfile {
    /// What our DDS writers offer for `qos`: keep-last `qos.depth`, its reliability, volatile,
    /// automatic liveliness, no deadline, lifespan or lease (see `fracsim_transport::ros2`).
    pub fn offered(qos: TopicQos) -> Self {
        Self {
            history: History::KeepLast,
            depth: qos.depth.max(1) as u64,
            reliability: match qos.delivery {
                Delivery::BestEffort => Reliability::BestEffort,
                Delivery::Reliable => Reliability::Reliable,
            },
            durability: Durability::Volatile,
            deadline: QosTime::INFINITE,
            lifespan: QosTime::INFINITE,
            liveliness: Liveliness::Automatic,
            liveliness_lease_duration: QosTime::INFINITE,
            avoid_ros_namespace_conventions: false,
        }
    }
}

/// The YAML text of `profiles` (a sequence), as a channel's `offered_qos_profiles` metadata.
pub fn qos_profiles_yaml(profiles: &[QosProfile]) -> String {
    yaml(&profiles)
}

/// The profiles of a channel's `offered_qos_profiles` text, if it is the version ≥ 9 form.
pub fn parse_qos_profiles(text: &str) -> Result<Vec<QosProfile>, String> {
    yaml_serde::from_str(text).map_err(|e| e.to_string())
}

/// A YAML document of `value`. Our structs of strings, integers, booleans, sequences and
/// string-keyed maps always serialize; the empty string is the unreachable fallback.
fn yaml<T: Serialize>(value: &T) -> String {
    yaml_serde::to_string(value).unwrap_or_default()
}

/// `{nanoseconds: …}`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Nanoseconds {
    /// Nanoseconds.
    pub nanoseconds: u64,
}

/// `{nanoseconds_since_epoch: …}`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SinceEpoch {
    /// Nanoseconds since the UNIX epoch.
    pub nanoseconds_since_epoch: u64,
}

/// One topic of the bag.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TopicMetadata {
    /// ROS 2 topic name.
    pub name: String,
    /// ROS 2 type name, `pkg/msg/Name`.
    #[serde(rename = "type")]
    pub type_name: String,
    /// Serialization format (`cdr`).
    pub serialization_format: String,
    /// The QoS profiles its publishers offered.
    pub offered_qos_profiles: Vec<QosProfile>,
    /// RIHS01 type hash (also the channel's `topic_type_hash`).
    pub type_description_hash: String,
}

/// A topic with its message count.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TopicInformation {
    /// The topic.
    pub topic_metadata: TopicMetadata,
    /// Messages recorded on it.
    pub message_count: u64,
}

/// One file of the bag.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileInformation {
    /// Its name, relative to the bag directory.
    pub path: String,
    /// Its earliest log time.
    pub starting_time: SinceEpoch,
    /// Its latest minus earliest log time.
    pub duration: Nanoseconds,
    /// Messages in it.
    pub message_count: u64,
}

/// rosbag2's `BagMetadata` at version 9.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BagInformation {
    /// [`BAG_METADATA_VERSION`].
    pub version: u32,
    /// [`STORAGE_IDENTIFIER`].
    pub storage_identifier: String,
    /// Latest minus earliest log time of the bag.
    pub duration: Nanoseconds,
    /// Earliest log time of the bag (0 for an empty bag).
    pub starting_time: SinceEpoch,
    /// Messages of all topics.
    pub message_count: u64,
    /// Topics in channel order.
    pub topics_with_message_count: Vec<TopicInformation>,
    /// File compression (none: the chunks are compressed inside MCAP).
    pub compression_format: String,
    /// File compression mode (none).
    pub compression_mode: String,
    /// The files, in order.
    pub relative_file_paths: Vec<String>,
    /// The files with their times and counts.
    pub files: Vec<FileInformation>,
    /// Free key/value pairs ([`RECORDED_BY_KEY`]).
    pub custom_data: BTreeMap<String, String>,
    /// [`ROS_DISTRO`].
    pub ros_distro: String,
}

/// A bag directory's `metadata.yaml`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetadataFile {
    /// The bag.
    pub rosbag2_bagfile_information: BagInformation,
}

/// The bag metadata of one MCAP file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagMetadata {
    /// The file's name as rosbag2 lists it (relative to the bag directory).
    pub relative_file_path: String,
    /// Earliest log time (ns since the UNIX epoch); 0 for an empty file.
    pub starting_time_ns: u64,
    /// Latest minus earliest log time (ns).
    pub duration_ns: u64,
    /// Topics in channel order, with the file's message counts.
    pub topics: Vec<TopicInformation>,
}

impl BagMetadata {
    /// The metadata of the file at `path` (listed by its file name) whose messages were logged
    /// from `start_ns` to `end_ns`.
    pub fn of_file(path: &Path, start_ns: u64, end_ns: u64, topics: Vec<TopicInformation>) -> Self {
        let relative_file_path =
            path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
        Self {
            relative_file_path,
            starting_time_ns: start_ns,
            duration_ns: end_ns.saturating_sub(start_ns),
            topics,
        }
    }

    /// Total messages of all topics.
    pub fn message_count(&self) -> u64 {
        self.topics.iter().map(|t| t.message_count).sum()
    }

    /// The file's own bag: this file alone (what `ros2 bag info FILE.mcap` shows).
    pub fn information(&self) -> BagInformation {
        bag_of(std::slice::from_ref(self))
    }

    /// The YAML text stored under [`SERIALIZED_METADATA_KEY`].
    pub fn to_yaml(&self) -> String {
        yaml(&self.information())
    }
}

/// The bag made of `files` (in order, each with the same topics in the same order, as a
/// rotated recording's are): counts summed per topic, from the first start to the last end.
pub fn bag_of(files: &[BagMetadata]) -> BagInformation {
    let written = || files.iter().filter(|f| f.message_count() > 0);
    let start = written().map(|f| f.starting_time_ns).min().unwrap_or(0);
    let end = written().map(|f| f.starting_time_ns + f.duration_ns).max().unwrap_or(start);
    let mut topics: Vec<TopicInformation> = Vec::new();
    for t in files.iter().flat_map(|f| &f.topics) {
        match topics.iter_mut().find(|i| i.topic_metadata.name == t.topic_metadata.name) {
            Some(i) => i.message_count += t.message_count,
            None => topics.push(t.clone()),
        }
    }
    BagInformation {
        version: BAG_METADATA_VERSION,
        storage_identifier: STORAGE_IDENTIFIER.to_string(),
        duration: Nanoseconds { nanoseconds: end - start },
        starting_time: SinceEpoch { nanoseconds_since_epoch: start },
        message_count: files.iter().map(BagMetadata::message_count).sum(),
        topics_with_message_count: topics,
        compression_format: String::new(),
        compression_mode: String::new(),
        relative_file_paths: files.iter().map(|f| f.relative_file_path.clone()).collect(),
        files: files
            .iter()
            .map(|f| FileInformation {
                path: f.relative_file_path.clone(),
                starting_time: SinceEpoch { nanoseconds_since_epoch: f.starting_time_ns },
                duration: Nanoseconds { nanoseconds: f.duration_ns },
                message_count: f.message_count(),
            })
            .collect(),
        custom_data: BTreeMap::from([(
            RECORDED_BY_KEY.to_string(),
            format!("fracsim-recorder {}", env!("CARGO_PKG_VERSION")),
        )]),
        ros_distro: ROS_DISTRO.to_string(),
    }
}

/// The `metadata.yaml` text of the bag made of `files`.
pub fn metadata_file_yaml(files: &[BagMetadata]) -> String {
    yaml(&MetadataFile { rosbag2_bagfile_information: bag_of(files) })
}

/// Writes `dir`'s `metadata.yaml` for the bag made of `files`, through a temporary file and a
/// rename (a reader never sees half of it). Returns the path written.
pub fn write_metadata_file(dir: &Path, files: &[BagMetadata]) -> std::io::Result<std::path::PathBuf> {
    let (tmp, path) = (dir.join(".metadata.yaml.tmp"), dir.join(BAG_METADATA_FILE));
    std::fs::write(&tmp, metadata_file_yaml(files))?;
    std::fs::rename(&tmp, &path)?;
    Ok(path)
}

#[cfg(test)]
#[path = "rosbag2_metadata_tests.rs"]
mod tests;
