//! One module per vehicle model.

pub mod ev_cornering;
pub mod three_axle_ihp;
