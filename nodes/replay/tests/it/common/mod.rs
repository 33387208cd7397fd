//! Writing small MCAP files with the mcap crate, as the recorder lays them out (ros2 profile,
//! ros2msg schemas, cdr channels, payload = CDR header ++ little-endian CDR).
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU32, Ordering};

use byteorder::LittleEndian;
use fracsim_msgs::{ros2msg_schema, RosMessage};
use serde::Serialize;

pub use fracsim_replay::recording::CDR_LE_HEADER;

static FILES: AtomicU32 = AtomicU32::new(0);

/// A fresh path in the temp directory.
pub fn temp_path(tag: &str, ext: &str) -> PathBuf {
    let n = FILES.fetch_add(1, Ordering::Relaxed);
    std::env::temp_dir().join(format!("fracsim-replay-{}-{tag}-{n}.{ext}", std::process::id()))
}

/// The payload of `msg` as the recorder writes it.
pub fn payload<M: Serialize>(msg: &M) -> Vec<u8> {
    let mut data = CDR_LE_HEADER.to_vec();
    data.extend(cdr_encoding::to_vec::<M, LittleEndian>(msg).unwrap());
    data
}

/// A channel to write: topic, schema name, schema text, message encoding.
pub struct ChannelSpec {
    pub topic: String,
    pub schema_name: String,
    pub schema_text: String,
    pub encoding: String,
}

impl ChannelSpec {
    /// A `cdr` channel of `M` on `topic` with `M`'s ros2msg schema.
    pub fn of<M: RosMessage>(topic: &str) -> Self {
        Self {
            topic: topic.to_string(),
            schema_name: M::ROS_TYPE.to_string(),
            schema_text: ros2msg_schema::<M>(),
            encoding: "cdr".to_string(),
        }
    }

    /// A channel with any schema name and encoding.
    pub fn raw(topic: &str, schema_name: &str, encoding: &str) -> Self {
        Self {
            topic: topic.to_string(),
            schema_name: schema_name.to_string(),
            schema_text: String::new(),
            encoding: encoding.to_string(),
        }
    }
}

/// Writes `messages` (channel index into `channels`, log time ns, payload) to a new MCAP file.
pub fn write_mcap(tag: &str, channels: &[ChannelSpec], messages: &[(usize, u64, Vec<u8>)]) -> PathBuf {
    let path = temp_path(tag, "mcap");
    let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    let mut w = mcap::WriteOptions::new().profile("ros2").create(file).unwrap();
    let ids: Vec<u16> = channels
        .iter()
        .map(|c| {
            let schema = w.add_schema(&c.schema_name, "ros2msg", c.schema_text.as_bytes()).unwrap();
            w.add_channel(schema, &c.topic, &c.encoding, &BTreeMap::new()).unwrap()
        })
        .collect();
    for (i, (channel, log_ns, data)) in messages.iter().enumerate() {
        let header = mcap::records::MessageHeader {
            channel_id: ids[*channel],
            sequence: i as u32,
            log_time: *log_ns,
            publish_time: *log_ns,
        };
        w.write_to_known_channel(&header, data).unwrap();
    }
    w.finish().unwrap();
    path
}
