//! One module per vehicle model.

/// Paper 003: Formula-style EV cornering.
pub mod ev_cornering;
/// Paper 004: hydro-pneumatic strut of a mining truck on a quarter car.
pub mod quarter_car_hp;
