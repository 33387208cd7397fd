# Road displacements under the front (u1) and rear (u2) wheels and their rates.
builtin_interfaces/Time stamp
uint64 seq
float64 u1
float64 u2
float64 du1
float64 du2
