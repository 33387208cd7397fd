//! Integration tests of fracsim-scenario, one test binary: each former test file is a module.

mod scenario_errors;
