//! A small tmpfs mounted for one test (a full disk, a read-only filesystem), unmounted and
//! removed when dropped. Mounting needs root (CAP_SYS_ADMIN); where it is not permitted the
//! test is skipped with the reason printed.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A tmpfs mounted on its own directory.
#[derive(Debug)]
pub struct Tmpfs {
    dir: PathBuf,
}

impl Tmpfs {
    /// Mounts a tmpfs with `options` (e.g. `size=16k`, `ro,size=16k`) on `dir` (created fresh);
    /// `None`, with the reason on stderr, where this process may not mount.
    pub fn mount(dir: &Path, options: &str) -> Option<Self> {
        let _ = Command::new("umount").arg(dir).output();
        let _ = std::fs::remove_dir_all(dir);
        if let Err(e) = std::fs::create_dir_all(dir) {
            eprintln!("skipped: cannot create {}: {e}", dir.display());
            return None;
        }
        let out = Command::new("mount").args(["-t", "tmpfs", "-o", options, "tmpfs"]).arg(dir).output();
        match out {
            Ok(out) if out.status.success() => Some(Self { dir: dir.to_path_buf() }),
            Ok(out) => {
                eprintln!(
                    "skipped: cannot mount a tmpfs (needs root): {}",
                    String::from_utf8_lossy(&out.stderr)
                );
                let _ = std::fs::remove_dir(dir);
                None
            }
            Err(e) => {
                eprintln!("skipped: no mount command: {e}");
                let _ = std::fs::remove_dir(dir);
                None
            }
        }
    }

    /// The mount point.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The names of what is on the filesystem now.
    pub fn entries(&self) -> Vec<String> {
        std::fs::read_dir(&self.dir)
            .map(|d| d.filter_map(Result::ok).map(|e| e.file_name().to_string_lossy().into_owned()).collect())
            .unwrap_or_default()
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.dir).output();
        let _ = std::fs::remove_dir(&self.dir);
    }
}
