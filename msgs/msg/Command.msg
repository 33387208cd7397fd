# Actuator forces (N). The mass-spring-damper uses u1; the quarter-car uses u1.
builtin_interfaces/Time stamp
uint64 seq
float64 u1
float64 u2
