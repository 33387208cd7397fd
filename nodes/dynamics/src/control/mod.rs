//! Control design: controllability, Ackermann pole placement, reference scaling, LQR, PID.
