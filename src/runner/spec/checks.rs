//! Checks shared by jobs, simulator commands and queries: names and units of declared
//! parameters and responses, objectives against responses, ratio lists.

use super::model::param_spec;
use super::*;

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

pub(super) fn check_unit(field: &str, unit: &Option<String>) -> Result<String, FieldError> {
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
pub(super) fn declared_parameter<'a>(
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
            check_range(&format!("{f}.weight"), t.weight, 0.0, 1e6)?;
        }
    }
    Ok(())
}

/// Parses `"0.8:0.2,0.5:0.5"` into ratios (the query form).
pub fn parse_ratio_list(field: &str, s: &str) -> Result<Vec<RatioSpec>, FieldError> {
    let mut out = Vec::new();
    for (i, part) in s.split(',').enumerate() {
        let f = format!("{field}[{i}]");
        let Some((h, c)) = part.trim().split_once(':') else {
            return err(
                f,
                format!("'{part}' is not of the form handling:comfort, e.g. 0.8:0.2"),
            );
        };
        let h: f64 = h
            .trim()
            .parse()
            .or_else(|_| err(&f, format!("'{h}' is not a number")))?;
        let c: f64 = c
            .trim()
            .parse()
            .or_else(|_| err(&f, format!("'{c}' is not a number")))?;
        out.push(RatioSpec {
            handling: h,
            comfort: c,
        });
    }
    validate_ratios(field, &out)?;
    Ok(out)
}

/// Each ratio in [0, 1] and summing to 1; between 1 and [`MAX_RATIOS`] of them.
pub fn validate_ratios(field: &str, ratios: &[RatioSpec]) -> Result<(), FieldError> {
    if ratios.is_empty() || ratios.len() > MAX_RATIOS {
        return err(
            field,
            format!(
                "give between 1 and {MAX_RATIOS} ratios, got {}",
                ratios.len()
            ),
        );
    }
    for (i, r) in ratios.iter().enumerate() {
        check_range(&format!("{field}[{i}].handling"), r.handling, 0.0, 1.0)?;
        check_range(&format!("{field}[{i}].comfort"), r.comfort, 0.0, 1.0)?;
        if (r.handling + r.comfort - 1.0).abs() > RATIO_SUM_TOLERANCE {
            return err(
                format!("{field}[{i}]"),
                format!(
                    "handling + comfort must be 1, got {} + {} = {}",
                    r.handling,
                    r.comfort,
                    r.handling + r.comfort
                ),
            );
        }
    }
    Ok(())
}
