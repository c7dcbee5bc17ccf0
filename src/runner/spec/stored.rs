//! The validated, fully defaulted job as it is stored (`jobs.request_json`) and run: what each
//! stored field means, the defaults of fields that older jobs lack, and the accessors that turn
//! it into the core's types.

use super::model::scenario_run;

use super::*;

/// The validated, fully defaulted job request, as stored and executed.
// Its schema in openapi.yaml is derived from this type as read (what a stored job may hold:
// the fields older versions lack are not required), doc comments as the descriptions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct JobSpec {
    /// Model name.
    pub model: String,
    /// Varied parameters, in plan-dimension order.
    pub parameters: Vec<ParamSpec>,
    /// Parameters not varied, held at the value given in the request or else at their
    /// nominal value, by name, each in its unit.
    pub fixed: BTreeMap<String, f64>,
    /// Full vehicle and scenario data (defaults with overrides), by name, each in its unit.
    pub vehicle: BTreeMap<String, f64>,
    /// Number of samples.
    #[schemars(range(min = MIN_SAMPLES, max = MAX_SAMPLES_CEILING))]
    pub samples: u64,
    /// The plan criterion; `data` for a job created from data (no plan, `iterations` 0).
    pub criterion: PlanCriterion,
    /// Plan optimiser swaps.
    #[schemars(range(max = MAX_PLAN_ITERATIONS))]
    pub iterations: u64,
    /// Seed actually used.
    #[schemars(range(max = MAX_SEED))]
    pub seed: u64,
    /// Objectives.
    pub objectives: ObjectivesSpec,
    /// Ratios.
    pub ratios: Vec<RatioSpec>,
    /// Correlation; `auto`: chosen per process (see the surrogates' `model_selection`); the
    /// `_product` kernels are products over inputs of one-dimensional Matérn correlations.
    /// Jobs stored before `auto` existed keep the kernel they name.
    pub kernel: Auto<Kernel>,
    /// GP optimiser starts.
    #[schemars(range(min = 1, max = MAX_STARTS))]
    pub starts: u64,
    /// What the processes are fitted to (absent in jobs stored by older versions, meaning
    /// per_score).
    #[serde(default = "default_surrogate_mode")]
    pub surrogate_mode: SurrogateMode,
    /// `fixed` or `estimated` (absent in jobs stored before it existed).
    #[serde(default = "default_noise")]
    pub noise: Noise,
    /// `auto`, `constant` or `linear` (absent in jobs stored before it existed).
    #[serde(default = "default_mean")]
    pub mean_function: Auto<MeanFunction>,
    /// Scalarisation used for recommendations (absent in jobs stored by older versions,
    /// meaning weighted_sum).
    #[serde(default = "default_method")]
    pub recommendation_method: Scalarisation,
    /// Aspiration scores of the achievement method, when given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_point: Option<ScoresSpec>,
    /// The declared responses of an external job (absent for built-in models); its
    /// parameters are in `parameters`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub external: Option<ExternalSpec>,
    /// The built-in model's scenario (absent when the job took the default, the model's
    /// first).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<String>,
    /// Every setting of the scenario, defaults filled in (absent when it has none).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub scenario_settings: BTreeMap<String, SettingSpec>,
    /// The job's constraints on responses (absent when none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub constraints: Vec<ConstraintSpec>,
    /// What the data of a job created from data held (absent for planned jobs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub data: Option<DataSummary>,
    /// The samples read from the data, carried from validation to the job's creation; never
    /// stored in the request (they are the job's samples).
    #[serde(skip)]
    pub imported: Option<Vec<ImportedSample>>,
    /// Jobs on a simulator command of the server's configuration file (absent otherwise).
    /// The command line is never stored with the job nor shown.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simulator: Option<SimulatorSpec>,
}

/// What an external job stores beyond its parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ExternalSpec {
    /// The declared responses, in order.
    pub responses: Vec<ResponseSpec>,
}

/// What a job's data held, as stored with the job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct DataSummary {
    /// `csv` or `rows`.
    #[schemars(extend("enum" = ["csv", "rows"]))]
    pub format: String,
    /// Rows given.
    #[schemars(range(min = 1))]
    pub rows: u64,
    /// Distinct parameter settings, the job's samples.
    #[schemars(range(min = 1))]
    pub samples: u64,
    /// Rows that repeat an earlier row's parameter values, stored as repeated measurements.
    pub repeated_rows: u64,
    /// Parameters that declared no bounds and took the smallest and largest value of the
    /// data.
    pub inferred_bounds: Vec<String>,
}

/// What a job on a configured simulator command stores beyond its parameters: the command's
/// responses (never the command line, which stays in the configuration file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SimulatorSpec {
    /// Always `command`.
    #[schemars(extend("enum" = ["command"]))]
    pub kind: String,
    /// The responses, in the configured order.
    pub responses: Vec<ResponseSpec>,
}

// The defaults of options absent in jobs stored before they existed.
pub(super) fn default_noise() -> Noise {
    Noise::Fixed
}

pub(super) fn default_mean() -> Auto<MeanFunction> {
    Auto::Is(MeanFunction::Constant)
}

pub(super) fn default_surrogate_mode() -> SurrogateMode {
    SurrogateMode::PerScore
}

pub(super) fn default_method() -> Scalarisation {
    Scalarisation::WeightedSum
}

impl JobSpec {
    /// The model's scenario run of this job (built-in jobs only).
    pub fn run(&self) -> ScenarioRun {
        let info = self.model().info();
        let index = self
            .scenario
            .as_deref()
            .and_then(|n| info.scenario(n))
            .map_or(0, |(i, _)| i);
        scenario_run(info, index, &self.scenario_settings)
    }

    /// The built-in model's scenario of this job.
    pub fn scenario_info(&self) -> &'static ScenarioInfo {
        let info = self.model().info();
        &info.scenarios[self.run().scenario]
    }

    /// The model (built-in jobs only; see [`JobSpec::is_external`]).
    pub fn model(&self) -> &'static dyn Model {
        find_model(&self.model).expect("validated model")
    }

    /// Whether the samples are evaluated outside sprung (model `external`, ask/tell).
    pub fn is_external(&self) -> bool {
        self.external.is_some()
    }

    /// Whether the samples are evaluated by a simulator command of the configuration file.
    pub fn is_command(&self) -> bool {
        self.simulator.is_some()
    }

    /// Every parameter's value at a point of the varied ones (real units): the varied values
    /// and the fixed ones, by name. Used for simulator commands, which take all of them.
    pub fn all_params(&self, varied: &[f64]) -> BTreeMap<String, f64> {
        let mut all = self.fixed.clone();
        for (p, v) in self.parameters.iter().zip(varied) {
            all.insert(p.name.clone(), *v);
        }
        all
    }

    /// The responses with their units: the built-in model's or the declared ones.
    pub fn responses(&self) -> Vec<ResponseSpec> {
        if let Some(s) = &self.simulator {
            return s.responses.clone();
        }
        match &self.external {
            Some(e) => e.responses.clone(),
            None => self
                .scenario_info()
                .responses
                .iter()
                .map(|r| ResponseSpec {
                    name: r.name.into(),
                    unit: r.unit.into(),
                })
                .collect(),
        }
    }

    /// The design space of the varied parameters, or why it is not one (a stored job that
    /// was edited by hand).
    pub fn checked_space(&self) -> Result<Space, crate::core::doe::SpaceError> {
        Space::new(self.parameters.iter().map(ParamSpec::dimension).collect())
    }

    /// The design space of the varied parameters.
    pub fn space(&self) -> Space {
        self.checked_space().expect("validated bounds")
    }

    /// The plan criterion (a job created from data is never planned; its stored criterion
    /// `data` plans as maximin, as before).
    pub fn criterion(&self) -> LhsCriterion {
        self.criterion.lhs().unwrap_or(LhsCriterion::Maximin)
    }

    /// The objectives in core form.
    pub fn objectives(&self) -> Objectives {
        let t = |terms: &[TermSpec]| {
            terms
                .iter()
                .map(|t| Term {
                    response: t.response.clone(),
                    weight: t.weight,
                    sense: t.sense,
                })
                .collect()
        };
        Objectives {
            handling: t(&self.objectives.handling),
            comfort: t(&self.objectives.comfort),
        }
    }

    /// How the processes choose their nugget.
    pub fn noise(&self) -> Noise {
        self.noise
    }

    /// The kernel the fit starts from: the named one, or Matern 5/2 (the first candidate)
    /// when it is chosen automatically.
    pub fn kernel(&self) -> Kernel {
        self.kernel.named().unwrap_or(Kernel::Matern52)
    }

    /// Which parts of the model the fit chooses (those stored as `auto`).
    pub fn model_choice(&self) -> ModelChoice {
        ModelChoice {
            kernel: self.kernel.is_auto(),
            mean: self.mean_function.is_auto(),
        }
    }

    /// The constraints in core form, against the responses `names` (in the fit's order);
    /// an unknown response (a stored job edited by hand) is `Err(name)`.
    pub fn core_constraints(&self, names: &[&str]) -> Result<Vec<Constraint>, String> {
        let mut out = Vec::new();
        for c in &self.constraints {
            let k = names
                .iter()
                .position(|n| *n == c.response)
                .ok_or_else(|| c.response.clone())?;
            if let Some(b) = c.max {
                out.push(Constraint {
                    response: k,
                    bound: b,
                    upper: true,
                    confidence: c.confidence.unwrap_or(MIN_CONSTRAINT_CONFIDENCE),
                });
            }
            if let Some(b) = c.min {
                out.push(Constraint {
                    response: k,
                    bound: b,
                    upper: false,
                    confidence: c.confidence.unwrap_or(MIN_CONSTRAINT_CONFIDENCE),
                });
            }
        }
        Ok(out)
    }

    /// The processes' regression part: the named one, or the constant mean (the first
    /// candidate) when it is chosen automatically.
    pub fn mean_function(&self) -> MeanFunction {
        self.mean_function.named().unwrap_or(MeanFunction::Constant)
    }

    /// What the surrogates are fitted to.
    pub fn surrogate_mode(&self) -> SurrogateMode {
        self.surrogate_mode
    }

    /// The recommendation scalarisation.
    pub fn method(&self) -> Scalarisation {
        self.recommendation_method
    }

    /// The ratios in core form.
    pub fn ratios(&self) -> Vec<Ratio> {
        self.ratios
            .iter()
            .map(|r| Ratio {
                handling: r.handling,
                comfort: r.comfort,
            })
            .collect()
    }

    /// The model's full parameter vector for a point of the varied parameters (real units).
    pub fn full_params(&self, varied: &[f64]) -> Vec<f64> {
        self.model()
            .info()
            .parameters
            .iter()
            .map(
                |p| match self.parameters.iter().position(|q| q.name == p.name) {
                    Some(i) => varied[i],
                    // A parameter added to the model after the job was stored sits at its nominal.
                    None => self.fixed.get(p.name).copied().unwrap_or(p.nominal),
                },
            )
            .collect()
    }

    /// The model's vehicle vector.
    pub fn vehicle_vector(&self) -> Vec<f64> {
        self.model()
            .info()
            .vehicle
            .iter()
            .map(|v| self.vehicle.get(v.name).copied().unwrap_or(v.default))
            .collect()
    }

    /// Runs the model at a point of the varied parameters.
    pub fn evaluate(&self, varied: &[f64]) -> Result<Vec<f64>, crate::core::sim::SimError> {
        self.model().simulate(
            &self.run(),
            &self.full_params(varied),
            &self.vehicle_vector(),
        )
    }
}
