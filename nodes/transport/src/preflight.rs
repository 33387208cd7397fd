//! What a node's `--check` asks of its transports and files before anything runs: the checks
//! that opening them would make, without opening a port or leaving a file behind.

use std::fs::OpenOptions;
use std::io;
use std::path::Path;

use crate::config::{TransportConfig, TransportKind};
use crate::ros2::domain_id_of;
use crate::TransportError;

/// Where iceoryx2 keeps its shared memory on Linux.
pub const IOX_SHM_DIR: &str = "/dev/shm";

/// Checks `config` as [`crate::ports::Transports::open_node`] would, opening nothing: every
/// setting ([`TransportConfig::validate`]), the DDS domain when ros2 is selected (the
/// configured one or `ROS_DOMAIN_ID`, which must be an integer in 0..=232), and a writable
/// [`IOX_SHM_DIR`] when iceoryx2 is selected.
pub fn check_transports(config: &TransportConfig) -> Result<(), TransportError> {
    config.validate()?;
    if config.uses(TransportKind::Ros2) {
        domain_id_of(&config.ros2)?;
    }
    if config.uses(TransportKind::Iceoryx2) {
        probe_writable(Path::new(IOX_SHM_DIR)).map_err(|e| TransportError::Open {
            topic: IOX_SHM_DIR.to_string(),
            what: "iceoryx2 shared memory",
            detail: e.to_string(),
        })?;
    }
    Ok(())
}

/// Whether a file can be created in the directory `dir`: creates a hidden probe file there and
/// removes it. The error is the OS's (e.g. "Read-only file system", "Permission denied", "No
/// such file or directory"), which a permission-bit test would miss for root or a read-only
/// mount.
pub fn probe_writable(dir: &Path) -> io::Result<()> {
    let probe = dir.join(format!(".fracsim-check-{}", std::process::id()));
    OpenOptions::new().write(true).create_new(true).open(&probe)?;
    std::fs::remove_file(&probe)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_writable_directory_passes_and_keeps_no_probe() {
        let dir = std::env::temp_dir().join(format!("fracsim-probe-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        probe_writable(&dir).unwrap();
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "the probe file was left behind");
        std::fs::remove_dir(&dir).unwrap();
    }

    #[test]
    fn a_missing_directory_is_named_by_the_os_error() {
        let e = probe_writable(Path::new("/nonexistent-fracsim-dir")).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::NotFound);
    }

    #[test]
    fn ros2_domain_comes_from_the_config_before_the_environment() {
        let mut c = TransportConfig::with_transports(&[TransportKind::Ros2]);
        c.ros2.domain_id = Some(7);
        // With a domain in the config, ROS_DOMAIN_ID is not consulted (it may be anything).
        check_transports(&c).unwrap();
        c.ros2.domain_id = Some(233);
        let e = check_transports(&c).unwrap_err().to_string();
        assert!(e.contains("transport.ros2.domain_id"), "{e}");
    }
}
