//! What jobs, simulator commands and tables of data declare, and its checks: parameters
//! (`ParamRequest` as sent, `ParamSpec` as validated and stored) and responses, external
//! declarations, objectives, and `FieldError`, the request field that is not acceptable.
//! Below `spec`, `command`, `data` and `csv`, and importing none of them, so that none of
//! those imports in a circle: `spec` validates jobs that use simulator commands and data
//! tables, which declare their parameters and responses with the checks here.

use serde::{Deserialize, Serialize};

use crate::core::doe::{Dimension, MAX_LEVELS, Scale, ScaleKind};
use crate::core::score::Sense;

/// The model name of a job whose samples are evaluated outside sprung (ask/tell); no simulator
/// command may take it.
pub const EXTERNAL_MODEL: &str = "external";

/// Most responses an external model may declare.
pub const MAX_EXTERNAL_RESPONSES: usize = 32;

/// Longest name of an external parameter or response.
pub const MAX_NAME_LEN: usize = 64;

/// Longest unit of an external parameter or response.
pub const MAX_UNIT_LEN: usize = 32;

/// Largest magnitude of an external parameter's bound or level.
pub const MAX_EXTERNAL_VALUE: f64 = 1e12;

/// A request field that is not acceptable, and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct FieldError {
    /// Path of the field, e.g. `parameters[1].low`.
    pub field: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

pub(crate) fn err<T>(
    field: impl Into<String>,
    message: impl Into<String>,
) -> Result<T, FieldError> {
    Err(FieldError {
        field: field.into(),
        message: message.into(),
    })
}

pub(crate) fn check_range(field: &str, v: f64, min: f64, max: f64) -> Result<(), FieldError> {
    if !v.is_finite() {
        return err(field, "must be a finite number");
    }
    if v < min || v > max {
        return err(
            field,
            format!("{v} is outside the allowed range [{min}, {max}]"),
        );
    }
    Ok(())
}

/// A varied parameter with its bounds in `unit`.
// Its schema in openapi.yaml is derived from this type (as read: what a stored job may hold),
// doc comments as the descriptions; so are the request structs' below.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ParamSpec {
    /// Name.
    pub name: String,
    /// SI unit symbol of the bounds.
    pub unit: String,
    /// Lower bound in `unit`.
    pub low: f64,
    /// Upper bound in `unit`.
    pub high: f64,
    /// How the plan's unit interval maps to the parameter (absent in jobs stored by older
    /// versions, meaning linear).
    #[serde(default)]
    pub scale: ScaleKind,
    /// The allowed values of a `levels` parameter, in `unit`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub levels: Option<Vec<f64>>,
}

impl ParamSpec {
    /// The parameter as a design dimension.
    pub fn dimension(&self) -> Dimension {
        let scale = match self.scale {
            ScaleKind::Log => Scale::Log,
            ScaleKind::Integer => Scale::Integer,
            ScaleKind::Levels => Scale::Levels(self.levels.clone().unwrap_or_default()),
            ScaleKind::Linear => Scale::Linear,
        };
        Dimension {
            name: self.name.clone(),
            low: self.low,
            high: self.high,
            scale,
        }
    }
}

/// A declared response with its unit, as stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ResponseSpec {
    /// Name.
    pub name: String,
    /// Unit.
    pub unit: String,
}

/// A model parameter to vary, or to hold at a `value`. Bounds are in the parameter's unit
/// (see the model's `parameters[].unit`), must lie within its `min_allowed`..`max_allowed`,
/// and `low` must be below `high`. A `levels` parameter takes one of the listed values
/// (strictly increasing, 2 to 10000 of them; give no `low`/`high`); an `integer` one any
/// whole number from `low` to `high`. The plan puts each discrete parameter's samples on
/// its levels as evenly as the sample count allows (distinct levels when there are at
/// least as many levels as samples), and recommendations are rounded to levels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ParamRequest {
    /// Model parameter name, e.g. `front_spring_stiffness_n_per_m`.
    #[schemars(extend("example" = "front_spring_stiffness_n_per_m"))]
    pub name: String,
    /// Lower bound in the parameter's unit. Default is the model's `default_low`.
    pub low: Option<f64>,
    /// Upper bound in the parameter's unit. Default is the model's `default_high`.
    pub high: Option<f64>,
    /// `linear` (uniform between the bounds), `log` (uniform in the logarithm, for a
    /// quantity spanning decades; needs low > 0), `integer` (whole numbers low..high;
    /// whole-number bounds), `levels` (the values in `levels`; implied when `levels` is
    /// given).
    #[schemars(extend("default" = "linear"))]
    pub scale: Option<ScaleKind>,
    /// Allowed values in the parameter's unit, strictly increasing.
    #[schemars(
        length(min = 2, max = MAX_LEVELS),
        extend("example" = [20000, 25000, 30000])
    )]
    pub levels: Option<Vec<f64>>,
    /// Holds the parameter at this value (in its unit) instead of varying it; then give
    /// no low, high, scale or levels. Returned in the job's `request.fixed`.
    pub value: Option<f64>,
}

/// The largest weight of an objective's term.
pub const MAX_TERM_WEIGHT: f64 = 1e6;

/// One weighted response term, as sent and stored.
// Its schema and `ObjectivesSpec`'s in openapi.yaml are derived from these types, doc
// comments as the descriptions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TermSpec {
    /// Name of one of the model's responses, e.g. `roll_angle_rms`.
    #[schemars(extend("example" = "roll_angle_rms"))]
    pub response: String,
    /// Weight of the term (dimensionless).
    #[schemars(range(min = 0, max = MAX_TERM_WEIGHT))]
    pub weight: f64,
    /// `maximize` or `minimize`.
    pub sense: Sense,
}

/// Handling and comfort scores, each a weighted sum of min-max normalised responses
/// (dimensionless). A `minimize` term contributes `weight * (1 - normalised)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ObjectivesSpec {
    /// Handling terms.
    #[schemars(length(min = 1))]
    pub handling: Vec<TermSpec>,
    /// Comfort terms.
    #[schemars(length(min = 1))]
    pub comfort: Vec<TermSpec>,
}

/// Either `low` and `high` (with an optional `scale`) or `levels`; bounds and levels within
/// ±1e12. In a job created from `data`, missing bounds are the data's smallest and largest
/// value.
// Its `unit` is an `Option` so that a missing one is refused by `check_unit` with its own
// message, and required in the schema, as the check has it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "ExternalParameter")]
pub struct ExternalParamRequest {
    /// Name (letters, digits, `_`, `-`, `.`).
    #[schemars(extend("pattern" = name_pattern()))]
    pub name: String,
    /// Unit symbol; `1` for a dimensionless index such as a knob position. No commas,
    /// brackets or quotes.
    #[schemars(required, length(min = 1, max = MAX_UNIT_LEN))]
    pub unit: Option<String>,
    /// Lower bound.
    #[schemars(range(min = -MAX_EXTERNAL_VALUE, max = MAX_EXTERNAL_VALUE))]
    pub low: Option<f64>,
    /// Upper bound.
    #[schemars(range(min = -MAX_EXTERNAL_VALUE, max = MAX_EXTERNAL_VALUE))]
    pub high: Option<f64>,
    /// As for built-in parameters; `integer` plans whole numbers only (knob positions).
    pub scale: Option<ScaleKind>,
    /// The allowed values, strictly increasing.
    #[schemars(length(min = 2, max = MAX_LEVELS))]
    pub levels: Option<Vec<f64>>,
}

/// A response of an external model, as sent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "ExternalResponse")]
pub struct ExternalResponseRequest {
    /// Any name but `sample_index`, each once.
    #[schemars(extend("pattern" = name_pattern()))]
    pub name: String,
    /// Unit symbol (no commas, brackets or quotes); results in CSV may repeat it in the
    /// header as `name [unit]`.
    #[schemars(required, length(min = 1, max = MAX_UNIT_LEN))]
    pub unit: Option<String>,
}

/// The names [`check_name`] accepts, as a regular expression (the schemas' `pattern`).
fn name_pattern() -> String {
    format!("^[A-Za-z0-9_.-]{{1,{MAX_NAME_LEN}}}$")
}

pub(crate) fn check_name(field: &str, name: &str) -> Result<(), FieldError> {
    if name.is_empty()
        || name.len() > MAX_NAME_LEN
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
    {
        return err(
            field,
            format!("'{name}' is not a name: 1 to {MAX_NAME_LEN} letters, digits, '_', '-' or '.'"),
        );
    }
    Ok(())
}

pub(crate) fn check_unit(field: &str, unit: &Option<String>) -> Result<String, FieldError> {
    let Some(u) = unit else {
        return err(field, "needs a unit (use \"1\" for a dimensionless index)");
    };
    if u.is_empty()
        || u.len() > MAX_UNIT_LEN
        || u.trim() != u
        || u.chars().any(|c| c.is_control() || ",[]\"".contains(c))
    {
        return err(
            field,
            format!(
                "'{u}' is not a unit: 1 to {MAX_UNIT_LEN} characters without commas, brackets, quotes or surrounding spaces (\"1\" for dimensionless)"
            ),
        );
    }
    Ok(u.clone())
}

/// One declared parameter (field `f`) of an external model or a configured simulator
/// command: its name (not one of `earlier`) and unit checked, and its unit and its bounds,
/// scale and levels as a request, which `param_spec` checks (for an external job, once its
/// data has given the bounds the declaration leaves out).
pub(crate) fn declared_parameter<'a>(
    f: &str,
    p: &ExternalParamRequest,
    mut earlier: impl Iterator<Item = &'a str>,
) -> Result<(String, ParamRequest), FieldError> {
    check_name(&format!("{f}.name"), &p.name)?;
    if earlier.any(|q| q == p.name) {
        return err(
            format!("{f}.name"),
            format!("parameter '{}' is declared twice", p.name),
        );
    }
    let unit = check_unit(&format!("{f}.unit"), &p.unit)?;
    let req = ParamRequest {
        name: p.name.clone(),
        low: p.low,
        high: p.high,
        scale: p.scale,
        levels: p.levels.clone(),
        value: None,
    };
    Ok((unit, req))
}

/// Validates declared parameters (of an external model or a configured simulator command):
/// names, units, bounds, scales and levels; fields are named `{prefix}[i].field`.
pub fn declared_parameters(
    prefix: &str,
    params: &[ExternalParamRequest],
) -> Result<Vec<ParamSpec>, FieldError> {
    let mut parameters: Vec<ParamSpec> = Vec::new();
    for (i, p) in params.iter().enumerate() {
        let f = format!("{prefix}[{i}]");
        let (unit, req) = declared_parameter(&f, p, parameters.iter().map(|q| q.name.as_str()))?;
        parameters.push(param_spec(
            &f,
            &req,
            &unit,
            None,
            (-MAX_EXTERNAL_VALUE, MAX_EXTERNAL_VALUE),
        )?);
    }
    Ok(parameters)
}

/// Validates declared responses: between 1 and [`MAX_EXTERNAL_RESPONSES`], named, with units,
/// none twice and none called `sample_index`.
pub fn declared_responses(
    prefix: &str,
    list: &[ExternalResponseRequest],
) -> Result<Vec<ResponseSpec>, FieldError> {
    if !(1..=MAX_EXTERNAL_RESPONSES).contains(&list.len()) {
        return err(
            prefix,
            format!(
                "declare between 1 and {MAX_EXTERNAL_RESPONSES} responses, got {}",
                list.len()
            ),
        );
    }
    let mut responses: Vec<ResponseSpec> = Vec::new();
    for (i, r) in list.iter().enumerate() {
        let f = format!("{prefix}[{i}]");
        check_name(&format!("{f}.name"), &r.name)?;
        if responses.iter().any(|q| q.name == r.name) || r.name == "sample_index" {
            return err(
                format!("{f}.name"),
                format!("response '{}' is declared twice or reserved", r.name),
            );
        }
        let unit = check_unit(&format!("{f}.unit"), &r.unit)?;
        responses.push(ResponseSpec {
            name: r.name.clone(),
            unit,
        });
    }
    Ok(responses)
}

/// Validates one varied parameter's bounds and scale against the model's limits.
pub(crate) fn param_spec(
    f: &str,
    p: &ParamRequest,
    unit: &str,
    defaults: Option<(f64, f64)>,
    (min_allowed, max_allowed): (f64, f64),
) -> Result<ParamSpec, FieldError> {
    let scale = p.scale.unwrap_or(if p.levels.is_some() {
        ScaleKind::Levels
    } else {
        ScaleKind::Linear
    });
    let (low, high, levels) = match scale {
        ScaleKind::Linear | ScaleKind::Log | ScaleKind::Integer => {
            if p.levels.is_some() {
                return err(
                    format!("{f}.levels"),
                    format!("levels need scale 'levels' (or no scale), not '{scale}'"),
                );
            }
            let (low, high) = match (p.low, p.high, defaults) {
                (Some(l), Some(h), _) => (l, h),
                (l, h, Some((dl, dh))) => (l.unwrap_or(dl), h.unwrap_or(dh)),
                (None, _, None) => {
                    return err(
                        format!("{f}.low"),
                        "needs low and high (or a list of levels)",
                    );
                }
                (_, None, None) => {
                    return err(
                        format!("{f}.high"),
                        "needs low and high (or a list of levels)",
                    );
                }
            };
            check_range(&format!("{f}.low"), low, min_allowed, max_allowed)?;
            check_range(&format!("{f}.high"), high, min_allowed, max_allowed)?;
            if low >= high {
                return err(
                    format!("{f}.low"),
                    format!("low ({low}) must be below high ({high})"),
                );
            }
            if scale == ScaleKind::Log && low <= 0.0 {
                return err(
                    format!("{f}.low"),
                    format!("a log scale needs low > 0, got {low}"),
                );
            }
            if scale == ScaleKind::Integer {
                for (name, v) in [("low", low), ("high", high)] {
                    if v.fract() != 0.0 {
                        return err(
                            format!("{f}.{name}"),
                            format!("an integer scale needs whole-number bounds, got {v}"),
                        );
                    }
                }
                if high - low >= MAX_LEVELS as f64 {
                    return err(
                        format!("{f}.high"),
                        format!("an integer scale may have at most {MAX_LEVELS} levels"),
                    );
                }
            }
            (low, high, None)
        }
        ScaleKind::Levels => {
            if p.low.is_some() || p.high.is_some() {
                return err(
                    format!("{f}.levels"),
                    "a levels parameter takes its bounds from its levels; leave low and high out",
                );
            }
            let Some(levels) = p.levels.clone() else {
                return err(
                    format!("{f}.levels"),
                    "scale 'levels' needs the list of levels",
                );
            };
            if !(2..=MAX_LEVELS).contains(&levels.len()) {
                return err(
                    format!("{f}.levels"),
                    format!(
                        "give between 2 and {MAX_LEVELS} levels, got {}",
                        levels.len()
                    ),
                );
            }
            for (k, v) in levels.iter().enumerate() {
                check_range(&format!("{f}.levels[{k}]"), *v, min_allowed, max_allowed)?;
            }
            if let Some(k) = levels.windows(2).position(|w| w[0] >= w[1]) {
                return err(
                    format!("{f}.levels[{}]", k + 1),
                    "levels must be strictly increasing",
                );
            }
            (levels[0], levels[levels.len() - 1], Some(levels))
        }
    };
    Ok(ParamSpec {
        name: p.name.clone(),
        unit: unit.into(),
        low,
        high,
        scale,
        levels,
    })
}

/// Checks objectives against the responses they may use: at least one term per score, known
/// responses, weights in [0, 1e6], senses `maximize` or `minimize`.
pub fn check_objectives(
    prefix: &str,
    o: &ObjectivesSpec,
    responses: &[ResponseSpec],
) -> Result<(), FieldError> {
    let part_responses = responses;
    for (which, terms) in [("handling", &o.handling), ("comfort", &o.comfort)] {
        if terms.is_empty() {
            return err(format!("{prefix}.{which}"), "needs at least one term");
        }
        for (i, t) in terms.iter().enumerate() {
            let f = format!("{prefix}.{which}[{i}]");
            if !part_responses.iter().any(|r| r.name == t.response) {
                return err(
                    format!("{f}.response"),
                    format!(
                        "unknown response '{}'; known: {}",
                        t.response,
                        part_responses
                            .iter()
                            .map(|r| r.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                );
            }
            check_range(&format!("{f}.weight"), t.weight, 0.0, MAX_TERM_WEIGHT)?;
        }
    }
    Ok(())
}
