//! Why a simulation failed: the one error type of `core::sim`, in a module of its own so that
//! the integrators, signals and inputs need not import the catalogue (which the models import).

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
    /// An adaptive integrator needed a step below its floor (16 ulp of t): the problem is
    /// singular there, or too stiff for the method.
    #[error("the step size fell below its floor at t = {t_s} s")]
    StepSizeTooSmall {
        /// Time where the step collapsed.
        t_s: f64,
    },
    /// An adaptive integrator used up its step budget.
    #[error("the integrator exceeded its step budget at t = {t_s} s")]
    TooManySteps {
        /// Time reached.
        t_s: f64,
    },
    /// Solver or manoeuvre settings that cannot be used.
    #[error("{name}: {reason}")]
    InvalidSettings {
        /// The setting, e.g. `rtol` or `steering.speed_m_per_s`.
        name: String,
        /// What is wrong and what is allowed.
        reason: String,
    },
}
