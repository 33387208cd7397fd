# Mass-spring-damper state: position y (m), velocity dy (m/s), applied force u (N), reference r (m).
builtin_interfaces/Time stamp
uint64 seq
float64 y
float64 dy
float64 u
float64 r
