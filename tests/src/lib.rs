//! Shared helpers for fracsim's end-to-end tests.
#![forbid(unsafe_code)]

/// Known per-field values for the ROS 2 interop tests (shared with tests/python/fracsim_dds.py).
pub mod ros2_pattern;

/// Running whole node graphs (the launcher and the `fracsim-*` binaries) from tests.
pub mod graph;

/// The live view (`fracsim-foxglove`) and its independent JavaScript client.
pub mod live_view;

/// A second subscriber on a graph run's iceoryx2 topics (what the nodes published).
pub mod iox_tap;

/// A tmpfs mounted for one test: a full disk, a read-only filesystem.
pub mod tmpfs;

/// Two network namespaces joined by a lossy, slow link: two hosts on one machine.
pub mod two_hosts;
