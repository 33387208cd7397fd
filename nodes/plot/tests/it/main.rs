//! Integration tests of fracsim-plot, one test binary: each former test file is a module.

mod scenarios;
