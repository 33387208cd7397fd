//! The one list of the sim's models. Adding a model is: its file in `fracsim_dynamics::models`
//! (implementing [`fracsim_dynamics::models::Model`]), its state message in `fracsim_msgs`
//! (a [`fracsim_msgs::StateMessage`]), one line here, and a scenario. The list generates
//! [`crate::ModelKind`], the `[sim.<name>]` sections of [`crate::SimSection`] with their
//! validation, the state topic of the graph, and — through the same macro, in their crates —
//! the sim's plant and the plot's decoding.

/// Calls `$callback!` with every model as `(Variant, config_name, model type, state message
/// type, controlled state length or 0, "description")`, in `ModelKind` order. The config name is
/// the model's [`fracsim_dynamics::models::Model::NAME`] (a test checks it); the controlled state
/// length is the `N` of the message's [`fracsim_msgs::ControlledState`] for the models a
/// controller can drive (0 for the others).
#[macro_export]
macro_rules! for_each_model {
    ($callback:ident) => {
        $callback! {
            (HalfCar, half_car, ::fracsim_dynamics::models::HalfCar, ::fracsim_msgs::HalfCarState, 8,
                "Half-car, 4 DOF, fractional tyre damping (seed 000)."),
            (QuarterCar, quarter_car, ::fracsim_dynamics::models::QuarterCar, ::fracsim_msgs::QuarterCarState, 4,
                "Quarter-car, 2 DOF (one corner of the half-car)."),
            (Msd, msd, ::fracsim_dynamics::models::Msd, ::fracsim_msgs::MsdState, 2,
                "Mass–spring–damper (seed 001)."),
            (Vdp, vdp, ::fracsim_dynamics::models::Vdp, ::fracsim_msgs::VdpState, 0,
                "Fractional Van der Pol oscillator (seed 002), with its DAC output."),
            (ThirdOrder, third_order, ::fracsim_dynamics::models::ThirdOrder, ::fracsim_msgs::ThirdOrderState, 0,
                "Third-order parametric oscillator (seed 003)."),
            (BagleyTorvik, bagley_torvik, ::fracsim_dynamics::models::BagleyTorvik, ::fracsim_msgs::BagleyTorvikState, 0,
                "Bagley–Torvik oscillator m·ÿ + c·D^{3/2}y + k·y = F₀ sin ωt."),
        }
    };
}

/// [`crate::ModelKind`] and its per-model facts, from the list.
macro_rules! model_kind {
    ($(($kind:ident, $name:ident, $model:ty, $state:ty, $controlled:literal, $doc:literal)),+ $(,)?) => {
        /// The model the sim integrates (`sim.model`), one per entry of [`crate::for_each_model`].
        #[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
        #[serde(rename_all = "snake_case")]
        pub enum ModelKind {
            $(#[doc = $doc] $kind,)+
        }

        impl ModelKind {
            /// Every model, in list order.
            pub const ALL: &'static [ModelKind] = &[$(ModelKind::$kind),+];

            /// Vehicle models take road inputs.
            pub fn has_road(self) -> bool {
                match self { $(Self::$kind => <$model as ::fracsim_dynamics::models::Model>::HAS_ROAD,)+ }
            }

            /// Number of actuator inputs (command forces) the model takes.
            pub fn inputs(self) -> usize {
                match self { $(Self::$kind => <$model as ::fracsim_dynamics::models::Model>::INPUTS,)+ }
            }

            /// Configuration name (`sim.model`, the `[sim.<name>]` section).
            pub fn name(self) -> &'static str {
                match self { $(Self::$kind => stringify!($name),)+ }
            }

            /// The topic of the model's state message.
            pub fn state_topic(self) -> &'static str {
                match self { $(Self::$kind => <$state as ::fracsim_msgs::Message>::TOPIC,)+ }
            }
        }
    };
}
for_each_model!(model_kind);

impl Default for ModelKind {
    /// The half-car of seed 000.
    fn default() -> Self {
        Self::HalfCar
    }
}
