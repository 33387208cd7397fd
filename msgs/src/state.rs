//! The state messages of the models: every field after `stamp` and `seq` is a float64 output of
//! the model, so the sim builds any model's message from its outputs by position
//! ([`StateMessage::from_fields`]) and a test checks the names against the model's.

use crate::{Message, Time};

/// A model's state message.
pub trait StateMessage: Message {
    /// The names of the fields after `stamp` and `seq`, in declaration order.
    const FIELDS: &'static [&'static str];
    /// The message of tick `seq` at `stamp` with `fields` in [`StateMessage::FIELDS`] order (a
    /// missing value is 0).
    fn from_fields(stamp: Time, seq: u64, fields: &[f64]) -> Self;
    /// Writes the fields, in [`StateMessage::FIELDS`] order, to `out[..FIELDS.len()]`.
    fn fields_into(&self, out: &mut [f64]);
}

/// [`StateMessage`] of a state message struct whose fields after `stamp` and `seq` are the
/// listed float64s (the struct literal makes the compiler check that the list is complete).
macro_rules! state_message_impls {
    ($t:ident, [$($field:ident),+ $(,)?]) => {
        impl $crate::StateMessage for $t {
            const FIELDS: &'static [&'static str] = &[$(stringify!($field)),+];
            fn from_fields(stamp: $crate::Time, seq: u64, fields: &[f64]) -> Self {
                let mut values = fields.iter().copied();
                Self { stamp, seq, $($field: values.next().unwrap_or(0.0)),+ }
            }
            fn fields_into(&self, out: &mut [f64]) {
                for (slot, value) in out.iter_mut().zip([$(self.$field),+]) {
                    *slot = value;
                }
            }
        }
    };
}
pub(crate) use state_message_impls;

#[cfg(test)]
mod tests {
    use crate::{HalfCarState, StateMessage, Time};

    #[test]
    fn fields_go_in_by_position_and_come_out_the_same() {
        let values: Vec<f64> = (1..=13).map(f64::from).collect();
        let m = HalfCarState::from_fields(Time::from_tick(3, 1_000_000), 3, &values);
        assert_eq!((m.seq, m.y_c, m.dy2, m.ddy_c, m.f2), (3, 1.0, 8.0, 9.0, 13.0));
        let mut out = [0.0; 13];
        m.fields_into(&mut out);
        assert_eq!(out.to_vec(), values);
        assert_eq!(HalfCarState::FIELDS.len(), 13);
    }
}
