//! Mutation fuzzing without a fuzzing engine (no nightly toolchain here for cargo-fuzz): random
//! edits of the real scenario files (bytes flipped, deleted, duplicated, TOML tokens and extreme
//! numbers inserted, truncation) through loading and every node's `--check`, and random or
//! mutated CDR bytes through the decoder of every message type. Nothing may panic. The test
//! command runs a short smoke from fixed seeds; `FRACSIM_FUZZ_CASES=1000000` runs the long one
//! (counts in docs/bad-input.md); `FRACSIM_FUZZ_SHARD=k` draws another sequence, to split it.

use std::panic::{catch_unwind, AssertUnwindSafe};

use byteorder::LittleEndian;
use fracsim_scenario::Scenario;
use fracsim_tests::graph::repo_root;

use crate::scenario_extremes::check_every_node;

/// Cases per target in the test command's smoke run.
const SMOKE_CASES: u64 = 3000;
/// Tokens inserted by the scenario mutator.
const TOKENS: [&str; 16] = [
    "nan",
    "inf",
    "-inf",
    "1e308",
    "5e-324",
    "-1",
    "0",
    "99999999999999999999",
    "[",
    "]",
    "=",
    "\"",
    "\n",
    "[sim]\n",
    ".",
    "#",
];

/// xorshift64*: a small deterministic generator, so a failure names a reproducible seed.
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    pub(crate) fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    pub(crate) fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// The generator's start for a target whose fixed seed is `fixed`: changed by
/// `FRACSIM_FUZZ_SHARD=k` (k ≥ 1), so that long runs split over processes draw other inputs.
pub(crate) fn seeded(fixed: u64) -> Rng {
    let shard: u64 = std::env::var("FRACSIM_FUZZ_SHARD").ok().and_then(|v| v.parse().ok()).unwrap_or(0);
    Rng(fixed ^ shard.wrapping_mul(0x9e37_79b9_7f4a_7c15))
}

/// Cases per target: `FRACSIM_FUZZ_CASES`, else [`SMOKE_CASES`].
pub(crate) fn cases() -> u64 {
    std::env::var("FRACSIM_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(SMOKE_CASES)
}

/// One to four random edits of `text`.
fn mutate(rng: &mut Rng, text: &str) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for _ in 0..=rng.below(4) {
        let at = rng.below(bytes.len() + 1);
        match rng.below(5) {
            0 if at < bytes.len() => bytes[at] = b' ' + (rng.below(95) as u8),
            1 => {
                let end = (at + 1 + rng.below(16)).min(bytes.len());
                bytes.drain(at.min(end)..end);
            }
            2 => {
                let token = TOKENS[rng.below(TOKENS.len())].as_bytes();
                bytes.splice(at..at, token.iter().copied());
            }
            3 => {
                let start = bytes[..at].iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
                let line: Vec<u8> = bytes[start..at].to_vec();
                bytes.splice(start..start, line.into_iter().chain([b'\n']));
            }
            _ => bytes.truncate(at),
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

#[test]
fn mutated_scenarios_never_panic_in_loading_or_any_nodes_check() {
    let dir = repo_root().join("launch-scripts/scenarios");
    let mut files: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    let texts: Vec<String> = files.iter().map(|p| std::fs::read_to_string(p).unwrap()).collect();
    let out_dir = std::env::temp_dir().join(format!("fracsim-fuzz-{}", std::process::id()));
    let out = format!("recorder.out={:?}", out_dir.join("x.mcap").display().to_string());
    let mut rng = seeded(0x5eed_f00d);
    let (mut loaded, mut checked_ok, mut panics) = (0u64, 0u64, Vec::new());
    let n = cases();
    for case in 0..n {
        let i = rng.below(texts.len());
        let text = mutate(&mut rng, &texts[i]);
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            Scenario::from_toml_str(&text, &files[i], std::slice::from_ref(&out))
                .map(|s| check_every_node(&s))
        }));
        match outcome {
            Err(_) => panics.push(format!("case {case} (from {}):\n{text}", files[i].display())),
            Ok(Ok(checked)) => {
                loaded += 1;
                checked_ok += u64::from(checked.is_ok());
            }
            Ok(Err(_)) => {}
        }
    }
    let _ = std::fs::remove_dir_all(&out_dir);
    eprintln!(
        "{n} mutated scenarios: {loaded} loaded, {checked_ok} passed every node's check, {} panics",
        panics.len()
    );
    assert!(panics.is_empty(), "{}", panics.iter().take(3).cloned().collect::<Vec<_>>().join("\n---\n"));
    // The mutator must not only produce garbage: some mutants load and run.
    assert!(loaded > n / 20, "only {loaded} of {n} mutants loaded: the mutator is too destructive");
}

/// Random bytes, and mutated encodings of a real message, through the CDR decoder of `M`.
fn fuzz_cdr<M>(rng: &mut Rng, n: u64) -> (u64, u64)
where
    M: serde::Serialize + serde::de::DeserializeOwned + Default,
{
    let valid = cdr_encoding::to_vec::<M, LittleEndian>(&M::default()).unwrap();
    let (mut decoded, mut panics) = (0, 0);
    for _ in 0..n {
        let bytes: Vec<u8> = if rng.below(2) == 0 {
            (0..rng.below(2 * valid.len() + 8)).map(|_| rng.next() as u8).collect()
        } else {
            let mut b = valid.clone();
            for _ in 0..=rng.below(4) {
                let at = rng.below(b.len());
                b[at] = rng.next() as u8;
            }
            b.truncate(rng.below(b.len() + 1).max(b.len() / 2));
            b
        };
        match catch_unwind(|| cdr_encoding::from_bytes::<M, LittleEndian>(&bytes).is_ok()) {
            Ok(ok) => decoded += u64::from(ok),
            Err(_) => panics += 1,
        }
    }
    (decoded, panics)
}

macro_rules! fuzz_every_type {
    ($($t:ty),*) => {
        fn fuzz_every_type(rng: &mut Rng, n: u64) -> Vec<(&'static str, u64, u64)> {
            let mut out = Vec::new();
            $({
                let (decoded, panics) = fuzz_cdr::<$t>(rng, n);
                out.push((<$t as fracsim_msgs::Message>::TOPIC, decoded, panics));
            })*
            out
        }
    };
}
fracsim_msgs::for_each_message_type!(fuzz_every_type);

#[test]
fn random_and_mutated_cdr_never_panics_in_any_message_types_decoder() {
    let mut rng = seeded(0xcd12_0bad);
    let n = cases();
    let results = fuzz_every_type(&mut rng, n);
    for (topic, decoded, panics) in &results {
        eprintln!("{topic}: {n} inputs, {decoded} decoded, {panics} panics");
    }
    assert_eq!(results.len(), fracsim_msgs::TOPICS.len());
    assert!(results.iter().all(|r| r.2 == 0), "a decoder panicked: {results:?}");
}
