//! Shared helpers for fracsim's end-to-end tests.
#![forbid(unsafe_code)]
