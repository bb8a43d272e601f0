//! Which column of a file is which signal: `SIGNAL=COLUMN[*SCALE],...`, where COLUMN is a text
//! column's header (or its number in a file without a header), a MATLAB variable, or
//! `VAR[:,K]` / `VAR(:,K)` for column K (from 1) of a matrix variable, and SCALE a factor into
//! the signal's SI unit. Selecting them from a [`Source`] checks everything a record needs:
//! the columns exist, hold finite numbers, have one length, and the time increases.

use std::fmt;

use crate::{DataError, Format, RowUnit, Source};

/// Where one signal comes from.
#[derive(Clone, Debug, PartialEq)]
pub struct ColumnRef {
    /// The text column or MATLAB variable.
    pub variable: String,
    /// Column of a matrix variable, from 1.
    pub column: Option<usize>,
    /// Factor into the signal's SI unit.
    pub scale: f64,
}

impl fmt::Display for ColumnRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.variable)?;
        if let Some(k) = self.column {
            write!(f, "[:,{k}]")?;
        }
        if self.scale != 1.0 {
            write!(f, "*{}", self.scale)?;
        }
        Ok(())
    }
}

/// Signals and their columns, in the order given.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ColumnMap {
    /// (signal, column) pairs.
    pub entries: Vec<(String, ColumnRef)>,
}

/// Split `text` at commas outside brackets.
fn split_top_level(text: &str) -> Vec<&str> {
    let (mut depth, mut start, mut parts) = (0i32, 0, Vec::new());
    for (i, c) in text.char_indices() {
        match c {
            '[' | '(' => depth += 1,
            ']' | ')' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&text[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&text[start..]);
    parts
}

impl ColumnRef {
    /// Parse `COLUMN[*SCALE]`.
    fn parse(text: &str) -> Result<Self, String> {
        let (column, scale) = match text.rsplit_once('*') {
            Some((c, s)) => {
                let scale = s
                    .trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite() && *v != 0.0)
                    .ok_or_else(|| {
                        format!("{text:?}: scale {s:?} is not a finite nonzero number")
                    })?;
                (c.trim(), scale)
            }
            None => (text.trim(), 1.0),
        };
        // `VAR[:,K]` or `VAR(:,K)`; any other brackets are part of a name (`drive [V]`).
        let index = column
            .strip_suffix([']', ')'])
            .and_then(|c| c.rfind(['[', '(']).map(|open| (&c[..open], &c[open + 1..])))
            .and_then(|(name, inner)| {
                let k = inner.trim().strip_prefix(':')?.trim().strip_prefix(',')?;
                Some((name, k.trim()))
            });
        let (variable, column) = match index {
            None => (column, None),
            Some((name, k)) => {
                let k = k.parse::<usize>().ok().filter(|k| *k >= 1).ok_or_else(|| {
                    format!("{column:?}: the column index {k:?} is not a whole number from 1")
                })?;
                (name.trim(), Some(k))
            }
        };
        if variable.is_empty() {
            return Err(format!("{text:?}: no column name"));
        }
        Ok(Self {
            variable: variable.to_string(),
            column,
            scale,
        })
    }
}

impl ColumnMap {
    /// Parse `SIGNAL=COLUMN[*SCALE],...`; each SIGNAL must be one of `signals`.
    pub fn parse(text: &str, signals: &[&str]) -> Result<Self, String> {
        let mut entries: Vec<(String, ColumnRef)> = Vec::new();
        for part in split_top_level(text).into_iter().map(str::trim) {
            if part.is_empty() {
                continue;
            }
            let (signal, column) = part
                .split_once('=')
                .ok_or_else(|| format!("{part:?} is not SIGNAL=COLUMN[*SCALE]"))?;
            let signal = signal.trim();
            if !signals.contains(&signal) {
                return Err(format!(
                    "{signal:?} is not a signal (one of {})",
                    signals.join(", ")
                ));
            }
            if entries.iter().any(|(s, _)| s == signal) {
                return Err(format!("signal {signal} is given twice"));
            }
            entries.push((signal.to_string(), ColumnRef::parse(column)?));
        }
        if entries.is_empty() {
            return Err("no SIGNAL=COLUMN given".into());
        }
        Ok(Self { entries })
    }

    /// The signals of `source` as named by this map.
    pub fn select(&self, source: &Source, sample_time: Option<f64>) -> Result<Signals, DataError> {
        let mut columns = Vec::new();
        for (signal, r) in &self.entries {
            columns.push((signal.clone(), r.to_string(), column(source, r)?));
        }
        Signals::build(source, columns, sample_time)
    }

    /// The default map: every variable of `source` named after one of `signals` is that signal.
    pub fn by_name(source: &Source, signals: &[&str]) -> Self {
        let entries = source
            .variables
            .iter()
            .filter(|v| signals.contains(&v.name.as_str()))
            .map(|v| {
                (
                    v.name.clone(),
                    ColumnRef {
                        variable: v.name.clone(),
                        column: None,
                        scale: 1.0,
                    },
                )
            })
            .collect();
        Self { entries }
    }
}

/// The values of one column reference, scaled, checked to be finite numbers.
fn column(source: &Source, r: &ColumnRef) -> Result<Vec<f64>, DataError> {
    let file = &source.file;
    let what = r.to_string();
    let v = source.variable(&r.variable).ok_or_else(|| {
        DataError::file(
            file,
            format!(
                "no {} {:?} (the file has: {})",
                if source.format == Format::Text {
                    "column"
                } else {
                    "variable"
                },
                r.variable,
                source.inventory()
            ),
        )
        .in_column(&r.variable)
    })?;
    let vector = v.rows == 1 || v.cols == 1;
    let values: &[f64] = match r.column {
        None if vector => &v.data,
        None => {
            return Err(DataError::file(
                file,
                format!(
                    "variable {} is a {} matrix: name one column, {}[:,K]",
                    v.name,
                    v.shape(),
                    v.name
                ),
            )
            .in_column(&what))
        }
        Some(k) if k <= v.cols => v.column(k - 1),
        Some(k) => {
            return Err(DataError::file(
                file,
                format!(
                    "variable {} is {}: column {k} is out of range (1 to {})",
                    v.name,
                    v.shape(),
                    v.cols
                ),
            )
            .in_column(&what))
        }
    };
    if let Some((line, cell)) = &v.bad {
        return Err(
            DataError::file(file, format!("{cell:?} is not a finite number"))
                .at(*line, RowUnit::Line)
                .in_column(&what),
        );
    }
    if let Some(k) = values.iter().position(|x| !x.is_finite()) {
        return Err(
            DataError::file(file, format!("{} is not a finite number", values[k]))
                .at(source.line_of(k), source.format.unit())
                .in_column(&what),
        );
    }
    Ok(values.iter().map(|x| x * r.scale).collect())
}

/// The signals of a record, checked: one length, finite, a strictly increasing time.
#[derive(Clone, Debug, PartialEq)]
pub struct Signals {
    /// The file they came from.
    pub file: String,
    /// Sample times (s).
    pub time: Vec<f64>,
    /// Each signal's values, by signal name, in the map's order (`time` not among them).
    pub columns: Vec<(String, Vec<f64>)>,
    /// Where each signal came from (`data[:,5]*0.001`), and the time (`sample time 0.001 s`).
    pub sources: Vec<(String, String)>,
    /// The file line (text) or row (matrix) of each sample.
    pub lines: Vec<usize>,
    /// Lines or rows.
    pub unit: RowUnit,
}

impl Signals {
    fn build(
        source: &Source,
        mut columns: Vec<(String, String, Vec<f64>)>,
        sample_time: Option<f64>,
    ) -> Result<Self, DataError> {
        let file = &source.file;
        let unit = source.format.unit();
        let time_at = columns.iter().position(|(s, _, _)| s == "time");
        let n = columns.first().map_or(0, |c| c.2.len());
        if let Some((signal, from, values)) = columns.iter().find(|c| c.2.len() != n) {
            let (s0, f0, _) = &columns[0];
            return Err(DataError::file(
                file,
                format!(
                    "columns of different lengths: {s0} ({f0}) has {n} samples, {signal} ({from}) {}",
                    values.len()
                ),
            ));
        }
        let (time, time_source) = match (time_at, sample_time) {
            (Some(_), Some(_)) => {
                return Err(DataError::file(
                    file,
                    "both a time column and a sample time: give one",
                ))
            }
            (Some(i), None) => {
                let (_, from, t) = columns.remove(i);
                (t, from)
            }
            (None, Some(dt)) if dt.is_finite() && dt > 0.0 => (
                (0..n).map(|k| k as f64 * dt).collect(),
                format!("sample time {dt} s"),
            ),
            (None, Some(dt)) => {
                return Err(DataError::file(
                    file,
                    format!("sample time {dt} s: it must be a positive number"),
                ))
            }
            (None, None) => {
                return Err(DataError::file(
                    file,
                    "no time: name a time column (time=COLUMN) or give the sample time",
                ))
            }
        };
        if let Some(k) = time.windows(2).position(|w| w[1] <= w[0]) {
            return Err(DataError::file(
                file,
                format!("{} s does not increase (after {} s)", time[k + 1], time[k]),
            )
            .at(source.line_of(k + 1), unit)
            .in_column("time"));
        }
        let mut sources = vec![("time".to_string(), time_source)];
        sources.extend(columns.iter().map(|(s, f, _)| (s.clone(), f.clone())));
        Ok(Self {
            file: file.clone(),
            time,
            columns: columns.into_iter().map(|(s, _, v)| (s, v)).collect(),
            sources,
            lines: (0..n).map(|k| source.line_of(k)).collect(),
            unit,
        })
    }

    /// The signal called `name`.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SIGNALS: &[&str] = &["time", "u_cmd", "omega"];

    fn matrix_source() -> Source {
        let data: Vec<f64> = (0..3)
            .flat_map(|c| (0..4).map(move |r| (c * 10 + r) as f64))
            .collect();
        Source {
            file: "d.mat".into(),
            format: Format::MatV5,
            variables: vec![crate::Variable::matrix("data", 4, 3, data)],
            lines: Vec::new(),
        }
    }

    #[test]
    fn parses_matrix_columns_scales_and_commas_inside_brackets() {
        let m =
            ColumnMap::parse("time=data[:,1]*0.5, u_cmd=data(:,3),omega=w*-2", SIGNALS).unwrap();
        assert_eq!(m.entries.len(), 3);
        assert_eq!(m.entries[0].1.column, Some(1));
        assert_eq!(m.entries[0].1.scale, 0.5);
        assert_eq!(m.entries[1].1.to_string(), "data[:,3]");
        assert_eq!(m.entries[2].1.scale, -2.0);
        for bad in [
            "speed=w",
            "u_cmd",
            "u_cmd=d[:,0]",
            "u_cmd=d*x",
            "u_cmd=a,u_cmd=b",
        ] {
            assert!(ColumnMap::parse(bad, SIGNALS).is_err(), "{bad}");
        }
    }

    #[test]
    fn selects_scaled_columns_and_refuses_what_is_not_there() {
        let src = matrix_source();
        let m = ColumnMap::parse("time=data[:,1]*0.1,u_cmd=data[:,3]", SIGNALS).unwrap();
        let s = m.select(&src, None).unwrap();
        assert_eq!(s.time, vec![0.0, 0.1, 0.2, 0.30000000000000004]);
        assert_eq!(s.column("u_cmd").unwrap(), &[20.0, 21.0, 22.0, 23.0]);
        let e = ColumnMap::parse("u_cmd=data[:,4]", SIGNALS)
            .unwrap()
            .select(&src, Some(1e-3))
            .unwrap_err();
        assert!(e.message.contains("out of range (1 to 3)"), "{e}");
        let e = ColumnMap::parse("u_cmd=data", SIGNALS)
            .unwrap()
            .select(&src, Some(1e-3))
            .unwrap_err();
        assert!(e.message.contains("data[:,K]"), "{e}");
        let named = ColumnMap::parse("u_cmd=drive [V]*2", SIGNALS).unwrap();
        assert_eq!(named.entries[0].1.variable, "drive [V]");
        assert_eq!(named.entries[0].1.column, None);
        let e = ColumnMap::parse("u_cmd=nothere", SIGNALS)
            .unwrap()
            .select(&src, Some(1e-3))
            .unwrap_err();
        assert!(e.message.contains("data (4x3)"), "{e}");
        let m = ColumnMap::parse("u_cmd=data[:,2]", SIGNALS).unwrap();
        for dt in [0.0, -1.0, f64::NAN] {
            assert!(m.select(&src, Some(dt)).is_err());
        }
        assert!(m
            .select(&src, None)
            .unwrap_err()
            .message
            .contains("no time"));
    }

    #[test]
    fn a_nan_or_a_time_that_does_not_increase_is_refused_by_row() {
        let mut src = matrix_source();
        src.variables[0].data[6] = f64::NAN;
        let e = ColumnMap::parse("time=data[:,1],u_cmd=data[:,2]", SIGNALS)
            .unwrap()
            .select(&src, None)
            .unwrap_err();
        assert_eq!((e.line, e.unit), (Some(3), RowUnit::Row), "{e}");
        assert_eq!(e.column.as_deref(), Some("data[:,2]"));
        src.variables[0].data[2] = 0.5;
        let e = ColumnMap::parse("time=data[:,1]", SIGNALS)
            .unwrap()
            .select(&src, None)
            .unwrap_err();
        assert_eq!(e.line, Some(3), "{e}");
        assert!(
            e.to_string().starts_with("d.mat, row 3, column time"),
            "{e}"
        );
    }
}
