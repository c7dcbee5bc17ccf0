//! Helpers the models' tests share: a run's responses read by name.

use crate::core::sim::registry::ModelInfo;

/// A run's responses with the names of its scenario's catalogue, read by name
/// (`r["roll_frequency_hz"]`), never by position.
#[derive(Debug, Clone)]
pub struct Named {
    /// The scenario's response names, in the catalogue's order.
    pub names: Vec<&'static str>,
    /// The values, in the same order.
    pub values: Vec<f64>,
}

impl Named {
    /// The `values` of scenario `scenario` (its index in `info`); they must be as many as its
    /// catalogue's responses.
    pub fn of(info: &ModelInfo, scenario: usize, values: Vec<f64>) -> Self {
        let names: Vec<&'static str> = info.scenarios[scenario]
            .responses
            .iter()
            .map(|r| r.name)
            .collect();
        assert_eq!(names.len(), values.len(), "responses of {}", info.name);
        Self { names, values }
    }

    /// The `values` of the scenario named `scenario`.
    pub fn of_scenario(info: &ModelInfo, scenario: &str, values: Vec<f64>) -> Self {
        let (index, _) = info
            .scenario(scenario)
            .unwrap_or_else(|| panic!("{} has no scenario {scenario}", info.name));
        Self::of(info, index, values)
    }

    /// Every response with its name.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        self.names.iter().copied().zip(self.values.iter().copied())
    }
}

impl std::ops::Index<&str> for Named {
    type Output = f64;
    fn index(&self, name: &str) -> &f64 {
        let k = self.names.iter().position(|n| *n == name);
        &self.values[k.unwrap_or_else(|| panic!("no response {name} in {:?}", self.names))]
    }
}
