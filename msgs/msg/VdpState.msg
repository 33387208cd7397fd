# Fractional Van der Pol oscillator state x, y (dimensionless).
builtin_interfaces/Time stamp
uint64 seq
float64 x
float64 y
