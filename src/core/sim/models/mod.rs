//! One module per vehicle model, and the list that registers them.

use std::sync::LazyLock;

use super::registry::Model;

/// Paper 003: Formula-style EV cornering.
pub mod ev_cornering;
/// Papers 001 and 002: full car with a roll-resistant hydraulically interconnected suspension.
pub mod his_full_car;
/// Paper 004: hydro-pneumatic strut of a mining truck on a quarter car.
pub mod quarter_car_hp;
/// Paper 000: three-axle vehicle with (un)connected hydro-pneumatic struts.
pub mod three_axle_ihp;

/// All built-in models, in the catalogue's order: registering a model is one line here.
pub fn all() -> &'static [&'static dyn Model] {
    static MODELS: LazyLock<Vec<&'static dyn Model>> = LazyLock::new(|| {
        vec![
            Box::leak(Box::new(ev_cornering::EvCornering::new())),
            Box::leak(Box::new(quarter_car_hp::QuarterCarHp::new())),
            Box::leak(Box::new(three_axle_ihp::ThreeAxleIhp::new())),
            Box::leak(Box::new(his_full_car::HisFullCar::new())),
        ]
    });
    &MODELS
}

/// The built-in model with this name.
pub fn find(name: &str) -> Option<&'static dyn Model> {
    all().iter().copied().find(|m| m.info().name == name)
}
