//! The end of a run as the launcher prints it: the recording's summary, made with the scenario
//! exactly as the nodes ran it (every `--set`, the duration), one per file of a rotated
//! recording; the sample accounting per topic; where the logs are.

use std::path::{Path, PathBuf};

use fracsim_plot::summary::summarize;

use crate::launch::Launch;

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

/// Prints the summary of every file of `launch`'s recording on stdout. Returns whether the
/// recording holds the complete run asked for: it exists, every summary was made, none says
/// the run is incomplete (expected after a signal to the launcher: `interrupted`).
pub fn print_summaries(launch: &Launch, interrupted: bool) -> bool {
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
