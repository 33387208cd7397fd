//! Time integrators: RK4 with fractional terms (seed 000) and solvers for commensurate-order
//! systems D^γ x = f(x) (seed 002).
