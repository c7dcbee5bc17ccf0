//! One module per vehicle model, and the list that registers them.

use std::sync::LazyLock;

use super::registry::Model;

/// Declares each model's module and registers its model, in the catalogue's order.
macro_rules! register {
    ($( $(#[$doc:meta])* $module:ident :: $model:ident ),+ $(,)?) => {
        $( $(#[$doc])* pub mod $module; )+

        /// All built-in models, in the catalogue's order.
        pub fn all() -> &'static [&'static dyn Model] {
            static MODELS: LazyLock<Vec<&'static dyn Model>> = LazyLock::new(|| {
                vec![$( Box::leak(Box::new($module::$model::new())) as &'static dyn Model ),+]
            });
            &MODELS
        }
    };
}

/// Helpers the models' tests share (a run's responses read by name).
#[cfg(test)]
pub(crate) mod testing;

// Registering a model is one line here (its module, then its type).
register! {
    /// Paper 003: Formula-style EV cornering.
    ev_cornering::EvCornering,
    /// Paper 004: hydro-pneumatic strut of a mining truck on a quarter car.
    quarter_car_hp::QuarterCarHp,
    /// Paper 000: three-axle vehicle with (un)connected hydro-pneumatic struts.
    three_axle_ihp::ThreeAxleIhp,
    /// Papers 001 and 002: full car with a roll-resistant hydraulically interconnected suspension.
    his_full_car::HisFullCar,
    /// The template: a linear quarter car over a road step, with its analytic solution.
    linear_quarter_car::LinearQuarterCar,
}

/// The built-in model with this name.
pub fn find(name: &str) -> Option<&'static dyn Model> {
    all().iter().copied().find(|m| m.info().name == name)
}
