//! One module per vehicle model.

pub mod ev_cornering;
