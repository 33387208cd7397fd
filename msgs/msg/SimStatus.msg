# Health of the sim node's fixed-rate loop, published at 10 Hz (sim.status_rate_hz) and once more
# as the final status of a run. One status per seq, except that a run stopped right after a
# periodic status sends its final status with that same seq (the later one is the final).
# overruns: ticks that started after their deadline; lateness_*: start lateness statistics (us);
# step_cost_us: mean cost of one model step over the last window; rtf: real-time factor;
# stale_inputs: ticks at which some input's own sample had not arrived (it was held);
# dropped: samples the sim's publishers dropped on the way to slow consumers (ROS 2, recorder),
# all topics; per topic in dropped_state, _measured_state, _dac, _status (earlier statuses),
# _fault_status and _clock (their sum is dropped);
# flags: the FLAG_* bits below; DIVERGED, FINISHED, FAILED and STOPPED mark the final status.
# Per input topic (road, command, reference; all 0 for an input the graph does not have), over
# the run so far, in ticks: <input>_age_p50 / _p99 / _max: age of the sample applied, i.e. the
# tick it was due for minus its seq (0 = its own sample; a sample from the future is never
# applied, so never negative); <input>_held: ticks whose own sample had not arrived, so the
# newest earlier one was held (zero-order hold); <input>_late: samples that arrived after their
# tick; <input>_lost: times the input went silent for sim.input_lost_ms; <input>_resumed: times it
# came back. The road sample due for step k -> k+1 is road k+1; the command and reference, k.
# The safe force was applied: no command for sim.command_timeout_ms.
uint32 FLAG_COMMAND_TIMEOUT=1
# A state left sim.state_bound (final).
uint32 FLAG_DIVERGED=2
# The last tick was reached (final).
uint32 FLAG_FINISHED=4
# Stopped on an error (final).
uint32 FLAG_FAILED=8
# An input's own sample had not arrived at some tick: the newest earlier one was held.
uint32 FLAG_INPUT_HELD=16
# An input went silent for sim.input_lost_ms at some point.
uint32 FLAG_INPUT_LOST=32
# Stopped by a signal before the last tick: the run is incomplete (final).
uint32 FLAG_STOPPED=64
# The loop missed more deadlines than sim.max_overrun_fraction / sim.max_lateness_ms allow
# (with sim.overload = "fail" the run stopped there: FAILED is set too).
uint32 FLAG_OVERLOADED=128
# An input's own sample was missing at more ticks than sim.max_held_fraction allows (with
# sim.overload = "fail" the run stopped there: FAILED is set too).
uint32 FLAG_INPUT_STARVED=256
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
int64 road_age_p50
int64 road_age_p99
int64 road_age_max
uint64 road_held
uint64 road_late
uint64 road_lost
uint64 road_resumed
int64 command_age_p50
int64 command_age_p99
int64 command_age_max
uint64 command_held
uint64 command_late
uint64 command_lost
uint64 command_resumed
int64 reference_age_p50
int64 reference_age_p99
int64 reference_age_max
uint64 reference_held
uint64 reference_late
uint64 reference_lost
uint64 reference_resumed
uint64 dropped_state
uint64 dropped_measured_state
uint64 dropped_dac
uint64 dropped_status
uint64 dropped_fault_status
uint64 dropped_clock
