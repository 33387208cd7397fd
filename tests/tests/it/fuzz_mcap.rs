//! Mutation fuzzing of the MCAP reading paths: the committed seed recordings
//! (tests/fuzz-corpus/mcap: a real recorder file with zstd chunks, and the same messages without
//! chunks, compression or CRCs so that edits reach the record parsers) with bytes flipped,
//! ranges deleted or repeated, record lengths and other u64 fields set to extremes, and cuts,
//! through plot (read, summary, the PNG's decimation), replay (scan + every play) and recover. Nothing may panic;
//! replay plays exactly what its scan counted; a recovery that succeeds leaves a finalised file
//! plot reads with the message count it reported, one that fails leaves no file, and none
//! leaves a partial file. Cases: `FRACSIM_FUZZ_CASES` (see fuzz_smoke.rs).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use fracsim_tests::graph::repo_root;

use crate::fuzz_smoke::{cases, seeded, Rng};

/// Values written over a random 8-byte field: lengths near 2^64, at the sign bit, zero, small.
const EXTREME_U64: [u64; 7] = [u64::MAX, u64::MAX - 8, 1 << 63, 1 << 32, 0, 1, 9];

/// One to four random edits of `seed`.
fn mutate_bytes(rng: &mut Rng, seed: &[u8]) -> Vec<u8> {
    let mut b = seed.to_vec();
    for _ in 0..=rng.below(4) {
        if b.is_empty() {
            break;
        }
        let at = rng.below(b.len());
        match rng.below(6) {
            0 => b[at] = rng.next() as u8,
            1 if at + 8 <= b.len() => {
                let v = EXTREME_U64[rng.below(EXTREME_U64.len())];
                b[at..at + 8].copy_from_slice(&v.to_le_bytes());
            }
            2 => {
                let end = (at + 1 + rng.below(64)).min(b.len());
                b.drain(at..end);
            }
            3 => {
                let end = (at + 1 + rng.below(256)).min(b.len());
                let copy: Vec<u8> = b[at..end].to_vec();
                let to = rng.below(b.len());
                b.splice(to..to, copy);
            }
            4 => b.truncate(at),
            _ => b[at] ^= 1 << rng.below(8),
        }
    }
    b
}

/// What one input did in each reader; `Err` names a broken promise.
fn run_readers(input: &Path, output: &Path) -> Result<(bool, bool), String> {
    let _ = std::fs::remove_file(output);
    let plot_ok = fracsim_plot::recording::Recording::open(input).is_ok();
    let _ = fracsim_plot::summary::summarize(input, None);
    if let Ok((_, scan)) = fracsim_plot::scan::scan(input, true) {
        let _ = fracsim_plot::scan::decimated(input, &scan, 100);
    }
    if let Ok(rec) = fracsim_replay::recording::Recording::open(input) {
        let played = rec.messages().map(|m| m.map(|_| ())).collect::<Result<Vec<()>, _>>();
        match played {
            Ok(p) if p.len() as u64 == rec.messages => {}
            Ok(p) => return Err(format!("replay scanned {} messages but played {}", rec.messages, p.len())),
            Err(e) => return Err(format!("replay's play failed after its scan: {e}")),
        }
    }
    let recovered = match fracsim_recorder::recover::recover(input, output, true) {
        Ok(report) => {
            let out =
                fracsim_plot::recording::Recording::open(output).map_err(|e| format!("recovered: {e}"))?;
            let n: usize = out.topics.values().map(|t| t.messages.len()).sum();
            if !out.finalised || n as u64 != report.messages() {
                return Err(format!(
                    "recovered file finalised {} with {n} messages, report says {}",
                    out.finalised,
                    report.messages()
                ));
            }
            true
        }
        Err(_) if output.exists() => return Err("a failed recovery left its output".into()),
        Err(_) => false,
    };
    Ok((plot_ok, recovered))
}

fn partial_files(dir: &Path) -> Vec<PathBuf> {
    let entries: Vec<PathBuf> =
        std::fs::read_dir(dir).map(|d| d.flatten().map(|e| e.path()).collect()).unwrap_or_default();
    let is_partial = |p: &PathBuf| p.file_name().is_some_and(|n| n.to_string_lossy().contains(".partial"));
    entries.into_iter().filter(is_partial).collect()
}

#[test]
fn mutated_recordings_never_panic_in_plot_replay_or_recover() {
    let corpus = repo_root().join("tests/fuzz-corpus/mcap");
    let mut files: Vec<_> = std::fs::read_dir(&corpus).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    let seeds: Vec<Vec<u8>> = files.iter().map(|p| std::fs::read(p).unwrap()).collect();
    assert!(seeds.len() >= 2, "seed recordings missing in {}", corpus.display());
    let dir = std::env::temp_dir().join(format!("fracsim-fuzz-mcap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (input, output) = (dir.join("in.mcap"), dir.join("out.mcap"));
    let mut rng = seeded(0x3ca9_f11e);
    let (mut read, mut recovered, mut failures) = (0u64, 0u64, Vec::new());
    let n = cases();
    for case in 0..n {
        let i = rng.below(seeds.len());
        let bytes = mutate_bytes(&mut rng, &seeds[i]);
        std::fs::write(&input, &bytes).unwrap();
        match catch_unwind(AssertUnwindSafe(|| run_readers(&input, &output))) {
            Ok(Ok((plot_ok, rec_ok))) => {
                read += u64::from(plot_ok);
                recovered += u64::from(rec_ok);
            }
            Ok(Err(why)) => failures.push(format!("case {case} (from {}): {why}", files[i].display())),
            Err(_) => failures.push(format!("case {case} (from {}): panicked", files[i].display())),
        }
        if failures.len() >= 3 {
            break;
        }
    }
    let partials = partial_files(&dir);
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!(
        "{n} mutated recordings: {read} read by plot, {recovered} recovered, {} failures",
        failures.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(partials.is_empty(), "recover left {partials:?}");
    // The mutants are not all garbage: most still read (edits near the end leave a prefix).
    assert!(read > n / 2 && recovered > n / 2, "{read} read, {recovered} recovered of {n}");
}
