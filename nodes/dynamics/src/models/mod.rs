//! The papers' models: parameter structs with the papers' defaults, `validate()`, and a
//! one-tick-at-a-time `step`.

pub mod half_car;
pub mod quarter_car;
pub mod road;
mod staged_operator;
pub mod third_order;

pub use half_car::{HalfCar, HalfCarParams, HalfCarStateSpace};
pub use quarter_car::{QuarterCar, QuarterCarParams, QuarterCarStateSpace};
pub use road::{hermite, HarmonicRoad, RoadPoint};
pub use third_order::{ThirdOrder, ThirdOrderParams};
