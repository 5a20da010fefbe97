//! Reading numeric CSV rows with line numbers, skipping and reporting bad ones.

use std::io::{Read, Write};

use anyhow::{Context, Result, bail};

/// One parsed row: its 1-based line number and the requested columns
/// (`None` for an empty optional cell).
pub struct Row {
    pub line: u64,
    pub values: Vec<Option<f64>>,
}

/// A column the input must (or may) have.
pub struct Column {
    pub name: &'static str,
    pub required: bool,
    /// Whether NaN / infinity is a value (depth: "no return") or a bad row.
    pub allow_non_finite: bool,
}

/// Rows read, and the lines of those that were skipped.
pub struct Rows {
    pub rows: Vec<Row>,
    pub skipped: Vec<u64>,
}

/// Reads `input` (named `name` in messages), reporting bad rows on `diag`
/// with their line numbers and keeping the rest.
pub fn read(input: impl Read, name: &str, columns: &[Column], diag: &mut impl Write) -> Result<Rows> {
    let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).flexible(true).from_reader(input);
    let header = reader.headers().with_context(|| format!("{name}: cannot read the header line"))?.clone();
    let mut index = Vec::with_capacity(columns.len());
    for c in columns {
        let pos = header.iter().position(|h| h == c.name);
        if pos.is_none() && c.required {
            let want: Vec<_> = columns.iter().map(|c| c.name).collect();
            bail!(
                "{name}: header has no column `{}` (expected {}; found {})",
                c.name,
                want.join(","),
                header.iter().collect::<Vec<_>>().join(",")
            );
        }
        index.push(pos);
    }
    let ignored: Vec<_> = header.iter().filter(|h| !columns.iter().any(|c| c.name == *h)).collect();
    if !ignored.is_empty() {
        writeln!(diag, "{name}: ignoring column(s) {}", ignored.join(","))?;
    }
    let mut rows = Vec::new();
    let mut skipped = Vec::new();
    for record in reader.records() {
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                let line = e.position().map_or(0, |p| p.line());
                writeln!(diag, "{name}:{line}: skipped: {e}")?;
                skipped.push(line);
                continue;
            }
        };
        let line = record.position().map_or(0, |p| p.line());
        if record.len() != header.len() {
            writeln!(diag, "{name}:{line}: skipped: {} fields, the header has {}", record.len(), header.len())?;
            skipped.push(line);
            continue;
        }
        let mut values = Vec::with_capacity(columns.len());
        let mut bad = None;
        for (c, pos) in columns.iter().zip(&index) {
            let cell = pos.and_then(|p| record.get(p)).unwrap_or("");
            if cell.is_empty() {
                if c.required {
                    bad = Some(format!("column `{}` is empty", c.name));
                    break;
                }
                values.push(None);
                continue;
            }
            match cell.parse::<f64>() {
                Ok(v) if v.is_finite() || c.allow_non_finite => values.push(Some(v)),
                Ok(v) => {
                    bad = Some(format!("column `{}` = {v} is not a finite number", c.name));
                    break;
                }
                Err(_) => {
                    bad = Some(format!("column `{}` = '{cell}' is not a number", c.name));
                    break;
                }
            }
        }
        match bad {
            Some(why) => {
                writeln!(diag, "{name}:{line}: skipped: {why}")?;
                skipped.push(line);
            }
            None => rows.push(Row { line, values }),
        }
    }
    Ok(Rows { rows, skipped })
}

/// A number in the shortest form that parses back to the identical `f64`
/// (Rust's round-trip formatting), so no precision is lost: 0.2 stays 0.2
/// and 1/3 prints all 16 digits. Very small and very large magnitudes use
/// exponent notation (`2.220446049250313e-16`), which every CSV reader parses.
pub fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 {
        "0".to_owned() // also folds -0
    } else if (1e-5..1e16).contains(&a) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn numbers_round_trip_exactly() {
        for x in [0.2, 1.0 / 3.0, -2.5e-7, 1e300, 123456.789, f64::MIN_POSITIVE, 2.220446049250313e-16] {
            assert_eq!(num(x).parse::<f64>().unwrap(), x, "{}", num(x));
        }
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(0.2), "0.2");
        assert_eq!(num(2.220446049250313e-16), "2.220446049250313e-16");
        assert_eq!(num(1.0 / 3.0), "0.3333333333333333");
    }
}
