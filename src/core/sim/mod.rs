//! The simulation core: integrators, signal metrics and the vehicle models.

pub mod analysis;
pub mod integrate;
/// ISO 2631-1 frequency weightings (analytic and digital) and ride metrics.
pub mod iso2631;
pub mod manoeuvre;
pub mod models;
pub mod ode;
pub mod registry;
/// ISO 8608 random roads and deterministic road profiles.
pub mod road;
pub mod signal;
pub mod tyre;

pub use registry::{
    Model, ModelInfo, ParamInfo, ResponseInfo, ScenarioInfo, ScenarioRun, Series, SettingInfo,
    SettingKind, SettingValue, SimError, Trace, VehicleDatum, find_model, models,
};
