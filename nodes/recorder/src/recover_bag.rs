//! `fracsim-recorder recover IN_DIR OUT_DIR`: a rotated recording's bag directory cut short
//! (the recorder killed while writing its last file, so that file has no summary and
//! `metadata.yaml` lists only the files closed before it) rewritten into a complete bag: every
//! `<stem>_N.mcap` of IN_DIR, in index order, goes through [`recover`] into OUT_DIR under its
//! own name, and OUT_DIR gets a `metadata.yaml` listing them all with the counts each
//! recovered file holds (rosbag2's version 9, as [`crate::rotation`] writes it).

use std::fmt;
use std::path::{Path, PathBuf};

use crate::recover::{recover, RecoverError, RecoveryReport};
use crate::rosbag2_metadata::{write_metadata_file, BagMetadata, BAG_METADATA_FILE};

/// What [`recover_bag`] did: one report per file, in order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagRecovery {
    /// OUT_DIR.
    pub output: PathBuf,
    /// Each file's recovery.
    pub files: Vec<RecoveryReport>,
}

impl BagRecovery {
    /// Messages in the recovered bag.
    pub fn messages(&self) -> u64 {
        self.files.iter().map(|f| f.bag.message_count()).sum()
    }
}

impl fmt::Display for BagRecovery {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for file in &self.files {
            write!(f, "{file}")?;
        }
        writeln!(
            f,
            "bag directory {}: {} lists {} files, {} messages",
            self.output.display(),
            BAG_METADATA_FILE,
            self.files.len(),
            self.messages()
        )
    }
}

/// The `.mcap` files of `dir`, ordered by the index `N` of `<stem>_N.mcap` (then by name).
fn bag_files(dir: &Path) -> Result<Vec<PathBuf>, RecoverError> {
    let entries =
        std::fs::read_dir(dir).map_err(|source| RecoverError::Input { path: dir.to_path_buf(), source })?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == "mcap"))
        .collect();
    let index = |p: &PathBuf| {
        let stem = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        stem.rsplit_once('_').and_then(|(_, n)| n.parse::<u64>().ok())
    };
    files.sort_by(|a, b| index(a).cmp(&index(b)).then_with(|| a.cmp(b)));
    if files.is_empty() {
        return Err(RecoverError::NotMcap {
            path: dir.to_path_buf(),
            detail: "a directory without .mcap files (not a bag directory)".into(),
        });
    }
    Ok(files)
}

/// Recovers every file of the bag directory `input` into the directory `output` (created; an
/// existing non-empty one is replaced file by file only with `force`) and writes its
/// `metadata.yaml`.
pub fn recover_bag(input: &Path, output: &Path, force: bool) -> Result<BagRecovery, RecoverError> {
    let files = bag_files(input)?;
    let same = std::fs::canonicalize(input)
        .ok()
        .zip(std::fs::canonicalize(output).ok())
        .is_some_and(|(a, b)| a == b);
    if same {
        return Err(RecoverError::SameFile { path: output.to_path_buf() });
    }
    let non_empty = std::fs::read_dir(output).is_ok_and(|mut d| d.next().is_some());
    if output.exists() && (!output.is_dir() || (non_empty && !force)) {
        return Err(RecoverError::OutputExists { path: output.to_path_buf() });
    }
    let write_err =
        |e: std::io::Error| RecoverError::Write { path: output.to_path_buf(), detail: e.to_string() };
    std::fs::create_dir_all(output).map_err(write_err)?;
    let mut reports = Vec::with_capacity(files.len());
    for file in &files {
        let name = file.file_name().map(PathBuf::from).unwrap_or_default();
        reports.push(recover(file, &output.join(name), force)?);
    }
    let bags: Vec<BagMetadata> = reports.iter().map(|r| r.bag.clone()).collect();
    write_metadata_file(output, &bags).map_err(write_err)?;
    Ok(BagRecovery { output: output.to_path_buf(), files: reports })
}
