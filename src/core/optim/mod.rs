//! Optimisation: bounded gradient and quasi-Newton methods, weighted-sum recommendations and
//! Pareto fronts.

pub mod bounded;
pub mod lbfgsb;
pub mod pareto;

pub use bounded::{BoundedResult, minimize_box};
pub use lbfgsb::{LbfgsbSettings, LineSearch, minimize_lbfgsb};
pub use pareto::non_dominated;
