//! Integration tests of fracsim-road, one test binary: each former test file is a module.

mod iox_publisher_gone;
mod road_node;
