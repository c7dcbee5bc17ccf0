//! One module per vehicle model.

pub mod ev_cornering;
pub mod his_full_car;
