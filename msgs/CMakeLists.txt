cmake_minimum_required(VERSION 3.8)
project(fracsim_msgs)

# ROS 2 interface package for fracsim's topics. Build it in a colcon workspace
# (`colcon build --packages-select fracsim_msgs`) to `ros2 topic echo` every fracsim topic.
# The Rust crate in this directory (Cargo.toml) is built by cargo and ignored by colcon.

find_package(ament_cmake REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(rosidl_default_generators REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/BagleyTorvikState.msg"
  "msg/Command.msg"
  "msg/DacOutput.msg"
  "msg/FaultStatus.msg"
  "msg/HalfCarState.msg"
  "msg/MsdState.msg"
  "msg/ParameterChange.msg"
  "msg/QuarterCarState.msg"
  "msg/Reference.msg"
  "msg/RoadInput.msg"
  "msg/SimStatus.msg"
  "msg/ThirdOrderState.msg"
  "msg/VdpState.msg"
  DEPENDENCIES builtin_interfaces
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
