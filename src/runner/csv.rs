//! The one CSV reader of posted tables (results of external jobs, data of jobs created from
//! data): a header row whose cells are `name` or `name [unit]`, then rows of cells. Plain
//! comma-separated cells, surrounding quotes and spaces trimmed, no quoted commas (the tables
//! are numeric). Errors name `header[k]` or `line[n]`, `n` the 1-based line of the text.

use super::declare::FieldError;

/// One header cell: a column name and the unit written after it in brackets, if any.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Name.
    pub name: String,
    /// Unit in brackets, when given.
    pub unit: Option<String>,
}

/// A table read from CSV text.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Header cells in order.
    pub columns: Vec<Column>,
    /// `(1-based line, cells)` per non-blank row, each with as many cells as the header.
    pub rows: Vec<(usize, Vec<String>)>,
}

fn field_err(field: String, message: impl Into<String>) -> FieldError {
    FieldError {
        field,
        message: message.into(),
    }
}

/// Reads `text` (a UTF-8 byte-order mark, CRLF line ends and blank lines are allowed). Fields
/// of errors start with `prefix` (`""` or `"data."`); `whole` names the text itself (`body`,
/// `data`) for an empty text or one with a header but no rows.
pub fn read(text: &str, prefix: &str, whole: &str) -> Result<Table, FieldError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        return Err(field_err(whole.into(), "empty CSV: expected a header row"));
    };
    let cell = |c: &str| c.trim().trim_matches('"').trim().to_string();
    let mut columns = Vec::new();
    for (k, h) in header.split(',').map(cell).enumerate() {
        let column = match h.split_once('[') {
            Some((n, rest)) => {
                let Some(u) = rest.strip_suffix(']') else {
                    return Err(field_err(
                        format!("{prefix}header[{k}]"),
                        format!("'{h}' is not 'name' or 'name [unit]'"),
                    ));
                };
                Column {
                    name: n.trim().to_string(),
                    unit: Some(u.trim().to_string()),
                }
            }
            None => Column {
                name: h.clone(),
                unit: None,
            },
        };
        columns.push(column);
    }
    let mut rows = Vec::new();
    for (n, line) in lines {
        let cells: Vec<String> = line.split(',').map(cell).collect();
        if cells.len() != columns.len() {
            return Err(field_err(
                format!("{prefix}line[{n}]"),
                format!("{} cells; the header has {}", cells.len(), columns.len()),
            ));
        }
        rows.push((n, cells));
    }
    if rows.is_empty() {
        return Err(field_err(whole.into(), "the CSV has a header but no rows"));
    }
    Ok(Table { columns, rows })
}

/// A cell as a finite number, or an error naming `field`.
pub fn number(field: String, cell: &str) -> Result<f64, FieldError> {
    cell.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| field_err(field, format!("'{cell}' is not a finite number")))
}

/// A CSV cell as written: quoted (RFC 4180) when it holds a comma, a quote or a line break.
pub fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_split_into_names_and_units_and_rows_keep_their_line_numbers() {
        let t = read(
            "\u{feff}a [m], \"b\" ,c [N s/m]\r\n\r\n1,2,3\n4,5,6\n",
            "",
            "body",
        )
        .unwrap();
        assert_eq!(t.columns[0].unit.as_deref(), Some("m"));
        assert_eq!(
            (t.columns[1].name.as_str(), &t.columns[1].unit),
            ("b", &None)
        );
        assert_eq!(t.columns[2].unit.as_deref(), Some("N s/m"));
        assert_eq!(t.rows[0].0, 3);
        assert_eq!(t.rows[1], (4, vec!["4".into(), "5".into(), "6".into()]));
    }

    #[test]
    fn errors_carry_the_prefix() {
        let f = |text: &str| read(text, "data.", "data").unwrap_err().field;
        assert_eq!(f(""), "data");
        assert_eq!(f("a,b\n"), "data");
        assert_eq!(f("a,b [m\n1,2"), "data.header[1]");
        assert_eq!(f("a,b\n1,2\n1"), "data.line[3]");
        assert_eq!(number("x".into(), "NaN").unwrap_err().field, "x");
        assert_eq!(quote("a,\"b\""), "\"a,\"\"b\"\"\"");
    }
}
