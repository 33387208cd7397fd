//! Claiming a DDS domain id that no other process on this host holds, so rigs (and tests run
//! in parallel processes) never share a domain by accident: one lock file per domain id in the
//! temp directory, locked (`File::try_lock`, an advisory lock the kernel drops when the process
//! ends, however it ends) and kept open for the life of the process.

use std::fs::{File, OpenOptions};
use std::path::PathBuf;
use std::sync::{Mutex, PoisonError};

use super::MAX_DOMAIN_ID;
use crate::TransportError;

/// Domain ids handed out by [`claim_domain`]: 1..=MAX_DOMAIN_ID (0, the ROS 2 default, stays for
/// real graphs).
pub const CLAIM_FIRST_DOMAIN: u16 = 1;

/// The lock files this process holds (their locks last as long as the files stay open).
static HELD: Mutex<Vec<File>> = Mutex::new(Vec::new());

/// The lock file of domain `id`.
pub fn domain_lock_path(id: u16) -> PathBuf {
    std::env::temp_dir().join(format!("fracsim-ros-domain-{id}.lock"))
}

/// A domain id in 1..=232 that no other process holds, now held by this one until it exits
/// (every call claims another). The search starts at a place derived from the pid, so
/// processes started together spread out.
pub fn claim_domain() -> Result<u16, TransportError> {
    let span = u32::from(MAX_DOMAIN_ID - CLAIM_FIRST_DOMAIN + 1);
    let start = std::process::id() % span;
    let mut held = HELD.lock().unwrap_or_else(PoisonError::into_inner);
    for i in 0..span {
        let id = CLAIM_FIRST_DOMAIN + u16::try_from((start + i) % span).unwrap_or(0);
        let Ok(file) = OpenOptions::new().create(true).truncate(false).write(true).open(domain_lock_path(id))
        else {
            continue;
        };
        if file.try_lock().is_ok() {
            held.push(file);
            return Ok(id);
        }
    }
    Err(TransportError::Open {
        topic: String::new(),
        what: "DDS domain claim",
        detail: format!("every domain id {CLAIM_FIRST_DOMAIN}..={MAX_DOMAIN_ID} is held by another process"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn claims_are_distinct_and_held_against_other_openers() {
        let a = claim_domain().unwrap();
        let b = claim_domain().unwrap();
        assert_ne!(a, b);
        assert!((CLAIM_FIRST_DOMAIN..=MAX_DOMAIN_ID).contains(&a));
        // Another open file description of the same lock file cannot take the lock.
        let other = OpenOptions::new().write(true).open(domain_lock_path(a)).unwrap();
        assert!(other.try_lock().is_err(), "domain {a} was not held");
    }
}
