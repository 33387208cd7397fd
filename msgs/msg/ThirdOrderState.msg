# Third-order parametric oscillator state: x, x', x''.
builtin_interfaces/Time stamp
uint64 seq
float64 x
float64 dx
float64 ddx
