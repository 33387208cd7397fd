//! A recording read front to back with the mcap crate's sans-io [`LinearReader`], pulling the
//! file in [`READ_BYTES`] reads: memory is one record or one chunk (a chunk is decompressed and
//! its CRC checked before any of its records is given out, so a damaged chunk gives none), never
//! the whole file. The first cut-off or damaged record ends the stream with the reason
//! ([`StreamEnd::Unfinished`]); what came before it stays read. A record longer than
//! [`MAX_RECORD_BYTES`] is damage too, so a crafted length cannot make the reader allocate it.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

/// Bytes asked of the file per read.
pub const READ_BYTES: usize = 256 * 1024;
/// Longest record (or decompressed chunk) accepted (bytes): far beyond any fracsim record.
pub const MAX_RECORD_BYTES: usize = 256 * 1024 * 1024;

/// Why a recording cannot be read at all; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum StreamError {
    /// The file cannot be opened or read (missing, unreadable, an I/O error part-way).
    #[error("{path}: cannot read recording: {source}")]
    Read {
        /// The recording.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file does not start with the MCAP magic bytes.
    #[error("{path}: not an MCAP file: it does not start with the MCAP magic bytes")]
    NotMcap {
        /// The recording.
        path: PathBuf,
    },
}

/// A channel of the recording, as its channel record defines it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    /// MCAP channel id.
    pub id: u16,
    /// Topic name.
    pub topic: String,
    /// Schema name (`pkg/msg/Type`); empty when the channel has no schema.
    pub schema_name: String,
    /// Message encoding (`cdr` for ROS 2 recordings).
    pub message_encoding: String,
}

/// One message record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct McapMessage {
    /// Its channel (see [`McapStream::channel`]).
    pub channel_id: u16,
    /// The record's sequence field.
    pub sequence: u32,
    /// Receive time (ns since the UNIX epoch).
    pub log_time_ns: u64,
    /// Publish time (ns since the UNIX epoch).
    pub publish_time_ns: u64,
    /// The payload (CDR encapsulation header included).
    pub data: Vec<u8>,
}

/// What the data section holds, in file order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum McapItem {
    /// The header record.
    Header {
        /// Its profile (`ros2`).
        profile: String,
    },
    /// A channel seen for the first time.
    Channel(ChannelInfo),
    /// A message.
    Message(McapMessage),
    /// A metadata record.
    Metadata {
        /// Its name.
        name: String,
        /// Its key-value pairs.
        metadata: BTreeMap<String, String>,
    },
}

/// How the stream ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StreamEnd {
    /// Read to the footer and the closing magic: the writer finished the file.
    Finalised,
    /// Cut off or damaged: why reading stopped (everything before it was given out).
    Unfinished(String),
}

/// A recording read front to back, one item at a time.
pub struct McapStream {
    path: PathBuf,
    size_bytes: u64,
    file: BufReader<File>,
    reader: LinearReader,
    schemas: BTreeMap<u16, String>,
    channels: BTreeMap<u16, ChannelInfo>,
    past_data_end: bool,
    saw_footer: bool,
    end: Option<StreamEnd>,
}

impl McapStream {
    /// Opens `path` and checks its magic bytes.
    pub fn open(path: &Path) -> Result<Self, StreamError> {
        let read_err = |source| StreamError::Read { path: path.to_path_buf(), source };
        let mut file = File::open(path).map_err(read_err)?;
        let size_bytes = file.metadata().map_err(read_err)?.len();
        let mut magic = [0u8; 8];
        let mut got = 0;
        while got < magic.len() {
            match file.read(&mut magic[got..]).map_err(read_err)? {
                0 => break,
                n => got += n,
            }
        }
        if magic[..got] != mcap::MAGIC[..] {
            return Err(StreamError::NotMcap { path: path.to_path_buf() });
        }
        let options = LinearReaderOptions::default()
            .with_skip_start_magic(true)
            .with_prevalidate_chunk_crcs(true)
            .with_record_length_limit(MAX_RECORD_BYTES);
        Ok(Self {
            path: path.to_path_buf(),
            size_bytes,
            file: BufReader::with_capacity(READ_BYTES, file),
            reader: LinearReader::new_with_options(options),
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            past_data_end: false,
            saw_footer: false,
            end: None,
        })
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The file's size when it was opened (bytes).
    pub fn size_bytes(&self) -> u64 {
        self.size_bytes
    }

    /// A channel seen so far.
    pub fn channel(&self, id: u16) -> Option<&ChannelInfo> {
        self.channels.get(&id)
    }

    /// How the stream ended, once [`McapStream::next_item`] has returned `None`.
    pub fn end(&self) -> Option<&StreamEnd> {
        self.end.as_ref()
    }

    /// The next message, skipping the other items.
    pub fn next_message(&mut self) -> Result<Option<McapMessage>, StreamError> {
        while let Some(item) = self.next_item()? {
            if let McapItem::Message(m) = item {
                return Ok(Some(m));
            }
        }
        Ok(None)
    }

    /// The next item of the data section; `None` at its end (then [`McapStream::end`] says
    /// how it ended). Damage in the file ends the stream; only an I/O error is an error.
    pub fn next_item(&mut self) -> Result<Option<McapItem>, StreamError> {
        while self.end.is_none() {
            let event = match self.reader.next_event() {
                None => {
                    self.end = Some(if self.saw_footer {
                        StreamEnd::Finalised
                    } else {
                        StreamEnd::Unfinished("the file ends without a footer".into())
                    });
                    break;
                }
                Some(Err(e)) => {
                    self.end = Some(StreamEnd::Unfinished(e.to_string()));
                    break;
                }
                Some(Ok(event)) => event,
            };
            let (opcode, data) = match event {
                LinearReadEvent::ReadRequest(need) => {
                    let buf = self.reader.insert(need.clamp(1, READ_BYTES));
                    let n = self
                        .file
                        .read(buf)
                        .map_err(|source| StreamError::Read { path: self.path.clone(), source })?;
                    self.reader.notify_read(n);
                    continue;
                }
                LinearReadEvent::Record { opcode, data } => (opcode, data),
            };
            let record = match mcap::parse_record(opcode, data) {
                Ok(record) => record,
                Err(e) => {
                    self.end = Some(StreamEnd::Unfinished(format!("record with opcode {opcode:#04x}: {e}")));
                    break;
                }
            };
            // The summary section repeats schemas and channels: only its footer matters.
            if self.past_data_end {
                self.saw_footer |= matches!(record, Record::Footer(_));
                continue;
            }
            let item = match record {
                Record::Header(h) => McapItem::Header { profile: h.profile },
                Record::Schema { header, .. } => {
                    self.schemas.insert(header.id, header.name);
                    continue;
                }
                Record::Channel(c) => match self.add_channel(c) {
                    Ok(Some(info)) => McapItem::Channel(info),
                    Ok(None) => continue,
                    Err(why) => {
                        self.end = Some(StreamEnd::Unfinished(why));
                        break;
                    }
                },
                Record::Message { header, data } => {
                    if !self.channels.contains_key(&header.channel_id) {
                        self.end = Some(StreamEnd::Unfinished(format!(
                            "message {} on channel {}, which no channel record before it defines",
                            header.sequence, header.channel_id
                        )));
                        break;
                    }
                    McapItem::Message(McapMessage {
                        channel_id: header.channel_id,
                        sequence: header.sequence,
                        log_time_ns: header.log_time,
                        publish_time_ns: header.publish_time,
                        data: data.into_owned(),
                    })
                }
                Record::Metadata(m) => McapItem::Metadata { name: m.name, metadata: m.metadata },
                Record::DataEnd(_) => {
                    self.past_data_end = true;
                    continue;
                }
                Record::Footer(_) => {
                    // A footer without a data end record before it (allowed by the format).
                    self.past_data_end = true;
                    self.saw_footer = true;
                    continue;
                }
                _ => continue,
            };
            return Ok(Some(item));
        }
        Ok(None)
    }

    /// Registers a channel record: `Some` the first time, `None` for an identical repeat, an
    /// error for an id redefined as another channel.
    fn add_channel(&mut self, c: mcap::records::Channel) -> Result<Option<ChannelInfo>, String> {
        let schema_name = self.schemas.get(&c.schema_id).cloned().unwrap_or_default();
        let info =
            ChannelInfo { id: c.id, topic: c.topic, schema_name, message_encoding: c.message_encoding };
        match self.channels.get(&c.id) {
            Some(known) if *known == info => Ok(None),
            Some(known) => Err(format!(
                "channel {} redefined: {} ({}) then {} ({})",
                c.id, known.topic, known.schema_name, info.topic, info.schema_name
            )),
            None => {
                self.channels.insert(c.id, info.clone());
                Ok(Some(info))
            }
        }
    }
}

#[cfg(test)]
#[path = "stream_tests.rs"]
mod tests;
