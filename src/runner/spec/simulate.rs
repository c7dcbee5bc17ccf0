//! `POST /v1/models/{name}/simulate`: one run of a built-in model, validated against its
//! catalogue.

use super::model::{find_scenario, scenario_run, scenario_settings, vehicle_data};
use super::*;

/// `POST /v1/models/{name}/simulate` body: one run of a built-in model.
// Its schema in openapi.yaml is derived from this type, doc comments as the descriptions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SimulateRequest {
    /// The scenario (see `scenarios` of GET /v1/models/{name}); default its first.
    #[schemars(length(max = 64))]
    pub scenario: Option<String>,
    /// The scenario's settings by name: a number, an option's name, or a curve.
    pub scenario_settings: Option<BTreeMap<String, SettingSpec>>,
    /// Parameter values by name, each within the parameter's allowed range.
    pub parameters: Option<BTreeMap<String, f64>>,
    /// Vehicle-data overrides by name.
    pub vehicle: Option<BTreeMap<String, f64>>,
    /// Whether to return the model's traces (curves for plots).
    pub traces: Option<bool>,
}

/// A validated single run.
pub struct SimulateInput {
    /// The model.
    pub model: &'static dyn Model,
    /// The scenario and its settings.
    pub run: ScenarioRun,
    /// The full parameter vector, in the model's order.
    pub params: Vec<f64>,
    /// The full vehicle vector, in the model's order.
    pub vehicle: Vec<f64>,
    /// Whether traces were asked for.
    pub traces: bool,
}

impl SimulateRequest {
    /// Checks the request against the model, naming the field at fault.
    pub fn validate(&self, model: &'static dyn Model) -> Result<SimulateInput, FieldError> {
        let info = model.info();
        let vehicle = vehicle_data(info, self.vehicle.as_ref())?;
        let (index, scenario) = find_scenario(info, self.scenario.as_deref())?;
        let settings = scenario_settings(scenario, self.scenario_settings.as_ref())?;
        let given = self.parameters.clone().unwrap_or_default();
        for (name, value) in &given {
            let f = format!("parameters.{name}");
            let Some(p) = info.parameters.iter().find(|p| p.name == name) else {
                return err(
                    f,
                    format!(
                        "unknown parameter of {}; known: {}",
                        info.name,
                        info.parameters
                            .iter()
                            .map(|p| p.name)
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                );
            };
            check_range(&f, *value, p.min_allowed, p.max_allowed)?;
        }
        Ok(SimulateInput {
            model,
            run: scenario_run(info, index, &settings),
            params: info
                .parameters
                .iter()
                .map(|p| given.get(p.name).copied().unwrap_or(p.nominal))
                .collect(),
            vehicle: info.vehicle.iter().map(|v| vehicle[v.name]).collect(),
            traces: self.traces.unwrap_or(false),
        })
    }
}
