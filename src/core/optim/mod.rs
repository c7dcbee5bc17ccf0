//! Optimisation: a bounded gradient method, weighted-sum recommendations and Pareto fronts.

pub mod bounded;
pub mod pareto;

pub use bounded::{BoundedResult, minimize_box};
pub use pareto::non_dominated;
