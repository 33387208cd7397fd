//! Integration tests of fracsim-sweep, one test binary: each former test file is a module.

mod cli;
mod third_order_numeric;
mod third_order_trends;
