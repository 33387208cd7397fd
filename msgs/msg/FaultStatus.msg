# What the sim's fault injection ([faults] in the scenario) has done since the run started,
# published with each SimStatus while faults are set. Per input: samples discarded by the
# dropout (an earlier one held), ticks applied from an earlier sample by the delay, ticks
# stuck, samples with noise added; for commands also ticks clamped by the saturation and
# ticks slowed by the rate limit; for the measured state ([faults.state], what the controller
# reads on <model>/measured_state) the same four as the inputs.
builtin_interfaces/Time stamp
uint64 seq
uint64 road_dropped
uint64 road_delayed
uint64 road_stuck
uint64 road_noisy
uint64 command_dropped
uint64 command_delayed
uint64 command_stuck
uint64 command_noisy
uint64 command_saturated
uint64 command_rate_limited
uint64 state_dropped
uint64 state_delayed
uint64 state_stuck
uint64 state_noisy
