//! Design of experiments: the design space and Latin hypercube plans.

pub mod lhs;
pub mod space;

pub use lhs::{
    LhsCriterion, LhsSettings, Stall, centered_l2_discrepancy, extend_design, latin_hypercube,
    latin_hypercube_until_stall, max_abs_column_correlation, maximin_phi_p, min_pairwise_distance,
};
pub use space::{Dimension, MAX_LEVELS, Scale, ScaleKind, Space, SpaceError};
