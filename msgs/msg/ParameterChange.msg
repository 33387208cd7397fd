# A ROS 2 parameter change a node applied (a set_parameters request it accepted, or its value at
# start-up), stamped with the first tick computed with the new value.
# name: the parameter's name as `ros2 param` shows it, ASCII, zero-padded.
# value: the new value (a double: value[0]; a double array: value[0..count]).
builtin_interfaces/Time stamp
uint64 seq
uint8 NODE_ROAD=1
uint8 NODE_CONTROLLER=2
uint8 node
uint8[32] name
uint8 count
float64[16] value
