//! Integration tests of fracsim-msgs, one test binary: each former test file is a module.

mod support;

mod cdr_round_trip;
mod idl_matches_structs;
