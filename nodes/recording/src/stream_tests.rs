use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::{McapItem, McapStream, StreamEnd, StreamError};

fn temp_path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("fracsim-recording-{}-{name}.mcap", std::process::id()))
}

/// A two-channel recording: `n` messages alternating between /a and /b, in chunks of `chunk`
/// bytes (zstd), a metadata record, finalised.
fn two_channel_file(n: u32, chunk: u64) -> Vec<u8> {
    let mut out = std::io::Cursor::new(Vec::new());
    let options = mcap::WriteOptions::new().profile("ros2").chunk_size(Some(chunk));
    let mut w = options.create(&mut out).unwrap();
    let schema = Arc::new(mcap::Schema {
        id: 1,
        name: "pkg/msg/T".into(),
        encoding: "ros2msg".into(),
        data: Cow::Borrowed(b"uint32 x"),
    });
    let channel = |id, topic: &str| mcap::Channel {
        id,
        topic: topic.into(),
        schema: Some(schema.clone()),
        message_encoding: "cdr".into(),
        metadata: BTreeMap::new(),
    };
    let (a, b) = (Arc::new(channel(0, "/a")), Arc::new(channel(1, "/b")));
    for k in 0..n {
        let message = mcap::Message {
            channel: if k % 2 == 0 { a.clone() } else { b.clone() },
            sequence: k,
            log_time: 1_000 + u64::from(k),
            publish_time: 900 + u64::from(k),
            data: Cow::Owned(k.to_le_bytes().to_vec()),
        };
        w.write(&message).unwrap();
    }
    let metadata = BTreeMap::from([("stop_reason".to_string(), "finished".to_string())]);
    w.write_metadata(&mcap::records::Metadata { name: "fracsim_recorder".into(), metadata }).unwrap();
    w.finish().unwrap();
    drop(w);
    out.into_inner()
}

fn read_all(path: &Path) -> (Vec<McapItem>, StreamEnd) {
    let mut s = McapStream::open(path).unwrap();
    let mut items = Vec::new();
    while let Some(item) = s.next_item().unwrap() {
        items.push(item);
    }
    (items, s.end().cloned().unwrap())
}

fn sequences(items: &[McapItem]) -> Vec<u32> {
    items
        .iter()
        .filter_map(|i| match i {
            McapItem::Message(m) => Some(m.sequence),
            _ => None,
        })
        .collect()
}

#[test]
fn a_finalised_file_gives_every_item_in_order_and_ends_finalised() {
    let path = temp_path("whole");
    std::fs::write(&path, two_channel_file(5000, 4096)).unwrap();
    let (items, end) = read_all(&path);
    assert_eq!(end, StreamEnd::Finalised);
    assert_eq!(items[0], McapItem::Header { profile: "ros2".into() });
    assert_eq!(sequences(&items), (0..5000).collect::<Vec<_>>());
    let channels: Vec<_> = items
        .iter()
        .filter_map(|i| match i {
            McapItem::Channel(c) => Some((c.id, c.topic.as_str(), c.schema_name.as_str())),
            _ => None,
        })
        .collect();
    assert_eq!(channels, [(0, "/a", "pkg/msg/T"), (1, "/b", "pkg/msg/T")]);
    let Some(McapItem::Message(m)) =
        items.iter().find(|i| matches!(i, McapItem::Message(m) if m.sequence == 4321))
    else {
        panic!("no message 4321")
    };
    assert_eq!(
        (m.channel_id, m.log_time_ns, m.publish_time_ns, &m.data[..]),
        (1, 5321, 5221, &4321u32.to_le_bytes()[..])
    );
    assert!(items.iter().any(|i| matches!(i, McapItem::Metadata { name, metadata }
        if name == "fracsim_recorder" && metadata["stop_reason"] == "finished")));
    let _ = std::fs::remove_file(&path);
}

#[test]
fn a_cut_file_gives_its_whole_chunks_then_says_why_it_stopped() {
    let bytes = two_channel_file(5000, 4096);
    let path = temp_path("cut");
    for cut in [bytes.len() - 1, bytes.len() / 2, 40, 9] {
        std::fs::write(&path, &bytes[..cut]).unwrap();
        let (items, end) = read_all(&path);
        let seqs = sequences(&items);
        // Messages 0..m of whole chunks, nothing made up, and the reason.
        assert_eq!(seqs, (0..seqs.len() as u32).collect::<Vec<_>>(), "cut {cut}");
        assert!(matches!(end, StreamEnd::Unfinished(_)), "cut {cut}: {end:?}");
        if cut == bytes.len() - 1 {
            assert_eq!(seqs.len(), 5000);
        }
    }
    let _ = std::fs::remove_file(&path);
}

#[test]
fn a_record_length_near_2_pow_64_ends_the_stream_without_allocating_it() {
    let mut bytes = two_channel_file(10, 1 << 20);
    // The header record's length field, just after the magic and the opcode.
    bytes[9..17].copy_from_slice(&(u64::MAX - 3).to_le_bytes());
    let path = temp_path("huge");
    std::fs::write(&path, &bytes).unwrap();
    let (items, end) = read_all(&path);
    assert!(items.is_empty());
    let StreamEnd::Unfinished(why) = end else { panic!("finalised") };
    assert!(why.to_lowercase().contains("too large") || why.contains("length"), "{why}");
    let _ = std::fs::remove_file(&path);
}

#[test]
fn a_file_that_is_not_mcap_is_named() {
    let path = temp_path("text");
    std::fs::write(&path, "sim.rate_hz = 1000\n").unwrap();
    assert!(matches!(McapStream::open(&path), Err(StreamError::NotMcap { .. })));
    std::fs::write(&path, "").unwrap();
    assert!(matches!(McapStream::open(&path), Err(StreamError::NotMcap { .. })));
    let missing = temp_path("missing");
    let err = McapStream::open(&missing).err().unwrap();
    assert!(err.to_string().contains(&missing.display().to_string()), "{err}");
    let _ = std::fs::remove_file(&path);
}
