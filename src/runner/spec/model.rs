//! The model-dependent part of a job: its parameters (varied, held at a value, or at their
//! nominal), vehicle data, scenario and settings, responses and default objectives, for an
//! external model, a configured simulator command or a built-in model.

use super::*;
use crate::core::sim::ParamInfo;
use crate::runner::command::SimParam;

/// The model-dependent part of a validated job.
pub(super) struct ModelPart {
    pub(super) model: String,
    pub(super) parameters: Vec<ParamSpec>,
    pub(super) fixed: BTreeMap<String, f64>,
    pub(super) vehicle: BTreeMap<String, f64>,
    pub(super) responses: Vec<ResponseSpec>,
    pub(super) default_objectives: Option<ObjectivesSpec>,
    pub(super) external: Option<ExternalSpec>,
    pub(super) scenario: Option<String>,
    pub(super) scenario_settings: BTreeMap<String, SettingSpec>,
    /// The rows of the request's data and the parameters whose bounds they gave.
    pub(super) data: Option<(crate::runner::data::DataTable, Vec<String>)>,
    pub(super) simulator: Option<SimulatorSpec>,
}

pub(super) fn objectives_to_spec(o: &Objectives) -> ObjectivesSpec {
    let t = |terms: &[Term]| {
        terms
            .iter()
            .map(|t| TermSpec {
                response: t.response.clone(),
                weight: t.weight,
                sense: t.sense,
            })
            .collect()
    };
    ObjectivesSpec {
        handling: t(&o.handling),
        comfort: t(&o.comfort),
    }
}

/// Checks that a listed parameter (field `f`) is not listed twice and, when it is held at a
/// value, that it takes no bounds, scale or levels and that the value lies in `allowed`;
/// records it in `pinned` and answers whether it was held.
pub(super) fn held_at_value(
    f: &str,
    p: &ParamRequest,
    allowed: (f64, f64),
    varied: &[ParamSpec],
    pinned: &mut BTreeMap<String, f64>,
) -> Result<bool, FieldError> {
    if varied.iter().any(|q| q.name == p.name) || pinned.contains_key(&p.name) {
        return err(
            format!("{f}.name"),
            format!("parameter '{}' is listed twice", p.name),
        );
    }
    let Some(v) = p.value else {
        return Ok(false);
    };
    if p.low.is_some() || p.high.is_some() || p.scale.is_some() || p.levels.is_some() {
        return err(
            format!("{f}.value"),
            "a parameter held at a value takes no low, high, scale or levels",
        );
    }
    check_range(&format!("{f}.value"), v, allowed.0, allowed.1)?;
    pinned.insert(p.name.clone(), v);
    Ok(true)
}

/// The model's vehicle data: defaults with the given overrides, each checked.
pub(super) fn vehicle_data(
    info: &ModelInfo,
    given: Option<&BTreeMap<String, f64>>,
) -> Result<BTreeMap<String, f64>, FieldError> {
    let mut vehicle: BTreeMap<String, f64> = info
        .vehicle
        .iter()
        .map(|v| (v.name.to_string(), v.default))
        .collect();
    for (name, value) in given.into_iter().flatten() {
        let f = format!("vehicle.{name}");
        let Some(vi) = info.vehicle.iter().find(|v| v.name == name) else {
            return err(
                f,
                format!(
                    "unknown vehicle datum; known: {}",
                    info.vehicle
                        .iter()
                        .map(|v| v.name)
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            );
        };
        check_range(&f, *value, vi.min_allowed, vi.max_allowed)?;
        vehicle.insert(name.clone(), *value);
    }
    Ok(vehicle)
}

/// The named scenario (default: the first) and its index.
pub(super) fn find_scenario<'a>(
    info: &'a ModelInfo,
    name: Option<&str>,
) -> Result<(usize, &'a ScenarioInfo), FieldError> {
    match name {
        None => Ok((0, info.default_scenario())),
        Some(name) => info.scenario(name).ok_or_else(|| FieldError {
            field: "scenario".into(),
            message: format!(
                "unknown scenario '{name}' of {}; known: {}",
                info.name,
                info.scenarios
                    .iter()
                    .map(|s| s.name)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }),
    }
}

/// The run of scenario `index` with these (checked) settings; missing ones at their defaults.
pub(super) fn scenario_run(
    info: &ModelInfo,
    index: usize,
    settings: &BTreeMap<String, SettingSpec>,
) -> ScenarioRun {
    let mut run = info.default_run(index);
    for (s, v) in info.scenarios[index].settings.iter().zip(&mut run.settings) {
        match (settings.get(s.name), &s.kind) {
            (Some(SettingSpec::Number(x)), _) => *v = SettingValue::Number(*x),
            (Some(SettingSpec::Series(c)), SettingKind::Series { .. }) => {
                *v = SettingValue::Series(Series {
                    x: c.x.clone(),
                    y: c.y.clone(),
                });
            }
            (Some(SettingSpec::Choice(c)), SettingKind::Choice { options, .. }) => {
                if let Some(i) = options.iter().position(|o| o == c) {
                    *v = SettingValue::Choice(i);
                }
            }
            _ => {}
        }
    }
    run
}

/// Every setting of `scenario`: the given ones checked, the others at their defaults.
pub(super) fn scenario_settings(
    scenario: &ScenarioInfo,
    given: Option<&BTreeMap<String, SettingSpec>>,
) -> Result<BTreeMap<String, SettingSpec>, FieldError> {
    let mut out = BTreeMap::new();
    for (name, value) in given.into_iter().flatten() {
        let f = format!("scenario_settings.{name}");
        let Some(s) = scenario.settings.iter().find(|s| s.name == name) else {
            return err(
                f,
                if scenario.settings.is_empty() {
                    format!("scenario '{}' takes no settings", scenario.name)
                } else {
                    format!(
                        "unknown setting of scenario '{}'; known: {}",
                        scenario.name,
                        scenario
                            .settings
                            .iter()
                            .map(|s| s.name)
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                },
            );
        };
        match (&s.kind, value) {
            (
                SettingKind::Number {
                    min_allowed,
                    max_allowed,
                    ..
                },
                SettingSpec::Number(x),
            ) => check_range(&f, *x, *min_allowed, *max_allowed)?,
            (SettingKind::Choice { options, .. }, SettingSpec::Choice(c)) => {
                if !options.contains(&c.as_str()) {
                    return err(f, format!("'{c}' is not one of: {}", options.join(", ")));
                }
            }
            (
                SettingKind::Series {
                    x: (xn, xu),
                    y: (yn, yu),
                    x_allowed,
                    y_allowed,
                    max_points,
                    ..
                },
                SettingSpec::Series(c),
            ) => {
                if let Some((at, why)) =
                    Series::problem(&c.x, &c.y, *x_allowed, *y_allowed, *max_points)
                {
                    return err(
                        format!("{f}.{at}"),
                        format!("{why} (x: {xn} in {xu}, y: {yn} in {yu})"),
                    );
                }
            }
            (SettingKind::Series { x, y, .. }, _) => {
                return err(
                    f,
                    format!(
                        "must be a curve {{\"x\": [...], \"y\": [...]}} ({} in {}, {} in {})",
                        x.0, x.1, y.0, y.1
                    ),
                );
            }
            (SettingKind::Number { .. }, _) => {
                return err(f, format!("must be a number ({})", s.unit));
            }
            (SettingKind::Choice { options, .. }, _) => {
                return err(f, format!("must be one of: {}", options.join(", ")));
            }
        }
        out.insert(name.clone(), value.clone());
    }
    for s in &scenario.settings {
        out.entry(s.name.to_string())
            .or_insert_with(|| match &s.kind {
                SettingKind::Number { default, .. } => SettingSpec::Number(*default),
                SettingKind::Choice { options, default } => {
                    SettingSpec::Choice(options[*default].to_string())
                }
                SettingKind::Series { default, .. } => SettingSpec::Series(SeriesSpec {
                    x: default.0.to_vec(),
                    y: default.1.to_vec(),
                }),
            });
    }
    Ok(out)
}

/// A parameter of a model (built in, or a configured simulator command) that a job's
/// `parameters` list may vary, narrow or hold at a value.
pub(super) trait KnownParameter {
    fn name(&self) -> &str;
    /// The value used when the job does not vary it.
    fn nominal(&self) -> f64;
    /// Where a held value may lie.
    fn allowed(&self) -> (f64, f64);
    /// The parameter varied as the model declares it (a job without a `parameters` list).
    fn default_spec(&self) -> ParamSpec;
    /// The parameter varied as the request `p` (field `f`) asks.
    fn spec(&self, f: &str, p: &ParamRequest) -> Result<ParamSpec, FieldError>;
}

impl KnownParameter for ParamInfo {
    fn name(&self) -> &str {
        self.name
    }
    fn nominal(&self) -> f64 {
        self.nominal
    }
    fn allowed(&self) -> (f64, f64) {
        (self.min_allowed, self.max_allowed)
    }
    fn default_spec(&self) -> ParamSpec {
        ParamSpec {
            name: self.name.into(),
            unit: self.unit.into(),
            low: self.default_low,
            high: self.default_high,
            scale: ScaleKind::Linear,
            levels: None,
        }
    }
    fn spec(&self, f: &str, p: &ParamRequest) -> Result<ParamSpec, FieldError> {
        param_spec(
            f,
            p,
            self.unit,
            Some((self.default_low, self.default_high)),
            self.allowed(),
        )
    }
}

impl KnownParameter for SimParam {
    fn name(&self) -> &str {
        &self.spec.name
    }
    fn nominal(&self) -> f64 {
        self.nominal
    }
    fn allowed(&self) -> (f64, f64) {
        (self.spec.low, self.spec.high)
    }
    fn default_spec(&self) -> ParamSpec {
        self.spec.clone()
    }
    fn spec(&self, f: &str, p: &ParamRequest) -> Result<ParamSpec, FieldError> {
        let c = &self.spec;
        if p.low.is_none() && p.high.is_none() && p.scale.is_none() && p.levels.is_none() {
            return Ok(c.clone());
        }
        // Narrowed bounds keep the configured scale unless the job names one.
        let req = ParamRequest {
            scale: p.scale.or_else(|| {
                (p.levels.is_none() && c.scale != ScaleKind::Levels).then_some(c.scale)
            }),
            ..p.clone()
        };
        param_spec(f, &req, &c.unit, Some((c.low, c.high)), (c.low, c.high))
    }
}

/// The parameters a job varies among `model`'s `known` ones, and the values of the others
/// (held at the job's value, or at their nominal): all of them as declared without a list;
/// with one, each listed parameter known, listed once, held or varied as asked, and at least
/// one varied.
pub(super) fn chosen_parameters<K: KnownParameter>(
    model: &str,
    known: &[K],
    list: Option<&[ParamRequest]>,
) -> Result<(Vec<ParamSpec>, BTreeMap<String, f64>), FieldError> {
    let mut parameters: Vec<ParamSpec> = Vec::new();
    let mut pinned: BTreeMap<String, f64> = BTreeMap::new();
    match list {
        None => parameters = known.iter().map(K::default_spec).collect(),
        Some([]) => {
            return err(
                "parameters",
                "give at least one parameter to vary, or leave the field out to vary all",
            );
        }
        Some(list) => {
            for (i, p) in list.iter().enumerate() {
                let f = format!("parameters[{i}]");
                let Some(k) = known.iter().find(|k| k.name() == p.name) else {
                    return err(
                        format!("{f}.name"),
                        format!(
                            "unknown parameter '{}' of {model}; known: {}",
                            p.name,
                            known.iter().map(K::name).collect::<Vec<_>>().join(", ")
                        ),
                    );
                };
                if held_at_value(&f, p, k.allowed(), &parameters, &mut pinned)? {
                    continue;
                }
                parameters.push(k.spec(&f, p)?);
            }
        }
    }
    if parameters.is_empty() {
        return err(
            "parameters",
            "every listed parameter is held at a value; at least one must vary",
        );
    }
    let fixed = known
        .iter()
        .filter(|k| !parameters.iter().any(|q| q.name == k.name()))
        .map(|k| {
            let v = pinned.get(k.name()).copied().unwrap_or(k.nominal());
            (k.name().to_string(), v)
        })
        .collect();
    Ok((parameters, fixed))
}

impl JobRequest {
    /// The external model's part of the spec: its declared parameters and responses.
    pub(super) fn external_part(&self) -> Result<ModelPart, FieldError> {
        let Some(ext) = &self.external else {
            return err(
                "external",
                "model 'external' needs an 'external' object declaring its parameters and responses",
            );
        };
        if self.parameters.is_some() {
            return err(
                "parameters",
                "an external model declares its parameters in external.parameters",
            );
        }
        if self.vehicle.is_some() {
            return err("vehicle", "an external model has no vehicle data");
        }
        if self.scenario.is_some() {
            return err("scenario", "an external model has no built-in scenarios");
        }
        if self.scenario_settings.is_some() {
            return err(
                "scenario_settings",
                "an external model has no built-in scenarios",
            );
        }
        if ext.parameters.is_empty() {
            return err("external.parameters", "declare at least one parameter");
        }
        let mut declared: Vec<(String, ParamRequest)> = Vec::new();
        for (i, p) in ext.parameters.iter().enumerate() {
            let f = format!("external.parameters[{i}]");
            let names = declared.iter().map(|(_, q)| q.name.as_str());
            declared.push(declared_parameter(&f, p, names)?);
        }
        let responses = declared_responses("external.responses", &ext.responses)?;
        let data = match &self.data {
            None => None,
            Some(v) => {
                if let Some((i, r)) = responses
                    .iter()
                    .enumerate()
                    .find(|(_, r)| declared.iter().any(|(_, q)| q.name == r.name))
                {
                    return err(
                        format!("external.responses[{i}].name"),
                        format!(
                            "'{}' names both a parameter and a response; the data's columns must tell them apart",
                            r.name
                        ),
                    );
                }
                let names: Vec<(String, String)> = declared
                    .iter()
                    .map(|(u, q)| (q.name.clone(), u.clone()))
                    .collect();
                Some(crate::runner::data::read(v, &names, &responses)?)
            }
        };
        let ranges = data.as_ref().map(|t| t.ranges(declared.len()));
        let mut parameters: Vec<ParamSpec> = Vec::new();
        let mut inferred = Vec::new();
        for (i, (unit, req)) in declared.iter().enumerate() {
            let f = format!("external.parameters[{i}]");
            let name = &req.name;
            let range = ranges.as_ref().map(|r| r[i]);
            // Without a plan, bounds a parameter does not declare come from its data.
            if let Some((lo, hi)) = range
                && req.levels.is_none()
                && req.scale != Some(ScaleKind::Levels)
                && (req.low.is_none() || req.high.is_none())
            {
                if req.low.is_none() && req.high.is_none() && lo >= hi {
                    return err(
                        format!("{f}.low"),
                        format!(
                            "declares no bounds and every row of data has {name} = {lo}; declare low and high"
                        ),
                    );
                }
                inferred.push(name.clone());
            }
            parameters.push(param_spec(
                &f,
                req,
                unit,
                range,
                (-MAX_EXTERNAL_VALUE, MAX_EXTERNAL_VALUE),
            )?);
        }
        Ok(ModelPart {
            model: EXTERNAL_MODEL.into(),
            parameters,
            fixed: BTreeMap::new(),
            vehicle: BTreeMap::new(),
            responses: responses.clone(),
            default_objectives: None,
            external: Some(ExternalSpec { responses }),
            scenario: None,
            scenario_settings: BTreeMap::new(),
            data: data.map(|t| (t, inferred)),
            simulator: None,
        })
    }

    /// A configured simulator command's part of the spec: its parameters (all by default, or
    /// the listed ones, optionally narrowed or held at a value; the others at their nominal)
    /// and its responses.
    pub(super) fn command_part(&self, def: &SimulatorDef) -> Result<ModelPart, FieldError> {
        if self.external.is_some() {
            return err(
                "external",
                format!(
                    "only model '{EXTERNAL_MODEL}' declares its own parameters and responses; '{}' is a configured simulator",
                    def.name
                ),
            );
        }
        if self.vehicle.is_some() {
            return err(
                "vehicle",
                format!("simulator '{}' has no vehicle data", def.name),
            );
        }
        let (parameters, fixed) =
            chosen_parameters(&def.name, &def.parameters, self.parameters.as_deref())?;
        Ok(ModelPart {
            model: def.name.clone(),
            parameters,
            fixed,
            vehicle: BTreeMap::new(),
            responses: def.responses.clone(),
            default_objectives: def.default_objectives.clone(),
            external: None,
            scenario: None,
            scenario_settings: BTreeMap::new(),
            data: None,
            simulator: Some(SimulatorSpec {
                kind: "command".into(),
                responses: def.responses.clone(),
            }),
        })
    }

    /// The built-in model's part of the spec: its parameters, vehicle data and responses.
    pub(super) fn builtin_part(&self, simulators: &Simulators) -> Result<ModelPart, FieldError> {
        if self.external.is_some() {
            return err(
                "external",
                format!(
                    "only model '{EXTERNAL_MODEL}' declares its own parameters and responses; '{}' is built in",
                    self.model
                ),
            );
        }
        let model = find_model(&self.model).ok_or_else(|| FieldError {
            field: "model".into(),
            message: format!(
                "unknown model '{}'; known: {}",
                self.model,
                models()
                    .iter()
                    .map(|m| m.info().name)
                    .chain(simulators.defs().iter().map(|d| d.name.as_str()))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        })?;
        let info = model.info();
        let (parameters, fixed) =
            chosen_parameters(info.name, &info.parameters, self.parameters.as_deref())?;
        let vehicle = vehicle_data(info, self.vehicle.as_ref())?;
        let (index, scenario) = find_scenario(info, self.scenario.as_deref())?;
        let scenario_settings = scenario_settings(scenario, self.scenario_settings.as_ref())?;
        Ok(ModelPart {
            model: info.name.into(),
            parameters,
            fixed,
            vehicle,
            responses: scenario
                .responses
                .iter()
                .map(|r| ResponseSpec {
                    name: r.name.into(),
                    unit: r.unit.into(),
                })
                .collect(),
            default_objectives: Some(objectives_to_spec(&scenario.default_objectives)),
            external: None,
            scenario: (index > 0 || self.scenario.is_some()).then(|| scenario.name.to_string()),
            scenario_settings,
            data: None,
            simulator: None,
        })
    }
}

#[cfg(test)]
mod series_tests {
    use super::*;
    use crate::core::score::Objectives;
    use crate::core::sim::SettingInfo;

    fn profile_scenario() -> ScenarioInfo {
        static X: [f64; 3] = [0.0, 1.0, 2.0];
        static Y: [f64; 3] = [0.0, 0.1, 0.0];
        ScenarioInfo {
            name: "road-profile",
            description: "test",
            settings: vec![SettingInfo {
                name: "road_profile",
                unit: "",
                description: "test",
                kind: SettingKind::Series {
                    x: ("distance", "m"),
                    y: ("height", "m"),
                    x_allowed: (0.0, 100.0),
                    y_allowed: (-1.0, 1.0),
                    max_points: 5,
                    default: (&X, &Y),
                },
            }],
            responses: Vec::new(),
            default_objectives: Objectives {
                handling: Vec::new(),
                comfort: Vec::new(),
            },
        }
    }

    fn given(v: serde_json::Value) -> BTreeMap<String, SettingSpec> {
        serde_json::from_value(v).unwrap()
    }

    #[test]
    fn a_series_setting_is_checked_naming_the_point_and_filled_with_its_default() {
        let sc = profile_scenario();
        // Default filled in when absent.
        let out = scenario_settings(&sc, None).unwrap();
        assert_eq!(
            out["road_profile"],
            SettingSpec::Series(SeriesSpec {
                x: vec![0.0, 1.0, 2.0],
                y: vec![0.0, 0.1, 0.0]
            })
        );
        // A good curve is kept as given.
        let ok = given(serde_json::json!({"road_profile": {"x": [0, 5], "y": [0, 0.2]}}));
        assert_eq!(
            scenario_settings(&sc, Some(&ok)).unwrap()["road_profile"],
            ok["road_profile"]
        );
        for (v, field, words) in [
            (
                serde_json::json!({"road_profile": {"x": [0, 5, 4], "y": [0, 0, 0]}}),
                "scenario_settings.road_profile.x[2]",
                "not above",
            ),
            (
                serde_json::json!({"road_profile": {"x": [0, 5], "y": [0, 2]}}),
                "scenario_settings.road_profile.y[1]",
                "[-1, 1]",
            ),
            (
                serde_json::json!({"road_profile": {"x": [0, 1, 2, 3, 4, 5], "y": [0, 0, 0, 0, 0, 0]}}),
                "scenario_settings.road_profile.x",
                "from 2 to 5",
            ),
            (
                serde_json::json!({"road_profile": 3}),
                "scenario_settings.road_profile",
                "must be a curve",
            ),
        ] {
            let e = scenario_settings(&sc, Some(&given(v.clone()))).unwrap_err();
            assert_eq!(e.field, field, "{v}");
            assert!(e.message.contains(words), "{v}: {}", e.message);
        }
        // A curve with an unknown key is not a curve (serde's untagged enum refuses it).
        assert!(
            serde_json::from_value::<BTreeMap<String, SettingSpec>>(
                serde_json::json!({"road_profile": {"x": [0, 1], "y": [0, 0], "z": [1]}})
            )
            .is_err()
        );
    }
}
