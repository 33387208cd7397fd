# HIL output of the Van der Pol state as a 12-bit DAC (0-3.3 V) would see it.
# clipped counts samples clamped to the DAC range since start.
builtin_interfaces/Time stamp
uint64 seq
uint16 code_x
uint16 code_y
float64 volts_x
float64 volts_y
uint32 clipped
