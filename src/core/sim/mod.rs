//! The simulation core: integrators, signal metrics and the vehicle models.

pub mod analysis;
pub mod integrate;
pub mod manoeuvre;
pub mod models;
pub mod ode;
pub mod registry;
pub mod signal;
pub mod tyre;

pub use registry::{
    Model, ModelInfo, ParamInfo, ResponseInfo, ScenarioInfo, ScenarioRun, SettingInfo, SettingKind,
    SettingValue, SimError, Trace, VehicleDatum, find_model, models,
};
