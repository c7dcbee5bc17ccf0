//! Validation of a `POST /v1/jobs` body (and of `sprung run`'s job file) into the stored
//! [`JobSpec`], in steps: the model's part (parameters, vehicle data, scenario, responses:
//! `model.rs`), then the plan, the objectives, the constraints, the ratios, the surrogate and
//! the recommendation method, each checking its own fields in that order.

use super::model::ModelPart;
use super::stored::{default_mean, default_method, default_noise, default_surrogate_mode};
use super::*;

/// What the plan step decides.
struct Plan {
    samples: u64,
    criterion: PlanCriterion,
    iterations: u64,
    seed: u64,
    /// What the data held and its samples, for a job created from data.
    imported: Option<(DataSummary, Vec<ImportedSample>)>,
}

/// What the surrogate step decides.
struct Surrogate {
    kernel: Auto<Kernel>,
    starts: u64,
    noise: Noise,
    mean_function: Auto<MeanFunction>,
    surrogate_mode: SurrogateMode,
}

impl JobRequest {
    /// Validates against the model catalogue and fills every default. `fresh_seed` supplies a
    /// seed when the request has none.
    pub fn validate(
        &self,
        limits: &Limits,
        fresh_seed: impl FnOnce() -> u64,
    ) -> Result<JobSpec, FieldError> {
        self.validate_with(limits, &Simulators::default(), fresh_seed)
    }

    /// [`JobRequest::validate`] on a server with these simulator commands configured.
    pub fn validate_with(
        &self,
        limits: &Limits,
        simulators: &Simulators,
        fresh_seed: impl FnOnce() -> u64,
    ) -> Result<JobSpec, FieldError> {
        let mut part = self.model_step(limits, simulators)?;
        let plan = self.plan_step(&mut part, limits, fresh_seed)?;
        let objectives = self.objectives_step(&part)?;
        let constraints = self.constraints_step(&part)?;
        let ratios = self.ratios_step()?;
        let surrogate = self.surrogate_step(&part)?;
        let recommendation_method = self.method_step()?;
        Ok(JobSpec {
            model: part.model,
            parameters: part.parameters,
            fixed: part.fixed,
            vehicle: part.vehicle,
            external: part.external,
            scenario: part.scenario,
            scenario_settings: part.scenario_settings,
            constraints,
            simulator: part.simulator,
            samples: plan.samples,
            criterion: plan.criterion,
            iterations: plan.iterations,
            seed: plan.seed,
            objectives,
            ratios,
            kernel: surrogate.kernel,
            starts: surrogate.starts,
            surrogate_mode: surrogate.surrogate_mode,
            noise: surrogate.noise,
            mean_function: surrogate.mean_function,
            recommendation_method,
            reference_point: self.reference_point,
            data: plan.imported.as_ref().map(|(s, _)| s.clone()),
            imported: plan.imported.map(|(_, samples)| samples),
        })
    }

    /// The model's part (external, a configured simulator command or built in), and no more
    /// varied parameters than the server allows.
    fn model_step(
        &self,
        limits: &Limits,
        simulators: &Simulators,
    ) -> Result<ModelPart, FieldError> {
        if self.data.is_some() && self.model != EXTERNAL_MODEL {
            return err(
                "data",
                format!(
                    "only model '{EXTERNAL_MODEL}' is created from data (declare its parameters and responses in 'external'); '{}' is simulated by sprung",
                    self.model
                ),
            );
        }
        let part = if self.model == EXTERNAL_MODEL {
            self.external_part()?
        } else if let Some(sim) = simulators.find(&self.model) {
            self.command_part(&sim.def)?
        } else {
            self.builtin_part(simulators)?
        };
        let parameters = &part.parameters;
        if parameters.len() > limits.max_parameters {
            return err(
                "parameters",
                format!(
                    "{} parameters varied; this server allows at most {}",
                    parameters.len(),
                    limits.max_parameters
                ),
            );
        }
        Ok(part)
    }

    /// Samples, criterion, iterations and seed; for a job created from data, its rows read
    /// into samples (which then replace the plan).
    fn plan_step(
        &self,
        part: &mut ModelPart,
        limits: &Limits,
        fresh_seed: impl FnOnce() -> u64,
    ) -> Result<Plan, FieldError> {
        let plan = self.plan.clone().unwrap_or_default();
        let max_samples = limits.max_samples;
        let min_fit = min_fit_samples(part.parameters.len()) as u64;
        let imported = match part.data.take() {
            None => None,
            Some((table, inferred)) => {
                if plan.samples.is_some_and(|n| n != 0) {
                    return err(
                        "plan.samples",
                        "a job created from data has no plan: its samples are the data's rows; leave plan.samples out (or 0)",
                    );
                }
                if plan.criterion.is_some() || plan.iterations.is_some() {
                    return err(
                        if plan.criterion.is_some() {
                            "plan.criterion"
                        } else {
                            "plan.iterations"
                        },
                        "a job created from data has no plan; only plan.seed (for the surrogate and recommendation optimisers) applies",
                    );
                }
                let samples = table.samples(&part.parameters)?;
                let n = samples.len() as u64;
                if n > max_samples {
                    return err(
                        "data",
                        format!(
                            "{n} distinct parameter settings in {} rows; this server allows at most {max_samples} samples per job",
                            table.rows.len()
                        ),
                    );
                }
                if n < min_fit {
                    return err(
                        "data",
                        format!(
                            "{n} distinct parameter settings cannot support surrogates over {} parameters; give at least {min_fit}",
                            part.parameters.len()
                        ),
                    );
                }
                let rows = table.rows.len() as u64;
                Some((
                    DataSummary {
                        format: table.format.into(),
                        rows,
                        samples: n,
                        repeated_rows: rows - n,
                        inferred_bounds: inferred,
                    },
                    samples,
                ))
            }
        };
        let samples = match &imported {
            Some((summary, _)) => summary.samples,
            None => plan.samples.unwrap_or(20),
        };
        if !(MIN_SAMPLES..=max_samples).contains(&samples) {
            return err(
                "plan.samples",
                format!("{samples} is outside the allowed range [{MIN_SAMPLES}, {max_samples}]"),
            );
        }
        if part.external.is_some() && samples < min_fit {
            return err(
                "plan.samples",
                format!(
                    "{samples} samples cannot support surrogates over {} parameters; plan at least {min_fit}",
                    part.parameters.len()
                ),
            );
        }
        let criterion = match &imported {
            Some(_) => PlanCriterion::Data,
            None => PlanCriterion::Lhs(plan.criterion.unwrap_or(LhsCriterion::Maximin)),
        };
        let iterations = match &imported {
            Some(_) => 0,
            None => plan.iterations.unwrap_or(10_000),
        };
        if iterations > MAX_PLAN_ITERATIONS {
            return err(
                "plan.iterations",
                format!("{iterations} is outside the allowed range [0, {MAX_PLAN_ITERATIONS}]"),
            );
        }
        let seed = match plan.seed {
            Some(s) if s > MAX_SEED => {
                return err(
                    "plan.seed",
                    format!("{s} is outside the allowed range [0, {MAX_SEED}]"),
                );
            }
            Some(s) => s,
            None => fresh_seed() & MAX_SEED,
        };
        Ok(Plan {
            samples,
            criterion,
            iterations,
            seed,
            imported,
        })
    }

    /// The objectives given, checked against the part's responses, or the model's defaults.
    fn objectives_step(&self, part: &ModelPart) -> Result<ObjectivesSpec, FieldError> {
        let objectives = match &self.objectives {
            None => match &part.default_objectives {
                Some(o) => o.clone(),
                None if part.simulator.is_some() => {
                    return err(
                        "objectives",
                        format!(
                            "simulator '{}' has no default objectives in the server's configuration file: give handling and comfort terms over its responses",
                            part.model
                        ),
                    );
                }
                None => {
                    return err(
                        "objectives",
                        "an external model needs objectives: handling and comfort terms over its declared responses",
                    );
                }
            },
            Some(o) => {
                check_objectives("objectives", o, &part.responses)?;
                o.clone()
            }
        };
        Ok(objectives)
    }

    /// The constraints: each on a known response, with a bound and a confidence in range.
    fn constraints_step(&self, part: &ModelPart) -> Result<Vec<ConstraintSpec>, FieldError> {
        let constraints = self.constraints.clone().unwrap_or_default();
        if constraints.len() > MAX_CONSTRAINTS {
            return err(
                "constraints",
                format!(
                    "{} constraints; at most {MAX_CONSTRAINTS}",
                    constraints.len()
                ),
            );
        }
        for (i, c) in constraints.iter().enumerate() {
            let f = format!("constraints[{i}]");
            if !part.responses.iter().any(|r| r.name == c.response) {
                return err(
                    format!("{f}.response"),
                    format!(
                        "unknown response '{}'; known: {}",
                        c.response,
                        part.responses
                            .iter()
                            .map(|r| r.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                );
            }
            let m = MAX_CONSTRAINT_BOUND;
            match (c.min, c.max) {
                (None, None) => {
                    return err(f, "give max, min or both (in the response's unit)");
                }
                (lo, hi) => {
                    if let Some(v) = lo {
                        check_range(&format!("{f}.min"), v, -m, m)?;
                    }
                    if let Some(v) = hi {
                        check_range(&format!("{f}.max"), v, -m, m)?;
                    }
                    if let (Some(a), Some(b)) = (lo, hi)
                        && a >= b
                    {
                        return err(format!("{f}.min"), format!("{a} is not below max {b}"));
                    }
                }
            }
            if let Some(p) = c.confidence {
                check_range(
                    &format!("{f}.confidence"),
                    p,
                    MIN_CONSTRAINT_CONFIDENCE,
                    MAX_CONSTRAINT_CONFIDENCE,
                )?;
            }
            if constraints[..i].iter().any(|d| d.response == c.response) {
                return err(
                    format!("{f}.response"),
                    format!(
                        "'{}' is constrained twice; give min and max in one entry",
                        c.response
                    ),
                );
            }
        }
        Ok(constraints)
    }

    /// The ratios given, or the paper's.
    fn ratios_step(&self) -> Result<Vec<RatioSpec>, FieldError> {
        let ratios = match &self.ratios {
            None => paper_ratios()
                .into_iter()
                .map(|r| RatioSpec {
                    handling: r.handling,
                    comfort: r.comfort,
                })
                .collect(),
            Some(r) => {
                validate_ratios("ratios", r)?;
                r.clone()
            }
        };
        Ok(ratios)
    }

    /// Kernel, starts, noise, mean function and surrogate mode, with their defaults.
    fn surrogate_step(&self, part: &ModelPart) -> Result<Surrogate, FieldError> {
        let sur = self.surrogate.clone().unwrap_or_default();
        // New jobs choose the kernel (and, unless one is named, the mean) automatically;
        // stored jobs keep the kernel they name.
        let kernel = sur.kernel.unwrap_or(Auto::Auto);
        let starts = sur.starts.unwrap_or(8);
        if !(1..=MAX_STARTS).contains(&starts) {
            return err(
                "surrogate.starts",
                format!("{starts} is outside the allowed range [1, {MAX_STARTS}]"),
            );
        }
        // Measured (external) data is noisy: its processes estimate a noise variance unless
        // the request says otherwise; built-in simulations are deterministic.
        let noise = sur.noise.unwrap_or(if part.external.is_some() {
            Noise::Estimated
        } else {
            default_noise()
        });
        let mean_function = sur.mean.unwrap_or(if kernel.is_auto() {
            Auto::Auto
        } else {
            default_mean()
        });
        let surrogate_mode = sur.mode.unwrap_or_else(default_surrogate_mode);
        Ok(Surrogate {
            kernel,
            starts,
            noise,
            mean_function,
            surrogate_mode,
        })
    }

    /// The recommendation method, and a reference point only with `achievement`.
    fn method_step(&self) -> Result<Scalarisation, FieldError> {
        let recommendation_method = self.recommendation_method.unwrap_or_else(default_method);
        if let Some(r) = self.reference_point {
            if recommendation_method != Scalarisation::Achievement {
                return err(
                    "reference_point",
                    "a reference point is only used by recommendation_method 'achievement'",
                );
            }
            let m = MAX_REFERENCE_SCORE;
            check_range("reference_point.handling", r.handling, -m, m)?;
            check_range("reference_point.comfort", r.comfort, -m, m)?;
        }
        Ok(recommendation_method)
    }
}

#[cfg(test)]
mod example_jobs {
    use super::*;

    #[test]
    fn the_paper_004_example_job_validates_against_the_catalogue() {
        let request: JobRequest =
            serde_json::from_str(include_str!("../../../examples/004-quarter-car-hp.json"))
                .unwrap();
        let spec = request.validate(&Limits::default(), || 1).unwrap();
        assert_eq!(spec.model().info().name, "quarter-car-hp");
        assert_eq!(spec.scenario_info().name, "road-step");
        assert_eq!(spec.ratios().len(), 5);
        assert_eq!(spec.constraints.len(), 1);
    }

    #[test]
    fn every_example_job_on_a_built_in_model_validates() {
        // examples/quarter-car.json runs on the configured simulator of examples/sprung.toml
        // and is checked by the simulator-command tests.
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
        let mut checked = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().to_string();
            if !name.ends_with(".json") || name == "quarter-car.json" {
                continue;
            }
            let text = std::fs::read_to_string(&path).unwrap();
            let request: JobRequest =
                serde_json::from_str(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
            let spec = request
                .validate(&Limits::default(), || 1)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(find_model(&spec.model).is_some(), "{name}");
            checked += 1;
        }
        assert!(checked >= 10, "{checked} example jobs");
    }
}
