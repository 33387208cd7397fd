//! Road inputs for the vehicle models, as pure functions of time: the ISO 8608 random road, a
//! single (1 − cos) bump and a step, all behind the [`RoadProfile`] trait, which gives both
//! wheels' displacements and rates ([`RoadSample`]: u₁, u₂, du₁, du₂) with the rear wheel
//! delayed by wheelbase / speed. Seed 000's harmonic road (`models::road::HarmonicRoad`) is meant
//! to implement the same trait.

pub mod bump;
pub mod iso8608;
pub mod iso8608_ticker;
pub mod profile;
pub mod step;

pub use bump::{BumpParams, BumpRoad};
pub use iso8608::{Harmonic, Iso8608Params, Iso8608Road, RoadClass, SplitMix64};
pub use iso8608_ticker::Iso8608Ticker;
pub use profile::{RoadProfile, RoadSample};
pub use step::{StepParams, StepRoad};
