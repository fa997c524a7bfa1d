//! Reading a "wide" CSV table — a header row of treatment names, then one column of values
//! per treatment — the layout `ScottKnottESD::sk_esd` takes as a data frame.
//!
//! Deliberately small: comma-separated, optional surrounding double quotes on names, no
//! quoted commas. Empty cells and `NA` are missing values, so columns may differ in length.

use crate::error::{Error, Result};

/// Parses a wide CSV table into `(name, values)` columns in header order.
///
/// # Errors
/// [`Error::Csv`] with the line number for an empty file, an empty or repeated name, a row
/// with more cells than the header, or a cell that is not a number.
pub fn read_wide_csv(text: &str) -> Result<Vec<(String, Vec<f64>)>> {
    // a byte-order mark (spreadsheets write one) is not part of the first name
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty());
    let (header_line, header) = lines.next().ok_or(Error::Csv {
        line: 1,
        message: "the file is empty; expected a header row of treatment names".into(),
    })?;
    let mut columns: Vec<(String, Vec<f64>)> = Vec::new();
    for cell in header.split(',') {
        let name = unquote(cell.trim());
        if name.is_empty() {
            return Err(Error::Csv {
                line: header_line,
                message: format!("column {} has an empty name", columns.len() + 1),
            });
        }
        if columns.iter().any(|(n, _)| n == name) {
            return Err(Error::Csv {
                line: header_line,
                message: format!("treatment name {name:?} appears twice"),
            });
        }
        columns.push((name.to_owned(), Vec::new()));
    }
    for (line, row) in lines {
        let cells: Vec<&str> = row.split(',').collect();
        if cells.len() > columns.len() {
            return Err(Error::Csv {
                line,
                message: format!(
                    "{} cells but the header names {} treatments",
                    cells.len(),
                    columns.len()
                ),
            });
        }
        for (cell, (name, values)) in cells.iter().zip(columns.iter_mut()) {
            let cell = unquote(cell.trim());
            if cell.is_empty() || cell == "NA" {
                continue;
            }
            let v: f64 = cell.parse().map_err(|_| Error::Csv {
                line,
                message: format!("column {name:?}: expected a number, got {cell:?}"),
            })?;
            values.push(v);
        }
    }
    Ok(columns)
}

fn unquote(s: &str) -> &str {
    s.strip_prefix('"')
        .and_then(|s| s.strip_suffix('"'))
        .unwrap_or(s)
}
