//! fracsim transport: ports over iceoryx2, ROS 2 and crossbeam, and the fixed-rate clock.
