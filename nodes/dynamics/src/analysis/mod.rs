//! Response analysis: step metrics, steady-state amplitudes, stability bounds, and seed 003's
//! amplitude–frequency equation.
