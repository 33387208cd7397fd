//! The end of a run as the launcher prints it: the recording's summary, made with the scenario
//! exactly as the nodes ran it (every `--set`, the duration), one per file of a rotated
//! recording; the sample accounting per topic; where the logs are.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use fracsim_plot::accounting::{accounts, Accounting, SourceCounts};
use fracsim_plot::summary::summarize;
use fracsim_transport::report::NodeReport;

use crate::launch::Launch;

/// What the nodes' reports say of each topic they published: never sent (skipped), dropped
/// and decimated, by topic.
pub fn sources_of<'a>(reports: impl IntoIterator<Item = &'a NodeReport>) -> BTreeMap<String, SourceCounts> {
    let mut sources = BTreeMap::new();
    for r in reports {
        for t in &r.topics {
            sources.insert(
                t.topic.clone(),
                SourceCounts { not_sent: t.skipped, dropped: t.dropped, decimated: t.decimated },
            );
        }
    }
    sources
}

/// The files of the recording: `out` itself, or the files `<stem>_N.mcap` of its bag directory
/// `<stem>/` when the recorder rotated (`recorder.rotate_*`), in order.
pub fn recording_files(out: &Path) -> Vec<PathBuf> {
    if out.is_file() {
        return vec![out.to_path_buf()];
    }
    let bag = out.with_extension("");
    let stem = bag.file_name().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    let mut files: Vec<(u64, PathBuf)> = std::fs::read_dir(&bag)
        .map(|d| {
            d.flatten()
                .filter_map(|e| {
                    let name = e.file_name().to_string_lossy().to_string();
                    let n = name.strip_prefix(&format!("{stem}_"))?.strip_suffix(".mcap")?.parse().ok()?;
                    Some((n, e.path()))
                })
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    files.into_iter().map(|(_, p)| p).collect()
}

/// Prints the summary of every file of `launch`'s recording on stdout, with the accounting of
/// every per-tick topic against what the publishers reported (`sources`). Returns whether the
/// recording holds the complete run asked for: it exists, every summary was made, none says
/// the run is incomplete (expected after a signal to the launcher: `interrupted`).
pub fn print_summaries(launch: &Launch, interrupted: bool, sources: &BTreeMap<String, SourceCounts>) -> bool {
    let me = &launch.env.me;
    let files = recording_files(&launch.out);
    if files.is_empty() {
        eprintln!("{me}: no recording at {}", launch.out.display());
        return false;
    }
    if files.len() > 1 || files[0] != launch.out {
        println!();
        println!(
            "bag directory: {} (metadata.yaml and {} files)",
            launch.out.with_extension("").display(),
            files.len()
        );
    }
    let mut complete = true;
    for f in &files {
        println!();
        match summarize(f, Some(&launch.scenario)) {
            Ok(summary) => {
                print!("{summary}");
                // A rotated recording's parts hold part of the ticks each: the whole run's
                // accounting is its last file's only when it is the one file.
                if files.len() == 1 {
                    print!("{}", Accounting(&accounts(&summary, sources)));
                }
                complete &= summary.incomplete.is_none() || interrupted;
            }
            Err(e) => {
                eprintln!("{me}: cannot summarise {}: {e}", f.display());
                complete = false;
            }
        }
    }
    complete
}
