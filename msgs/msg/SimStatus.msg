# Health of the sim node's fixed-rate loop, published at 10 Hz.
# overruns: ticks that started after their deadline; lateness_*: start lateness statistics (us);
# step_cost_us: mean cost of one model step over the last window; rtf: real-time factor;
# stale_inputs: ticks that reused an input older than one tick; dropped: samples dropped on
# the way to slow consumers (ROS 2, recorder); flags: bit 0 = command timeout (safe force applied),
# bit 1 = diverged, bit 2 = finished, bit 3 = failed (stopped on an error).
builtin_interfaces/Time stamp
uint64 seq
uint64 overruns
float64 lateness_p50_us
float64 lateness_p99_us
float64 lateness_max_us
float64 step_cost_us
float64 rtf
uint64 stale_inputs
uint64 dropped
uint32 flags
