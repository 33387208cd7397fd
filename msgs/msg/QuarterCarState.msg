# Quarter-car (2 DOF) state: sprung z_s and unsprung z_u displacement (m), rates (m/s),
# sprung acceleration ddz_s (m/s^2), road input u (m), actuator force f (N).
builtin_interfaces/Time stamp
uint64 seq
float64 z_s
float64 z_u
float64 dz_s
float64 dz_u
float64 ddz_s
float64 u
float64 f
