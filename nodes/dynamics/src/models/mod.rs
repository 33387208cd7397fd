//! The papers' models: parameter structs with the papers' defaults, `validate()`, and a
//! one-tick-at-a-time `step`.

pub mod bagley_torvik;
pub mod dac;
pub mod half_car;
pub mod model;
pub mod msd;
pub mod quarter_car;
pub mod road;
mod staged_operator;
pub mod third_order;
pub mod vdp;

pub use bagley_torvik::{BagleyTorvik, BagleyTorvikParams};
pub use half_car::{HalfCar, HalfCarParams, HalfCarStateSpace};
pub use model::{BuildContext, FractionalMemory, Model, TickInputs, MAX_OUTPUTS};
pub use msd::{Msd, MsdParams};
pub use quarter_car::{QuarterCar, QuarterCarParams, QuarterCarStateSpace};
pub use road::{hermite, HarmonicRoad, RoadPoint};
pub use third_order::{ThirdOrder, ThirdOrderParams};
pub use vdp::{Vdp, VdpParams};
