//! The model catalogue: what each built-in model takes and returns.

use super::error::SimError;
use super::states::{self, StateRange};
// Declared beside the ranges; re-exported where the models and the runner import it.
pub use super::states::StateWarning;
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

/// What a scenario setting takes: a number in a range, or one of named options.
#[derive(Debug, Clone, PartialEq)]
pub enum SettingKind {
    /// A number.
    Number {
        /// Default value.
        default: f64,
        /// Smallest accepted value.
        min_allowed: f64,
        /// Largest accepted value.
        max_allowed: f64,
    },
    /// One of a fixed list of options (e.g. a road class or a load case).
    Choice {
        /// The options, in order; a [`SettingValue::Choice`] is an index into them.
        options: Vec<&'static str>,
        /// Index of the default option.
        default: usize,
    },
    /// A curve given by the user, `y(x)` at strictly increasing `x`, linear between points
    /// (a measured road profile, a steering-angle time series).
    Series {
        /// Name and unit of the abscissa, e.g. `("distance", "m")` or `("time", "s")`.
        x: (&'static str, &'static str),
        /// Name and unit of the values, e.g. `("height", "m")`.
        y: (&'static str, &'static str),
        /// Smallest and largest accepted abscissa.
        x_allowed: (f64, f64),
        /// Smallest and largest accepted value.
        y_allowed: (f64, f64),
        /// Most points (at least 2 are needed).
        max_points: usize,
        /// The curve used when the job gives none.
        default: (&'static [f64], &'static [f64]),
    },
}

/// A curve `y(x)`: the value of a [`SettingKind::Series`] setting.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Abscissae, strictly increasing.
    pub x: Vec<f64>,
    /// Values, one per abscissa.
    pub y: Vec<f64>,
}

impl Series {
    /// Why these points are not a curve within the allowed ranges (`None`: they are): fewer
    /// than two or more than `max_points`, lengths that differ, a non-finite number, an
    /// abscissa not above the one before, or a number outside its range. The message names
    /// the index, e.g. `x[3]`.
    pub fn problem(
        x: &[f64],
        y: &[f64],
        x_allowed: (f64, f64),
        y_allowed: (f64, f64),
        max_points: usize,
    ) -> Option<(String, String)> {
        if x.len() != y.len() {
            return Some((
                "y".into(),
                format!("has {} values for {} abscissae", y.len(), x.len()),
            ));
        }
        if x.len() < 2 || x.len() > max_points {
            return Some((
                "x".into(),
                format!("has {} points; from 2 to {max_points}", x.len()),
            ));
        }
        for (name, values, (lo, hi)) in [("x", x, x_allowed), ("y", y, y_allowed)] {
            for (i, v) in values.iter().enumerate() {
                if !v.is_finite() || *v < lo || *v > hi {
                    return Some((
                        format!("{name}[{i}]"),
                        format!("{v} is outside the allowed range [{lo}, {hi}]"),
                    ));
                }
            }
        }
        for i in 1..x.len() {
            if x[i] <= x[i - 1] {
                return Some((
                    format!("x[{i}]"),
                    format!("{} is not above x[{}] = {}", x[i], i - 1, x[i - 1]),
                ));
            }
        }
        None
    }

    /// The value at `x`, linear between points and held at the end values outside them.
    pub fn at(&self, x: f64) -> f64 {
        let n = self.x.len();
        if x <= self.x[0] {
            return self.y[0];
        }
        if x >= self.x[n - 1] {
            return self.y[n - 1];
        }
        let j = self.x.partition_point(|&xi| xi <= x);
        let (x0, x1, y0, y1) = (self.x[j - 1], self.x[j], self.y[j - 1], self.y[j]);
        y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    }
}

/// A setting of a scenario: speed, road class, load case, configuration...
#[derive(Debug, Clone, PartialEq)]
pub struct SettingInfo {
    /// Name with its unit where it has one, e.g. `speed_m_per_s`.
    pub name: &'static str,
    /// Unit symbol (empty for a choice).
    pub unit: &'static str,
    /// What it is and where the default comes from.
    pub description: &'static str,
    /// Number or choice, with the default.
    pub kind: SettingKind,
}

/// The value of one scenario setting.
#[derive(Debug, Clone, PartialEq)]
pub enum SettingValue {
    /// A number setting's value.
    Number(f64),
    /// Index of the chosen option of a choice setting.
    Choice(usize),
    /// A series setting's curve.
    Series(Series),
}

impl SettingValue {
    /// The number (a choice reads as its index, a series as NaN).
    pub fn number(&self) -> f64 {
        match self {
            Self::Number(v) => *v,
            Self::Choice(i) => *i as f64,
            Self::Series(_) => f64::NAN,
        }
    }

    /// The option index (a number reads as its rounded value, a series as 0).
    pub fn choice(&self) -> usize {
        match self {
            Self::Choice(i) => *i,
            Self::Number(v) => v.max(0.0).round() as usize,
            Self::Series(_) => 0,
        }
    }

    /// The curve of a series setting (`None` for a number or a choice).
    pub fn series(&self) -> Option<&Series> {
        match self {
            Self::Series(s) => Some(s),
            _ => None,
        }
    }
}

/// A scenario of a model: a manoeuvre or road input, its settings, and the responses it yields.
#[derive(Debug, Clone)]
pub struct ScenarioInfo {
    /// Identifier used in jobs, e.g. `road-step`.
    pub name: &'static str,
    /// What is simulated.
    pub description: &'static str,
    /// Settings, in the order [`ScenarioRun::settings`] holds them.
    pub settings: Vec<SettingInfo>,
    /// Responses, in the order the model returns them for this scenario.
    pub responses: Vec<ResponseInfo>,
    /// The paper's handling and comfort objectives for this scenario.
    pub default_objectives: Objectives,
}

/// A scenario chosen for a run, with a value for each of its settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioRun {
    /// Index into [`ModelInfo::scenarios`].
    pub scenario: usize,
    /// One value per setting of that scenario, in its order.
    pub settings: Vec<SettingValue>,
}

/// A time series or curve from a run (e.g. a force-displacement loop), for plots.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// Name, e.g. `rod_force_vs_displacement`.
    pub name: String,
    /// Name and unit of the abscissa, e.g. `displacement [m]`.
    pub x_label: String,
    /// Name and unit of the ordinate, e.g. `rod force [N]`.
    pub y_label: String,
    /// Abscissa values.
    pub x: Vec<f64>,
    /// Ordinate values, as many as `x`.
    pub y: Vec<f64>,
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
    /// Scenarios (at least one); the first is the default.
    pub scenarios: Vec<ScenarioInfo>,
}

impl ModelInfo {
    /// The error of a run whose scenario `index` is not in this catalogue.
    pub fn unknown_scenario(&self, index: usize) -> SimError {
        SimError::OutOfRange {
            name: "scenario".into(),
            value: index as f64,
            min: 0.0,
            max: self.scenarios.len().saturating_sub(1) as f64,
        }
    }

    /// The value of the response `name` among a run's `responses` (in the order of its
    /// scenario's catalogue); `None` when the scenario has no such response.
    pub fn response_value(&self, run: &ScenarioRun, responses: &[f64], name: &str) -> Option<f64> {
        self.scenarios
            .get(run.scenario)?
            .responses
            .iter()
            .position(|r| r.name == name)
            .and_then(|i| responses.get(i).copied())
    }

    /// Sets the setting `name` of `run`'s scenario to `value`, by name rather than position;
    /// an error naming the setting when the scenario has none of that name.
    pub fn set_setting(
        &self,
        run: &mut ScenarioRun,
        name: &str,
        value: SettingValue,
    ) -> Result<(), SimError> {
        let scenario = self
            .scenarios
            .get(run.scenario)
            .ok_or_else(|| self.unknown_scenario(run.scenario))?;
        let slot = scenario
            .settings
            .iter()
            .position(|s| s.name == name)
            .and_then(|i| run.settings.get_mut(i))
            .ok_or_else(|| SimError::InvalidSettings {
                name: name.into(),
                reason: format!("scenario `{}` has no such setting", scenario.name),
            })?;
        *slot = value;
        Ok(())
    }

    /// The scenario with this name and its index.
    pub fn scenario(&self, name: &str) -> Option<(usize, &ScenarioInfo)> {
        self.scenarios
            .iter()
            .enumerate()
            .find(|(_, s)| s.name == name)
    }

    /// The default scenario (the first).
    pub fn default_scenario(&self) -> &ScenarioInfo {
        &self.scenarios[0]
    }

    /// Scenario `index` with every setting at its default.
    pub fn default_run(&self, index: usize) -> ScenarioRun {
        ScenarioRun {
            scenario: index,
            settings: self.scenarios[index]
                .settings
                .iter()
                .map(|s| match &s.kind {
                    SettingKind::Number { default, .. } => SettingValue::Number(*default),
                    SettingKind::Choice { default, .. } => SettingValue::Choice(*default),
                    SettingKind::Series { default, .. } => SettingValue::Series(Series {
                        x: default.0.to_vec(),
                        y: default.1.to_vec(),
                    }),
                })
                .collect(),
        }
    }
}

/// A simulation model.
pub trait Model: Send + Sync {
    /// The catalogue entry.
    fn info(&self) -> &ModelInfo;

    /// Runs one simulation of a scenario: `params` and `vehicle` in the order of `info()`;
    /// returns the responses in the order of that scenario's `responses`.
    fn simulate(
        &self,
        run: &ScenarioRun,
        params: &[f64],
        vehicle: &[f64],
    ) -> Result<Vec<f64>, SimError>;

    /// Runs the default scenario with default settings.
    fn evaluate(&self, params: &[f64], vehicle: &[f64]) -> Result<Vec<f64>, SimError> {
        self.simulate(&self.info().default_run(0), params, vehicle)
    }

    /// The valid ranges of the states this model's runs record in their responses, in the
    /// order their warnings are given (none unless the model declares them).
    fn state_ranges(&self) -> &[StateRange] {
        &[]
    }

    /// The states of a run outside their valid range, read from its responses (in the order of
    /// the scenario's `responses`) and its vehicle data (in the catalogue's order) by
    /// [`states::warnings`] over [`Model::state_ranges`].
    fn state_warnings(
        &self,
        run: &ScenarioRun,
        vehicle: &[f64],
        responses: &[f64],
    ) -> Vec<StateWarning> {
        states::warnings(self.state_ranges(), vehicle, |name| {
            self.info().response_value(run, responses, name)
        })
    }

    /// Time series or curves of one run for plots (none unless the model provides them).
    fn traces(
        &self,
        _run: &ScenarioRun,
        _params: &[f64],
        _vehicle: &[f64],
    ) -> Result<Vec<Trace>, SimError> {
        Ok(Vec::new())
    }
}

/// Checks a scenario run against the model: a known scenario, one value per setting, each of
/// the right kind and in range.
pub fn check_run(info: &ModelInfo, run: &ScenarioRun) -> Result<(), SimError> {
    let Some(sc) = info.scenarios.get(run.scenario) else {
        return Err(info.unknown_scenario(run.scenario));
    };
    if run.settings.len() != sc.settings.len() {
        return Err(SimError::Arity {
            what: "scenario settings",
            expected: sc.settings.len(),
            got: run.settings.len(),
        });
    }
    for (s, v) in sc.settings.iter().zip(&run.settings) {
        let (value, min, max) = match (&s.kind, v) {
            (
                SettingKind::Number {
                    min_allowed,
                    max_allowed,
                    ..
                },
                SettingValue::Number(x),
            ) => (*x, *min_allowed, *max_allowed),
            (SettingKind::Choice { options, .. }, SettingValue::Choice(i)) => {
                (*i as f64, 0.0, options.len().saturating_sub(1) as f64)
            }
            (
                SettingKind::Series {
                    x_allowed,
                    y_allowed,
                    max_points,
                    ..
                },
                SettingValue::Series(c),
            ) => {
                if let Some((at, why)) =
                    Series::problem(&c.x, &c.y, *x_allowed, *y_allowed, *max_points)
                {
                    return Err(SimError::InvalidSettings {
                        name: format!("{}.{at}", s.name),
                        reason: why,
                    });
                }
                continue;
            }
            (_, other) => (other.number(), f64::NAN, f64::NAN),
        };
        if !(value.is_finite() && value >= min && value <= max) {
            return Err(SimError::OutOfRange {
                name: s.name.to_string(),
                value,
                min,
                max,
            });
        }
    }
    Ok(())
}

/// Checks arity and ranges of a model's inputs.
/// Most output steps a fixed-step run may take: a run of `duration_s` needs `time_step_s` of at
/// least `duration_s / MAX_OUTPUT_STEPS`; the error names `time_step_s` with that bound and the
/// catalogue's largest step, `max_time_step_s`.
pub const MAX_OUTPUT_STEPS: f64 = 2.0e6;

/// `Ok` when a run of `duration_s` at `time_step_s` takes at most [`MAX_OUTPUT_STEPS`].
pub fn check_step_count(
    duration_s: f64,
    time_step_s: f64,
    max_time_step_s: f64,
) -> Result<(), SimError> {
    if duration_s / time_step_s > MAX_OUTPUT_STEPS {
        return Err(SimError::OutOfRange {
            name: "time_step_s".into(),
            value: time_step_s,
            min: duration_s / MAX_OUTPUT_STEPS,
            max: max_time_step_s,
        });
    }
    Ok(())
}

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

#[cfg(test)]
mod tests {
    use super::*;

    const WIDE: (f64, f64) = (-1e3, 1e3);

    #[test]
    fn a_series_interpolates_linearly_and_holds_its_end_values() {
        let s = Series {
            x: vec![0.0, 1.0, 3.0],
            y: vec![0.0, 2.0, -2.0],
        };
        // At the nodes, between them on each segment's line, and beyond the ends.
        for (x, want) in [
            (0.0, 0.0),
            (1.0, 2.0),
            (3.0, -2.0),
            (0.25, 0.5),
            (2.0, 0.0),
            (2.5, -1.0),
            (-5.0, 0.0),
            (9.0, -2.0),
        ] {
            assert!((s.at(x) - want).abs() < 1e-15, "{x}: {}", s.at(x));
        }
    }

    #[test]
    fn a_bad_series_is_named_by_its_first_offending_index() {
        let problem =
            |x: &[f64], y: &[f64]| Series::problem(x, y, (0.0, 10.0), WIDE, 4).map(|p| p.0);
        assert_eq!(problem(&[0.0, 1.0], &[0.0, 1.0]), None);
        assert_eq!(problem(&[0.0, 1.0], &[0.0]), Some("y".into()));
        assert_eq!(problem(&[0.0], &[0.0]), Some("x".into()));
        assert_eq!(
            problem(&[0.0, 1.0, 2.0, 3.0, 4.0], &[0.0; 5]),
            Some("x".into())
        );
        assert_eq!(problem(&[0.0, 1.0, 1.0], &[0.0; 3]), Some("x[2]".into()));
        assert_eq!(problem(&[0.0, 2.0, 1.0], &[0.0; 3]), Some("x[2]".into()));
        assert_eq!(problem(&[0.0, 11.0], &[0.0; 2]), Some("x[1]".into()));
        assert_eq!(problem(&[0.0, 1.0], &[0.0, f64::NAN]), Some("y[1]".into()));
        assert_eq!(
            problem(&[-1.0, 1.0], &[0.0, 0.0]),
            Some("x[0]".into()),
            "below the allowed range"
        );
        let (_, why) = Series::problem(&[0.0, 2.0, 1.0], &[0.0; 3], (0.0, 10.0), WIDE, 4).unwrap();
        assert!(why.contains("not above x[1] = 2"), "{why}");
    }
}
