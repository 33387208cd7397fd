//! Integration tests of fracsim-controller, one test binary: each former test file is a module.

mod cli;
mod controller_node;
mod parameters;
mod quarter_car_and_reference;
