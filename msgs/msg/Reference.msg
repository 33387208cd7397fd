# Reference position r (m) for the mass-spring-damper.
builtin_interfaces/Time stamp
uint64 seq
float64 r
