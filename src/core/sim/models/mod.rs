//! One module per vehicle model.

/// Paper 003: Formula-style EV cornering.
pub mod ev_cornering;
/// Papers 001 and 002: full car with a roll-resistant hydraulically interconnected suspension.
pub mod his_full_car;
/// Paper 004: hydro-pneumatic strut of a mining truck on a quarter car.
pub mod quarter_car_hp;
/// Paper 000: three-axle vehicle with (un)connected hydro-pneumatic struts.
pub mod three_axle_ihp;
