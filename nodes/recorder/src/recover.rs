//! `fracsim-recorder recover IN OUT`: rewrites a recording cut short (SIGKILL, power loss, full
//! disk) into a finalised MCAP file.
//!
//! IN is read front to back with the mcap crate's streaming [`mcap::sans_io::LinearReader`]
//! (whole chunks, never the summary), so memory stays at about one chunk. Everything up to the
//! last complete record is kept: the header's profile and library, every schema and channel
//! (with its metadata and id), every message of every complete chunk (and any outside chunks),
//! metadata records and attachments. Reading stops at the data end record (a finalised IN) or
//! at the first record that is cut off or damaged; the bytes from there on are reported as
//! dropped. OUT gets a fresh summary and footer (zstd chunks), so seeking readers and rosbags
//! open it, and a fresh `rosbag2` metadata record ([`crate::rosbag2_metadata`]) built from the
//! messages copied — per-topic counts, start and duration from their log times, each channel's
//! type, `offered_qos_profiles` and `topic_type_hash` — so `ros2 bag info` reads OUT; a
//! `rosbag2` record of IN (a finalised IN has one) is replaced by it, not copied.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufReader, BufWriter, Read};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

use fracsim_recording::stream::MAX_RECORD_BYTES;
use mcap::records::{op, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

use crate::error::with_causes;
pub use crate::recover_report::{
    ChannelRecovery, RecoverError, RecoveryReport, EXIT_RECOVER_IO, EXIT_RECOVER_USAGE,
};
use crate::rosbag2_metadata::{
    parse_qos_profiles, BagMetadata, TopicInformation, TopicMetadata, ROSBAG2_METADATA_NAME,
    SERIALIZED_METADATA_KEY,
};
use crate::sink::{QOS_METADATA_KEY, TYPE_HASH_METADATA_KEY};

/// Chunk size of OUT (bytes, uncompressed).
pub const RECOVER_CHUNK_SIZE_BYTES: u64 = 1024 * 1024;
/// Bytes of the MCAP magic at the start of a file.
const MAGIC_BYTES: u64 = 8;
/// Opcode and length prefix of every record (bytes).
const RECORD_PREFIX_BYTES: u64 = 9;
/// Read size from IN (bytes).
const READ_BYTES: usize = 256 * 1024;

/// What the rosbag2 record needs of a channel besides its counts.
struct ChannelType {
    type_name: String,
    message_encoding: String,
    qos: String,
    type_hash: String,
}

/// OUT being written, with what went in so far.
struct Copier {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    channels: BTreeMap<u16, ChannelRecovery>,
    /// Schema id → schema name (the ROS 2 type).
    schema_names: BTreeMap<u16, String>,
    channel_types: BTreeMap<u16, ChannelType>,
    schemas: u64,
    metadata_records: u64,
    rosbag2_replaced: u64,
    attachments: u64,
    orphan_messages: u64,
}

impl Copier {
    fn err(&self, e: impl std::error::Error + 'static) -> RecoverError {
        RecoverError::Write { path: self.path.clone(), detail: with_causes(&e) }
    }

    /// Copies one record of IN's data section (top level or inside a chunk).
    fn copy(&mut self, record: Record<'_>) -> Result<(), RecoverError> {
        match record {
            Record::Schema { header, data } => {
                let r = self.writer.add_schema_with_id(header.id, &header.name, &header.encoding, &data);
                r.map_err(|e| self.err(e))?;
                self.schema_names.insert(header.id, header.name.clone());
                self.schemas += 1;
            }
            Record::Channel(ch) => {
                let r = self.writer.add_channel_with_id(
                    ch.id,
                    ch.schema_id,
                    &ch.topic,
                    &ch.message_encoding,
                    &ch.metadata,
                );
                r.map_err(|e| self.err(e))?;
                let meta = |key: &str| ch.metadata.get(key).cloned().unwrap_or_default();
                self.channel_types.entry(ch.id).or_insert(ChannelType {
                    type_name: self.schema_names.get(&ch.schema_id).cloned().unwrap_or_default(),
                    message_encoding: ch.message_encoding.clone(),
                    qos: meta(QOS_METADATA_KEY),
                    type_hash: meta(TYPE_HASH_METADATA_KEY),
                });
                self.channels.entry(ch.id).or_insert(ChannelRecovery {
                    channel_id: ch.id,
                    topic: ch.topic,
                    messages: 0,
                    first_log_time_ns: None,
                    last_log_time_ns: None,
                });
            }
            Record::Message { header, data } => {
                let Some(stats) = self.channels.get_mut(&header.channel_id) else {
                    self.orphan_messages += 1;
                    return Ok(());
                };
                stats.messages += 1;
                stats.first_log_time_ns =
                    Some(stats.first_log_time_ns.map_or(header.log_time, |t| t.min(header.log_time)));
                stats.last_log_time_ns =
                    Some(stats.last_log_time_ns.map_or(header.log_time, |t| t.max(header.log_time)));
                let r = self.writer.write_to_known_channel(&header, &data);
                r.map_err(|e| self.err(e))?;
            }
            Record::Metadata(m) if m.name == ROSBAG2_METADATA_NAME => self.rosbag2_replaced += 1,
            Record::Metadata(m) => {
                let r = self.writer.write_metadata(&m);
                r.map_err(|e| self.err(e))?;
                self.metadata_records += 1;
            }
            Record::Attachment { header, data, .. } => {
                let attachment = mcap::Attachment {
                    log_time: header.log_time,
                    create_time: header.create_time,
                    name: header.name,
                    media_type: header.media_type,
                    data,
                };
                let r = self.writer.attach(&attachment);
                r.map_err(|e| self.err(e))?;
                self.attachments += 1;
            }
            // Indexes, statistics and summary records are rebuilt by the writer.
            _ => {}
        }
        Ok(())
    }
}

impl Copier {
    /// rosbag2's metadata of OUT: every channel in id order with the messages copied onto it,
    /// start and duration from their log times (as [`crate::sink::McapSink::bag_metadata`]).
    fn bag_metadata(&self) -> BagMetadata {
        let written = || self.channels.values().filter(|c| c.messages > 0);
        let start = written().filter_map(|c| c.first_log_time_ns).min().unwrap_or(0);
        let end = written().filter_map(|c| c.last_log_time_ns).max().unwrap_or(start);
        let topics = self
            .channels
            .values()
            .map(|c| {
                let t = self.channel_types.get(&c.channel_id);
                let field = |f: fn(&ChannelType) -> &String| t.map(f).cloned().unwrap_or_default();
                let topic_metadata = TopicMetadata {
                    name: c.topic.clone(),
                    type_name: field(|t| &t.type_name),
                    serialization_format: field(|t| &t.message_encoding),
                    offered_qos_profiles: parse_qos_profiles(&field(|t| &t.qos)).unwrap_or_default(),
                    type_description_hash: field(|t| &t.type_hash),
                };
                TopicInformation { topic_metadata, message_count: c.messages }
            })
            .collect();
        BagMetadata::of_file(&self.path, start, end, topics)
    }

    /// Writes the rebuilt `rosbag2` metadata record into OUT; returns what it says.
    fn write_bag_metadata(&mut self) -> Result<BagMetadata, RecoverError> {
        let bag = self.bag_metadata();
        let metadata = BTreeMap::from([(SERIALIZED_METADATA_KEY.to_string(), bag.to_yaml())]);
        let record = mcap::records::Metadata { name: ROSBAG2_METADATA_NAME.to_string(), metadata };
        self.writer.write_metadata(&record).map(|()| bag).map_err(|e| self.err(e))
    }
}

/// Where reading IN stopped.
struct ReadEnd {
    kept_bytes: u64,
    finalised: bool,
    chunks: u64,
    tail_error: Option<String>,
}

/// Reads IN's first record, which must be the header.
fn read_header(input: &Path, reader: &mut Source) -> Result<mcap::records::Header, RecoverError> {
    let not_mcap = |detail: String| RecoverError::NotMcap { path: input.to_path_buf(), detail };
    match reader.next_record() {
        Ok(Some((op::HEADER, body))) => match mcap::parse_record(op::HEADER, &body) {
            Ok(Record::Header(h)) => Ok(h),
            Ok(_) | Err(_) => Err(not_mcap("damaged header record".into())),
        },
        Ok(Some((opcode, _))) => {
            Err(not_mcap(format!("first record has opcode {opcode:#04x}, not a header")))
        }
        Ok(None) => Err(not_mcap("no header record".into())),
        Err(SourceError::Io(source)) => Err(RecoverError::Read { path: input.to_path_buf(), source }),
        Err(SourceError::Mcap(e)) => Err(not_mcap(e.to_string())),
    }
}

enum SourceError {
    Io(std::io::Error),
    Mcap(mcap::McapError),
}

/// IN as a stream of whole top-level records, counting the bytes consumed.
struct Source {
    file: BufReader<File>,
    reader: LinearReader,
    consumed: u64,
}

impl Source {
    fn new(file: File, len: u64) -> Self {
        let options = LinearReaderOptions::default()
            .with_emit_chunks(true)
            .with_skip_end_magic(true)
            .with_record_length_limit(usize::try_from(len).unwrap_or(usize::MAX).min(MAX_RECORD_BYTES));
        Self {
            file: BufReader::with_capacity(READ_BYTES, file),
            reader: LinearReader::new_with_options(options),
            consumed: MAGIC_BYTES,
        }
    }

    /// The next top-level record (opcode, body), `None` at a clean end of file.
    fn next_record(&mut self) -> Result<Option<(u8, Vec<u8>)>, SourceError> {
        while let Some(event) = self.reader.next_event() {
            match event.map_err(SourceError::Mcap)? {
                LinearReadEvent::ReadRequest(need) => {
                    let buf = self.reader.insert(need.min(READ_BYTES));
                    let n = self.file.read(buf).map_err(SourceError::Io)?;
                    self.reader.notify_read(n);
                }
                LinearReadEvent::Record { data, opcode } => {
                    let body = data.to_vec();
                    self.consumed += RECORD_PREFIX_BYTES + body.len() as u64;
                    return Ok(Some((opcode, body)));
                }
            }
        }
        Ok(None)
    }
}

/// The records of one chunk (its record body), decompressed and checked against the chunk's
/// CRC before any is given out, each at most [`MAX_RECORD_BYTES`] (so a damaged size field
/// cannot make the decompressor allocate it).
fn chunk_records(body: &[u8]) -> Result<Vec<Record<'static>>, mcap::McapError> {
    let options = LinearReaderOptions::default()
        .with_skip_start_magic(true)
        .with_skip_end_magic(true)
        .with_prevalidate_chunk_crcs(true)
        .with_record_length_limit(MAX_RECORD_BYTES);
    let mut reader = LinearReader::new_with_options(options);
    let prefix = [&[op::CHUNK][..], &(body.len() as u64).to_le_bytes()].concat();
    let mut input = prefix.iter().chain(body).copied();
    let mut records = Vec::new();
    while let Some(event) = reader.next_event() {
        match event? {
            LinearReadEvent::ReadRequest(need) => {
                let buf = reader.insert(need.clamp(1, READ_BYTES));
                let mut n = 0;
                for (slot, byte) in buf.iter_mut().zip(&mut input) {
                    *slot = byte;
                    n += 1;
                }
                reader.notify_read(n);
            }
            LinearReadEvent::Record { opcode, data } => {
                records.push(mcap::parse_record(opcode, data)?.into_owned())
            }
        }
    }
    Ok(records)
}

/// Copies every record of IN's data section into `out` until its data end record, a clean end
/// of file or the first cut-off or damaged record.
fn copy_data_section(input: &Path, src: &mut Source, out: &mut Copier) -> Result<ReadEnd, RecoverError> {
    let mut end = ReadEnd { kept_bytes: src.consumed, finalised: false, chunks: 0, tail_error: None };
    loop {
        let (opcode, body) = match src.next_record() {
            Ok(Some(r)) => r,
            Ok(None) => return Ok(end),
            Err(SourceError::Io(source)) => {
                return Err(RecoverError::Read { path: input.to_path_buf(), source })
            }
            Err(SourceError::Mcap(e)) => {
                end.tail_error = Some(e.to_string());
                return Ok(end);
            }
        };
        if opcode == op::DATA_END {
            end.kept_bytes = src.consumed;
            end.finalised = true;
            return Ok(end);
        }
        let record = match mcap::parse_record(opcode, &body) {
            Ok(r) => r,
            Err(e) => {
                end.tail_error = Some(format!("record with opcode {opcode:#04x}: {e}"));
                return Ok(end);
            }
        };
        if let Record::Chunk { .. } = record {
            // Decode the whole chunk before copying any of it: a damaged chunk is dropped whole.
            match chunk_records(&body) {
                Ok(records) => {
                    for r in records {
                        out.copy(r)?;
                    }
                    end.chunks += 1;
                }
                Err(e) => {
                    end.tail_error = Some(format!("chunk at byte {}: {e}", end.kept_bytes));
                    return Ok(end);
                }
            }
        } else {
            out.copy(record)?;
        }
        end.kept_bytes = src.consumed;
    }
}

/// Rewrites `input` (possibly truncated) into a finalised MCAP file at `output`, replacing an
/// existing `output` only with `force`. See the module docs for what is kept.
pub fn recover(input: &Path, output: &Path, force: bool) -> Result<RecoveryReport, RecoverError> {
    let file =
        File::open(input).map_err(|source| RecoverError::Input { path: input.to_path_buf(), source })?;
    let input_meta =
        file.metadata().map_err(|source| RecoverError::Input { path: input.to_path_buf(), source })?;
    let input_bytes = input_meta.len();
    if let Ok(existing) = std::fs::metadata(output) {
        // The same file under another name (a hard link, a symlink, `./x` and `x`) is the same
        // device and inode.
        if (existing.dev(), existing.ino()) == (input_meta.dev(), input_meta.ino()) {
            return Err(RecoverError::SameFile { path: output.to_path_buf() });
        }
        if !force {
            return Err(RecoverError::OutputExists { path: output.to_path_buf() });
        }
    }
    let mut src = Source::new(file, input_bytes);
    let header = read_header(input, &mut src)?;
    // OUT is written under a temporary name beside it and renamed over OUT once finalised, so a
    // failure part-way never leaves a partial OUT (nor replaces an existing one).
    let partial = partial_path(output);
    let result = write_output(input, input_bytes, &mut src, header, &partial, output);
    match result {
        Ok(report) => std::fs::rename(&partial, output).map(|()| report).map_err(|e| {
            let _ = std::fs::remove_file(&partial);
            RecoverError::Write {
                path: output.to_path_buf(),
                detail: format!("renaming {}: {e}", partial.display()),
            }
        }),
        Err(e) => {
            let _ = std::fs::remove_file(&partial);
            Err(e)
        }
    }
}

/// Where OUT is written until it is complete: `.<name>.partial-<pid>` in OUT's directory (the
/// same file system, so the final rename is atomic).
fn partial_path(output: &Path) -> PathBuf {
    let name = output.file_name().map_or_else(|| "recovered".into(), |n| n.to_string_lossy());
    output.with_file_name(format!(".{name}.partial-{}", std::process::id()))
}

/// Copies what `src` (IN, `input_bytes` long, after its header) holds into a finalised MCAP file
/// at `partial`; errors and the report name `output`, the file the user asked for.
fn write_output(
    input: &Path,
    input_bytes: u64,
    src: &mut Source,
    header: mcap::records::Header,
    partial: &Path,
    output: &Path,
) -> Result<RecoveryReport, RecoverError> {
    let write_err = |e: &(dyn std::error::Error + 'static)| RecoverError::Write {
        path: output.to_path_buf(),
        detail: with_causes(e),
    };
    let out_file = File::create(partial).map_err(|e| write_err(&e))?;
    let writer = mcap::WriteOptions::new()
        .profile(header.profile)
        .library(header.library)
        .compression(Some(mcap::Compression::Zstd))
        .compression_threads(0)
        .chunk_size(Some(RECOVER_CHUNK_SIZE_BYTES))
        .create(BufWriter::new(out_file))
        .map_err(|e| write_err(&e))?;
    let mut out = Copier {
        path: output.to_path_buf(),
        writer,
        channels: BTreeMap::new(),
        schema_names: BTreeMap::new(),
        channel_types: BTreeMap::new(),
        schemas: 0,
        metadata_records: 0,
        rosbag2_replaced: 0,
        attachments: 0,
        orphan_messages: 0,
    };
    let end = copy_data_section(input, src, &mut out)?;
    let bag = out.write_bag_metadata()?;
    out.writer.finish().map_err(|e| write_err(&e))?;
    let file = out.writer.into_inner().into_inner().map_err(|e| write_err(&e.into_error()))?;
    file.sync_all().map_err(|e| write_err(&e))?;
    let output_bytes = file.metadata().map_err(|e| write_err(&e))?.len();
    let dropped_tail_bytes = if end.finalised { 0 } else { input_bytes.saturating_sub(end.kept_bytes) };
    Ok(RecoveryReport {
        input: input.to_path_buf(),
        output: output.to_path_buf(),
        input_bytes,
        kept_bytes: end.kept_bytes,
        dropped_tail_bytes,
        tail_error: end.tail_error,
        input_finalised: end.finalised,
        chunks: end.chunks,
        channels: out.channels.into_values().collect(),
        schemas: out.schemas,
        metadata_records: out.metadata_records,
        rosbag2_replaced: out.rosbag2_replaced,
        attachments: out.attachments,
        orphan_messages: out.orphan_messages,
        output_bytes,
        bag,
    })
}
