# Half-car (4 DOF) state: body bounce y_c (m) at the centre of mass, pitch phi (rad),
# front/rear wheel displacements y1, y2 (m), their rates, body acceleration ddy_c (m/s^2),
# road inputs u1, u2 (m) and actuator forces f1, f2 (N).
builtin_interfaces/Time stamp
uint64 seq
float64 y_c
float64 phi
float64 y1
float64 y2
float64 dy_c
float64 dphi
float64 dy1
float64 dy2
float64 ddy_c
float64 u1
float64 u2
float64 f1
float64 f2
