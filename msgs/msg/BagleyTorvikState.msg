# Bagley-Torvik oscillator state (m y'' + c D^beta y + k y = f): position, velocity,
# acceleration (SI) and the forcing f (N).
builtin_interfaces/Time stamp
uint64 seq
float64 y
float64 dy
float64 ddy
float64 f
