//! The model catalogue: what each built-in model takes and returns.

use crate::core::score::Objectives;

/// A design parameter of a model.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamInfo {
    /// Name with its unit, e.g. `front_spring_stiffness_n_per_m`.
    pub name: &'static str,
    /// Unit symbol, e.g. `N/m`.
    pub unit: &'static str,
    /// What it is.
    pub description: &'static str,
    /// Default lower bound (from the model's paper).
    pub default_low: f64,
    /// Default upper bound (from the model's paper).
    pub default_high: f64,
    /// Value used when the parameter is not varied: the paper's baseline.
    pub nominal: f64,
    /// Smallest value the model accepts as a bound.
    pub min_allowed: f64,
    /// Largest value the model accepts as a bound.
    pub max_allowed: f64,
}

/// A vehicle or scenario datum with its default, overridable per job.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleDatum {
    /// Name with its unit.
    pub name: &'static str,
    /// Unit symbol.
    pub unit: &'static str,
    /// What it is and where the default comes from.
    pub description: &'static str,
    /// Default value.
    pub default: f64,
    /// Smallest accepted value.
    pub min_allowed: f64,
    /// Largest accepted value.
    pub max_allowed: f64,
}

/// A raw response a model returns.
#[derive(Debug, Clone, PartialEq)]
pub struct ResponseInfo {
    /// Name, e.g. `roll_angle_rms`.
    pub name: &'static str,
    /// Unit symbol.
    pub unit: &'static str,
    /// What it is.
    pub description: &'static str,
}

/// Everything a client needs to set up a job on a model.
#[derive(Debug, Clone)]
pub struct ModelInfo {
    /// Identifier used in jobs, e.g. `ev-cornering`.
    pub name: &'static str,
    /// One-line title.
    pub title: &'static str,
    /// The paper it comes from.
    pub source: &'static str,
    /// Design parameters, in the order `evaluate` takes them.
    pub parameters: Vec<ParamInfo>,
    /// Vehicle and scenario data, in the order `evaluate` takes them.
    pub vehicle: Vec<VehicleDatum>,
    /// Responses, in the order `evaluate` returns them.
    pub responses: Vec<ResponseInfo>,
    /// The paper's handling and comfort objectives.
    pub default_objectives: Objectives,
}

/// Why a simulation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// Wrong number of parameters or vehicle data.
    #[error("expected {expected} {what}, got {got}")]
    Arity {
        /// `parameters` or `vehicle data`.
        what: &'static str,
        /// Expected count.
        expected: usize,
        /// Given count.
        got: usize,
    },
    /// An input outside what the model accepts.
    #[error("{name} = {value} is outside [{min}, {max}]")]
    OutOfRange {
        /// Input name.
        name: String,
        /// Given value.
        value: f64,
        /// Smallest accepted.
        min: f64,
        /// Largest accepted.
        max: f64,
    },
    /// The solution blew up.
    #[error("the simulation diverged at t = {t_s} s")]
    Diverged {
        /// Time of the first non-finite state.
        t_s: f64,
    },
    /// An input that no range describes (a too-low sample rate, an unsorted road table), with
    /// the reason.
    #[error("{name}: {reason}")]
    InvalidInput {
        /// Input name, e.g. `sample_rate_hz` or `road.x_m`.
        name: String,
        /// What is wrong and what is accepted.
        reason: String,
    },
}

/// A simulation model.
pub trait Model: Send + Sync {
    /// The catalogue entry.
    fn info(&self) -> &ModelInfo;
    /// Runs one simulation: `params` and `vehicle` in the order of `info()`; returns the
    /// responses in the order of `info().responses`.
    fn evaluate(&self, params: &[f64], vehicle: &[f64]) -> Result<Vec<f64>, SimError>;
}

/// Checks arity and ranges of a model's inputs.
pub fn check_inputs(info: &ModelInfo, params: &[f64], vehicle: &[f64]) -> Result<(), SimError> {
    if params.len() != info.parameters.len() {
        return Err(SimError::Arity {
            what: "parameters",
            expected: info.parameters.len(),
            got: params.len(),
        });
    }
    if vehicle.len() != info.vehicle.len() {
        return Err(SimError::Arity {
            what: "vehicle data",
            expected: info.vehicle.len(),
            got: vehicle.len(),
        });
    }
    let ranges = info
        .parameters
        .iter()
        .map(|p| (p.name, p.min_allowed, p.max_allowed))
        .chain(
            info.vehicle
                .iter()
                .map(|v| (v.name, v.min_allowed, v.max_allowed)),
        );
    for ((name, min, max), &value) in ranges.zip(params.iter().chain(vehicle)) {
        if !(value.is_finite() && value >= min && value <= max) {
            return Err(SimError::OutOfRange {
                name: name.to_string(),
                value,
                min,
                max,
            });
        }
    }
    Ok(())
}

/// All built-in models.
pub fn models() -> &'static [&'static dyn Model] {
    use std::sync::LazyLock;
    static MODELS: LazyLock<Vec<&'static dyn Model>> = LazyLock::new(|| {
        let ev: &'static super::models::ev_cornering::EvCornering =
            Box::leak(Box::new(super::models::ev_cornering::EvCornering::new()));
        vec![ev]
    });
    &MODELS
}

/// The built-in model with this name.
pub fn find_model(name: &str) -> Option<&'static dyn Model> {
    models().iter().copied().find(|m| m.info().name == name)
}
