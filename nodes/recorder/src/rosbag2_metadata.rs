//! The `rosbag2` metadata record: rosbag2's `BagMetadata` as YAML under the key
//! `serialized_metadata`, which rosbag2_storage_mcap writes when a bag is closed
//! (`MCAPStorage::update_metadata`) and reads back (`read_metadata`) to rebuild the bag's
//! metadata for `ros2 bag info` / `ros2 bag play`.
//!
//! The layout is rosbag2_storage's `YAML::convert<BagMetadata>::encode` at metadata version 9
//! (string QoS enums): version, storage_identifier, duration {nanoseconds}, starting_time
//! {nanoseconds_since_epoch}, message_count, topics_with_message_count [{topic_metadata {name,
//! type, serialization_format, offered_qos_profiles, type_description_hash}, message_count}],
//! compression_format, compression_mode, relative_file_paths, files [{path, starting_time,
//! duration, message_count}], custom_data, ros_distro. Times are the messages' log (receive)
//! times, as rosbag2 computes them.

use std::fmt::Write as _;

/// Name of the metadata record rosbag2_storage_mcap reads.
pub const ROSBAG2_METADATA_NAME: &str = "rosbag2";
/// Key of the YAML `BagMetadata` in that record.
pub const SERIALIZED_METADATA_KEY: &str = "serialized_metadata";
/// rosbag2 metadata version written (9: QoS enums as strings, Jazzy).
pub const BAG_METADATA_VERSION: u32 = 9;
/// rosbag2 storage plugin id of MCAP files.
pub const STORAGE_IDENTIFIER: &str = "mcap";
/// The ROS 2 distribution whose bag format (metadata version 9, string QoS enums) we write.
pub const ROS_DISTRO: &str = "jazzy";

/// One topic of the bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagTopic {
    /// ROS 2 topic name.
    pub name: String,
    /// ROS 2 type name, `pkg/msg/Name`.
    pub type_name: String,
    /// Serialization format (`cdr`).
    pub serialization_format: String,
    /// The `offered_qos_profiles` YAML text (also the channel's metadata).
    pub offered_qos_profiles: String,
    /// RIHS01 type hash (also the channel's `topic_type_hash`).
    pub type_description_hash: String,
    /// Messages recorded on the topic.
    pub message_count: u64,
}

/// The bag metadata of one MCAP file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagMetadata {
    /// The file's name as rosbag2 lists it (relative to the bag directory).
    pub relative_file_path: String,
    /// Earliest log time (ns since the UNIX epoch); 0 for an empty bag.
    pub starting_time_ns: u64,
    /// Latest minus earliest log time (ns).
    pub duration_ns: u64,
    /// Topics in channel order.
    pub topics: Vec<BagTopic>,
}

impl BagMetadata {
    /// The metadata of the file at `path` (listed by its file name) whose messages were logged
    /// from `start_ns` to `end_ns`.
    pub fn of_file(path: &std::path::Path, start_ns: u64, end_ns: u64, topics: Vec<BagTopic>) -> Self {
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

    /// The YAML text stored under [`SERIALIZED_METADATA_KEY`]. Strings are double-quoted
    /// (with `\\`, `\"`, `\n`, `\t` escapes), so any YAML parser reads back the same text.
    pub fn to_yaml(&self) -> String {
        let mut y = String::new();
        let _ = writeln!(y, "version: {BAG_METADATA_VERSION}");
        let _ = writeln!(y, "storage_identifier: {}", quoted(STORAGE_IDENTIFIER));
        let _ = writeln!(y, "duration:\n  nanoseconds: {}", self.duration_ns);
        let _ = writeln!(y, "starting_time:\n  nanoseconds_since_epoch: {}", self.starting_time_ns);
        let _ = writeln!(y, "message_count: {}", self.message_count());
        if self.topics.is_empty() {
            y.push_str("topics_with_message_count: []\n");
        } else {
            y.push_str("topics_with_message_count:\n");
        }
        for t in &self.topics {
            y.push_str("  - topic_metadata:\n");
            let _ = writeln!(y, "      name: {}", quoted(&t.name));
            let _ = writeln!(y, "      type: {}", quoted(&t.type_name));
            let _ = writeln!(y, "      serialization_format: {}", quoted(&t.serialization_format));
            let _ = writeln!(y, "      offered_qos_profiles: {}", quoted(&t.offered_qos_profiles));
            let _ = writeln!(y, "      type_description_hash: {}", quoted(&t.type_description_hash));
            let _ = writeln!(y, "    message_count: {}", t.message_count);
        }
        y.push_str("compression_format: \"\"\ncompression_mode: \"\"\n");
        let path = quoted(&self.relative_file_path);
        let _ = writeln!(y, "relative_file_paths:\n  - {path}");
        let _ = writeln!(
            y,
            "files:\n  - path: {path}\n    starting_time:\n      nanoseconds_since_epoch: {}\n    \
             duration:\n      nanoseconds: {}\n    message_count: {}",
            self.starting_time_ns,
            self.duration_ns,
            self.message_count()
        );
        y.push_str("custom_data: {}\n");
        let _ = writeln!(y, "ros_distro: {}", quoted(ROS_DISTRO));
        y
    }
}

/// `s` as a YAML double-quoted scalar.
pub fn quoted(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn topic(name: &str, count: u64) -> BagTopic {
        BagTopic {
            name: name.into(),
            type_name: "fracsim_msgs/msg/MsdState".into(),
            serialization_format: "cdr".into(),
            offered_qos_profiles: "- history: keep_last\n  depth: 5\n".into(),
            type_description_hash: "RIHS01_00".into(),
            message_count: count,
        }
    }

    #[test]
    fn yaml_has_rosbag2_v9_layout() {
        let m = BagMetadata {
            relative_file_path: "run.mcap".into(),
            starting_time_ns: 1_700_000_000_123_456_789,
            duration_ns: 2_500_000_000,
            topics: vec![topic("/a", 3), topic("/b", 4)],
        };
        let y = m.to_yaml();
        assert!(y.starts_with("version: 9\nstorage_identifier: \"mcap\"\n"), "{y}");
        assert!(y.contains("duration:\n  nanoseconds: 2500000000\n"), "{y}");
        assert!(y.contains("starting_time:\n  nanoseconds_since_epoch: 1700000000123456789\n"), "{y}");
        // 3 + 4 messages in all, also in the file entry.
        assert!(y.contains("\nmessage_count: 7\n"), "{y}");
        assert!(y.contains("    message_count: 7\ncustom_data: {}\n"), "{y}");
        assert!(y.contains("      name: \"/b\"\n"), "{y}");
        // The QoS text keeps its newlines as escapes on one line.
        assert!(y.contains("offered_qos_profiles: \"- history: keep_last\\n  depth: 5\\n\"\n"), "{y}");
        assert!(
            y.contains("relative_file_paths:\n  - \"run.mcap\"\nfiles:\n  - path: \"run.mcap\"\n"),
            "{y}"
        );
        assert!(y.ends_with("ros_distro: \"jazzy\"\n"), "{y}");
    }

    #[test]
    fn quoting_escapes_what_yaml_needs() {
        assert_eq!(quoted("a\"b\\c\n\u{1}"), "\"a\\\"b\\\\c\\n\\u0001\"");
        let empty = BagMetadata {
            relative_file_path: "x".into(),
            starting_time_ns: 0,
            duration_ns: 0,
            topics: vec![],
        };
        assert!(empty.to_yaml().contains("message_count: 0\ntopics_with_message_count: []\n"));
    }
}
