//! Design of experiments: the design space and Latin hypercube plans.

pub mod lhs;
pub mod space;

pub use lhs::{LhsCriterion, LhsSettings, latin_hypercube, maximin_phi_p, min_pairwise_distance};
pub use space::{Dimension, MAX_LEVELS, Scale, Space, SpaceError};
