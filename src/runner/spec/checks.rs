//! Checks of ratios shared by jobs and queries: a ratio list's query form, and a list's sums and
//! duplicates. (The checks of declared parameters, responses and objectives, which simulator
//! commands share, are `runner::declare`'s.)

use super::*;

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
