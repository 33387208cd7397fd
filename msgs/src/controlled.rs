//! The state fields a controller feeds back, per controllable model.

use crate::{HalfCarState, Message, MsdState, QuarterCarState};

/// A state message a controller feeds back: its `N` state fields x, in the order of the model's
/// state space (the order the gains K are designed in). The sim's state faults act on them.
pub trait ControlledState<const N: usize>: Message {
    /// x.
    fn x(&self) -> [f64; N];
    /// A copy with x replaced (the other fields kept).
    fn with_x(&self, x: [f64; N]) -> Self;
}

impl ControlledState<2> for MsdState {
    /// [y, ẏ].
    fn x(&self) -> [f64; 2] {
        [self.y, self.dy]
    }
    fn with_x(&self, [y, dy]: [f64; 2]) -> Self {
        Self { y, dy, ..*self }
    }
}

impl ControlledState<4> for QuarterCarState {
    /// [z_s, z_u, ż_s, ż_u].
    fn x(&self) -> [f64; 4] {
        [self.z_s, self.z_u, self.dz_s, self.dz_u]
    }
    fn with_x(&self, [z_s, z_u, dz_s, dz_u]: [f64; 4]) -> Self {
        Self { z_s, z_u, dz_s, dz_u, ..*self }
    }
}

impl ControlledState<8> for HalfCarState {
    /// [y_C, φ, y₁, y₂, ẏ_C, φ̇, ẏ₁, ẏ₂].
    fn x(&self) -> [f64; 8] {
        [self.y_c, self.phi, self.y1, self.y2, self.dy_c, self.dphi, self.dy1, self.dy2]
    }
    fn with_x(&self, [y_c, phi, y1, y2, dy_c, dphi, dy1, dy2]: [f64; 8]) -> Self {
        Self { y_c, phi, y1, y2, dy_c, dphi, dy1, dy2, ..*self }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_fields_round_trip_and_leave_the_rest() {
        let q = QuarterCarState {
            z_s: 1.0,
            z_u: 2.0,
            dz_s: 3.0,
            dz_u: 4.0,
            ddz_s: 5.0,
            u: 6.0,
            f: 7.0,
            ..Default::default()
        };
        assert_eq!(q.x(), [1.0, 2.0, 3.0, 4.0]);
        let m = q.with_x([-1.0, -2.0, -3.0, -4.0]);
        assert_eq!((m.z_s, m.dz_u, m.ddz_s, m.u, m.f), (-1.0, -4.0, 5.0, 6.0, 7.0));
        let h = HalfCarState { y_c: 1.0, dy2: 8.0, ddy_c: 9.0, f1: 10.0, ..Default::default() };
        let hm = h.with_x(h.x().map(|v| v * 2.0));
        assert_eq!((hm.y_c, hm.dy2, hm.ddy_c, hm.f1), (2.0, 16.0, 9.0, 10.0));
        let d = MsdState { y: 1.0, dy: 2.0, u: 3.0, r: 4.0, ..Default::default() };
        assert_eq!(d.with_x([5.0, 6.0]), MsdState { y: 5.0, dy: 6.0, ..d });
    }
}
