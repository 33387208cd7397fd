//! Damaged recordings: a record length near 2^64, at top level or inside a chunk, in a real
//! recording. `fracsim-plot summary`, `fracsim-replay` and `fracsim-recorder recover` never
//! panic on them: plot and replay exit non-zero naming the file and where reading stopped;
//! recover keeps every message before the bad record, exits 0, and leaves no partial file.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use fracsim_tests::graph::{node_binary, GraphRun};

/// A record length that no reader can allocate: 2^64 − 16.
const HUGE_LENGTH: u64 = u64::MAX - 15;
/// MCAP record opcodes (MCAP specification, "Records").
const OP_HEADER: u8 = 0x01;
const OP_CHUNK: u8 = 0x06;
/// Bytes before a record's body: opcode (1) and length (8).
const RECORD_PREFIX: usize = 9;

fn length_at(bytes: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap())
}

/// Offsets of the top-level records (opcode, offset) of a finalised file.
fn top_level_records(bytes: &[u8]) -> Vec<(u8, usize)> {
    let mut at = mcap::MAGIC.len();
    let mut out = Vec::new();
    while at + RECORD_PREFIX <= bytes.len() - mcap::MAGIC.len() {
        out.push((bytes[at], at));
        at += RECORD_PREFIX + usize::try_from(length_at(bytes, at + 1)).unwrap();
    }
    out
}

/// Offset of the first record inside the chunk at `chunk` (uncompressed chunks only): after
/// message start/end time, uncompressed size, CRC, the compression string and the records'
/// length.
fn first_record_in_chunk(bytes: &[u8], chunk: usize) -> usize {
    let compression_len_at = chunk + RECORD_PREFIX + 8 + 8 + 8 + 4;
    let compression_len =
        u32::from_le_bytes(bytes[compression_len_at..compression_len_at + 4].try_into().unwrap());
    assert_eq!(compression_len, 0, "the recording must be uncompressed");
    compression_len_at + 4 + 8
}

/// `bytes` with the length field of the record at `record` set to [`HUGE_LENGTH`].
fn with_huge_length(bytes: &[u8], record: usize) -> Vec<u8> {
    let mut out = bytes.to_vec();
    out[record + 1..record + RECORD_PREFIX].copy_from_slice(&HUGE_LENGTH.to_le_bytes());
    out
}

fn run_tool(name: &str, args: &[&Path]) -> Output {
    let mut c = Command::new(node_binary(name).unwrap());
    for a in args {
        c.arg(a);
    }
    c.output().unwrap()
}

fn text(out: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr))
}

fn assert_no_panic(tool: &str, out: &Output) {
    let all = text(out);
    assert_ne!(out.status.code(), Some(101), "{tool} panicked: {all}");
    assert!(!all.contains("panicked"), "{tool} panicked: {all}");
}

/// Messages of a finalised MCAP file, counted with the mcap crate.
fn messages_in(path: &Path) -> usize {
    let bytes = std::fs::read(path).unwrap();
    let mut count = 0;
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        message.unwrap();
        count += 1;
    }
    count
}

struct Damaged {
    name: &'static str,
    path: PathBuf,
    /// Messages before the bad record.
    before: usize,
}

#[test]
fn plot_replay_and_recover_refuse_or_keep_what_precedes_a_record_length_near_2_64() {
    let run = GraphRun::new("damaged", "msd-open-loop")
        .unwrap()
        .set("recorder.compression=\"none\"")
        .set("recorder.chunk_size_bytes=4096")
        .duration(2.0);
    run.run().unwrap();
    let good = std::fs::read(&run.recording).unwrap();
    let records = top_level_records(&good);
    assert_eq!(records[0].0, OP_HEADER);
    let chunks: Vec<usize> = records.iter().filter(|(op, _)| *op == OP_CHUNK).map(|&(_, at)| at).collect();
    assert!(chunks.len() > 10, "{} chunks: too few to cut in the middle", chunks.len());
    let middle = chunks[chunks.len() / 2];
    // Messages in the chunks before the middle one, counted on a file cut there and recovered.
    let first_half = run.dir.join("first-half.mcap");
    std::fs::write(&first_half, &good[..middle]).unwrap();
    let first_half_recovered = run.dir.join("first-half-recovered.mcap");
    let out = run_tool("recorder", &[Path::new("recover"), &first_half, &first_half_recovered]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let before_middle = messages_in(&first_half_recovered);
    assert!(before_middle > 100, "{before_middle}");

    let cases = [
        Damaged { name: "header", path: run.dir.join("bad-header.mcap"), before: 0 },
        Damaged { name: "first-chunk", path: run.dir.join("bad-first-chunk.mcap"), before: 0 },
        Damaged { name: "middle-chunk", path: run.dir.join("bad-middle-chunk.mcap"), before: before_middle },
    ];
    std::fs::write(&cases[0].path, with_huge_length(&good, records[0].1)).unwrap();
    std::fs::write(&cases[1].path, with_huge_length(&good, first_record_in_chunk(&good, chunks[0]))).unwrap();
    std::fs::write(&cases[2].path, with_huge_length(&good, first_record_in_chunk(&good, middle))).unwrap();

    // The replay plays over iceoryx2 (crossbeam alone reaches no other process) in this run's
    // own namespace.
    let namespace = format!("transport.namespace=\"{}\"", run.id);
    for case in &cases {
        let shown = case.path.display().to_string();
        let plot = run_tool("plot", &[Path::new("summary"), &case.path]);
        assert_no_panic("plot", &plot);
        assert!(matches!(plot.status.code(), Some(1..=3)), "plot {}: {}", case.name, text(&plot));
        assert!(text(&plot).contains(&shown), "plot {}: {}", case.name, text(&plot));

        let replay = run_tool(
            "replay",
            &[
                &case.path,
                Path::new("--max"),
                Path::new("--set"),
                Path::new("transport.transports=[\"iceoryx2\"]"),
                Path::new("--set"),
                Path::new(&namespace),
            ],
        );
        assert_no_panic("replay", &replay);
        if case.before == 0 {
            assert_eq!(replay.status.code(), Some(2), "replay {}: {}", case.name, text(&replay));
            assert!(text(&replay).contains("nothing to play"), "replay {}: {}", case.name, text(&replay));
        } else {
            // A cut recording plays what precedes the cut, and says so.
            assert_eq!(replay.status.code(), Some(0), "replay {}: {}", case.name, text(&replay));
            assert!(text(&replay).contains("cut short"), "replay {}: {}", case.name, text(&replay));
        }

        let recovered = run.dir.join(format!("recovered-{}.mcap", case.name));
        let recover = run_tool("recorder", &[Path::new("recover"), &case.path, &recovered]);
        assert_no_panic("recover", &recover);
        match recover.status.code() {
            Some(0) => {
                assert_eq!(messages_in(&recovered), case.before, "recover {}: {}", case.name, text(&recover))
            }
            Some(2) => {
                assert_eq!(
                    case.before,
                    0,
                    "recover {} refused a file with messages: {}",
                    case.name,
                    text(&recover)
                );
                assert!(
                    text(&recover).contains(&shown) && !recovered.exists(),
                    "recover {}: {}",
                    case.name,
                    text(&recover)
                );
            }
            other => panic!("recover {}: exit {other:?}: {}", case.name, text(&recover)),
        }
        let partial: Vec<_> = std::fs::read_dir(&run.dir)
            .unwrap()
            .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
            .filter(|n| n.contains(".partial"))
            .collect();
        assert!(partial.is_empty(), "partial files left: {partial:?}");
    }
}
