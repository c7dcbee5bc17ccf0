//! The simulation core: integrators, signal metrics and the vehicle models.

pub mod analysis;
/// Why a simulation failed.
pub mod error;
/// A model's inputs and outputs declared once as typed, named structs.
pub mod inputs;
pub mod integrate;
/// ISO 2631-1 frequency weightings (analytic and digital) and ride metrics.
pub mod iso2631;
/// Exact discretisation of small linear systems under harmonic forcing.
pub mod linear;
pub mod manoeuvre;
pub mod models;
/// `x^κ` for a gas law's fixed exponent, within round-off of `powf` at a fraction of its cost.
pub mod polytrope;
pub mod registry;
/// ISO 8608 random roads and deterministic road profiles.
pub mod road;
pub mod signal;
/// The valid ranges of a model's states and the named warnings of a run that left one.
pub mod states;
pub mod tyre;

pub use error::SimError;
pub use models::{all as models, find as find_model};
pub use registry::{
    Model, ModelInfo, ParamInfo, ResponseInfo, ScenarioInfo, ScenarioRun, Series, SettingInfo,
    SettingKind, SettingValue, Trace, VehicleDatum,
};
pub use states::StateWarning;
