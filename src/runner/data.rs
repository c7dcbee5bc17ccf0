//! Jobs created from data a team already has: the `data` of an external job, CSV text with a
//! header row (`name [unit]` for each declared parameter and response) or an array of JSON row
//! objects, read against the declaration, checked against the parameters' bounds and levels,
//! and grouped into samples (rows with the same parameter values are repeats of one sample).

use std::collections::HashMap;

use serde_json::Value;

use super::csv;
use super::declare::{FieldError, ParamSpec, ResponseSpec};
use crate::core::doe::ScaleKind;

/// One row of data, in the declaration's order.
#[derive(Debug, Clone, PartialEq)]
pub struct DataRow {
    /// Where the row came from, for errors (`data.line[3]`, `data[2]`).
    pub field: String,
    /// Parameter values, one per declared parameter.
    pub params: Vec<f64>,
    /// Response values, one per declared response.
    pub responses: Vec<f64>,
}

/// The rows of a job's data.
#[derive(Debug, Clone, PartialEq)]
pub struct DataTable {
    /// `csv` or `rows` (JSON).
    pub format: &'static str,
    /// The rows in order.
    pub rows: Vec<DataRow>,
}

/// One distinct parameter setting and every measurement of it, in the order given.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportedSample {
    /// Parameter values in real units, one per declared parameter.
    pub params: Vec<f64>,
    /// Response values per measurement, one per declared response.
    pub measurements: Vec<Vec<f64>>,
}

fn err<T>(field: impl Into<String>, message: impl Into<String>) -> Result<T, FieldError> {
    Err(FieldError {
        field: field.into(),
        message: message.into(),
    })
}

fn expected(params: &[(String, String)], responses: &[ResponseSpec]) -> String {
    let p: Vec<&str> = params.iter().map(|(n, _)| n.as_str()).collect();
    let r: Vec<&str> = responses.iter().map(|r| r.name.as_str()).collect();
    format!(
        "the declared parameters ({}) and responses ({})",
        p.join(", "),
        r.join(", ")
    )
}

/// Reads `data` against the declared parameters `(name, unit)` and responses: CSV text whose
/// header names each of them once (as `name` or `name [unit]`, the unit matching the declared
/// one), or an array of objects with a number for each of them. Nothing else is accepted.
pub fn read(
    data: &Value,
    params: &[(String, String)],
    responses: &[ResponseSpec],
) -> Result<DataTable, FieldError> {
    // Column j < params.len() is parameter j, else response j - params.len().
    let names: Vec<(&str, &str, &str)> = params
        .iter()
        .map(|(n, u)| (n.as_str(), u.as_str(), "parameter"))
        .chain(
            responses
                .iter()
                .map(|r| (r.name.as_str(), r.unit.as_str(), "response")),
        )
        .collect();
    let split = |values: Vec<f64>, field: String| {
        let (p, r) = values.split_at(params.len());
        DataRow {
            field,
            params: p.to_vec(),
            responses: r.to_vec(),
        }
    };
    match data {
        Value::String(text) => {
            let table = csv::read(text, "data.", "data")?;
            let mut order: Vec<usize> = Vec::new();
            for (k, c) in table.columns.iter().enumerate() {
                let f = format!("data.header[{k}]");
                let Some(j) = names.iter().position(|(n, _, _)| *n == c.name) else {
                    return err(
                        f,
                        format!(
                            "unknown column '{}'; expected {}",
                            c.name,
                            expected(params, responses)
                        ),
                    );
                };
                if order.contains(&j) {
                    return err(f, format!("column '{}' appears twice", c.name));
                }
                let (name, unit, kind) = names[j];
                if let Some(u) = &c.unit
                    && u != unit
                {
                    return err(
                        f,
                        format!(
                            "unit '{u}' of {kind} '{name}' does not match the declared '{unit}'"
                        ),
                    );
                }
                order.push(j);
            }
            if let Some((name, _, kind)) = names
                .iter()
                .enumerate()
                .find(|(j, _)| !order.contains(j))
                .map(|(_, n)| *n)
            {
                return err(
                    "data.header",
                    format!("missing a column for {kind} '{name}'"),
                );
            }
            let mut rows = Vec::with_capacity(table.rows.len());
            for (n, cells) in &table.rows {
                let f = format!("data.line[{n}]");
                let mut values = vec![0.0; names.len()];
                for (cell, &j) in cells.iter().zip(&order) {
                    values[j] = csv::number(format!("{f}.{}", names[j].0), cell)?;
                }
                rows.push(split(values, f));
            }
            Ok(DataTable {
                format: "csv",
                rows,
            })
        }
        Value::Array(items) => {
            if items.is_empty() {
                return err("data", "give at least one row");
            }
            let mut rows = Vec::with_capacity(items.len());
            for (i, item) in items.iter().enumerate() {
                let f = format!("data[{i}]");
                let Some(obj) = item.as_object() else {
                    return err(
                        f,
                        "must be a JSON object with a number per parameter and response",
                    );
                };
                if let Some(k) = obj.keys().find(|k| !names.iter().any(|(n, _, _)| n == k)) {
                    return err(
                        format!("{f}.{k}"),
                        format!("unknown name; expected {}", expected(params, responses)),
                    );
                }
                let mut values = Vec::with_capacity(names.len());
                for (name, _, kind) in &names {
                    let v = match obj.get(*name) {
                        None => {
                            return err(
                                format!("{f}.{name}"),
                                format!("missing: every {kind} needs a value"),
                            );
                        }
                        Some(x) => match x.as_f64() {
                            Some(v) if v.is_finite() => v,
                            _ => {
                                return err(
                                    format!("{f}.{name}"),
                                    format!("must be a finite number, got {x}"),
                                );
                            }
                        },
                    };
                    values.push(v);
                }
                rows.push(split(values, f));
            }
            Ok(DataTable {
                format: "rows",
                rows,
            })
        }
        _ => err(
            "data",
            "must be CSV text (a string with a header row) or an array of row objects",
        ),
    }
}

impl DataTable {
    /// The smallest and largest value of each parameter column.
    pub fn ranges(&self, n_params: usize) -> Vec<(f64, f64)> {
        (0..n_params)
            .map(|j| {
                self.rows
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
                        (lo.min(r.params[j]), hi.max(r.params[j]))
                    })
            })
            .collect()
    }

    /// Checks every parameter value against its declared bounds, integer scale or levels, and
    /// groups rows with equal parameter values into one sample each (first occurrence order).
    pub fn samples(&self, params: &[ParamSpec]) -> Result<Vec<ImportedSample>, FieldError> {
        for row in &self.rows {
            for (p, &x) in params.iter().zip(&row.params) {
                let f = format!("{}.{}", row.field, p.name);
                match (&p.levels, p.scale) {
                    (Some(levels), _) => {
                        if !levels.contains(&x) {
                            let shown: Vec<String> =
                                levels.iter().take(20).map(|v| v.to_string()).collect();
                            let more = if levels.len() > 20 { ", ..." } else { "" };
                            return err(
                                f,
                                format!(
                                    "{x} is not one of the declared levels of {} [{}{more}]",
                                    p.name,
                                    shown.join(", ")
                                ),
                            );
                        }
                    }
                    (None, scale) => {
                        if !(p.low..=p.high).contains(&x) {
                            return err(
                                f,
                                format!(
                                    "{x} is outside the declared bounds [{}, {}] of {}",
                                    p.low, p.high, p.name
                                ),
                            );
                        }
                        if scale == ScaleKind::Integer && x.fract() != 0.0 {
                            return err(
                                f,
                                format!("{x} is not a whole number; {} has scale integer", p.name),
                            );
                        }
                    }
                }
            }
        }
        let mut out: Vec<ImportedSample> = Vec::new();
        let mut seen: HashMap<Vec<u64>, usize> = HashMap::new();
        for row in &self.rows {
            // +0.0 turns -0.0 into 0.0, so that the two are one setting.
            let key: Vec<u64> = row.params.iter().map(|v| (v + 0.0).to_bits()).collect();
            match seen.get(&key) {
                Some(&i) => out[i].measurements.push(row.responses.clone()),
                None => {
                    seen.insert(key, out.len());
                    out.push(ImportedSample {
                        params: row.params.clone(),
                        measurements: vec![row.responses.clone()],
                    });
                }
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn declared() -> (Vec<(String, String)>, Vec<ResponseSpec>) {
        (
            vec![("k".into(), "N/m".into()), ("knob".into(), "1".into())],
            vec![ResponseSpec {
                name: "roll".into(),
                unit: "rad".into(),
            }],
        )
    }

    fn specs() -> Vec<ParamSpec> {
        vec![
            ParamSpec {
                name: "k".into(),
                unit: "N/m".into(),
                low: 10.0,
                high: 20.0,
                scale: ScaleKind::Linear,
                levels: None,
            },
            ParamSpec {
                name: "knob".into(),
                unit: "1".into(),
                low: 1.0,
                high: 3.0,
                scale: ScaleKind::Levels,
                levels: Some(vec![1.0, 2.0, 3.0]),
            },
        ]
    }

    fn field(data: Value) -> String {
        let (p, r) = declared();
        match read(&data, &p, &r) {
            Err(e) => e.field,
            Ok(t) => t.samples(&specs()).unwrap_err().field,
        }
    }

    #[test]
    fn csv_columns_in_any_order_become_rows_and_repeats_group_into_samples() {
        let (p, r) = declared();
        let t = read(
            &Value::from("roll [rad],knob,k [N/m]\n0.5,2,10\n0.25,3,20\n0.75,2,10.0\n"),
            &p,
            &r,
        )
        .unwrap();
        assert_eq!(t.rows[0].params, vec![10.0, 2.0]);
        assert_eq!(t.rows[0].responses, vec![0.5]);
        assert_eq!(t.rows[2].field, "data.line[4]");
        assert_eq!(t.ranges(2), vec![(10.0, 20.0), (2.0, 3.0)]);
        let s = t.samples(&specs()).unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].measurements, vec![vec![0.5], vec![0.75]]);
        assert_eq!(s[1].params, vec![20.0, 3.0]);
        let json = read(
            &serde_json::json!([{"k": 10, "knob": 2, "roll": 0.5}, {"roll": 0.75, "knob": 2, "k": 10}]),
            &p,
            &r,
        )
        .unwrap();
        assert_eq!(json.format, "rows");
        assert_eq!(json.samples(&specs()).unwrap().len(), 1);
    }

    #[test]
    fn bad_data_names_the_row_and_column() {
        for (data, f) in [
            (Value::from("k [N/mm],knob,roll\n10,2,1"), "data.header[0]"),
            (Value::from("k,knob,roll,x\n10,2,1,1"), "data.header[3]"),
            (Value::from("k,knob,roll,k\n10,2,1,1"), "data.header[3]"),
            (Value::from("k,roll\n10,1"), "data.header"),
            (
                Value::from("k,knob,roll\n10,2,1\n10,2,abc"),
                "data.line[3].roll",
            ),
            (
                Value::from("k,knob,roll\n10,2,1\n20.5,2,1"),
                "data.line[3].k",
            ),
            (Value::from("k,knob,roll\n10,2.5,1"), "data.line[2].knob"),
            (Value::from("k,knob,roll\n"), "data"),
            (serde_json::json!([{"k": 10, "knob": 2}]), "data[0].roll"),
            (
                serde_json::json!([{"k": 10, "knob": 2, "roll": 1, "z": 1}]),
                "data[0].z",
            ),
            (
                serde_json::json!([{"k": 10, "knob": 4, "roll": 1}]),
                "data[0].knob",
            ),
            (serde_json::json!([1]), "data[0]"),
            (serde_json::json!([]), "data"),
            (serde_json::json!({"k": 1}), "data"),
        ] {
            assert_eq!(field(data.clone()), f, "{data}");
        }
    }

    #[test]
    fn an_integer_parameter_takes_only_whole_numbers() {
        let mut s = specs();
        s[0].scale = ScaleKind::Integer;
        let (p, r) = declared();
        let t = read(&Value::from("k,knob,roll\n11.5,2,1"), &p, &r).unwrap();
        let e = t.samples(&s).unwrap_err();
        assert_eq!(e.field, "data.line[2].k");
        assert!(e.message.contains("whole number"), "{}", e.message);
    }
}
