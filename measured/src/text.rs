//! Delimited text as loggers and spreadsheets write it: comma, semicolon, tab or space
//! separated; a header of any names (quoted or not, a trailing delimiter allowed) or none, when
//! the columns are called by their number from 1; `#` and `%` comment lines and blank lines
//! skipped. A cell that is not a finite number is remembered with its line and refused only if
//! its column is used.

use crate::{DataError, RowUnit, Variable};

/// How the cells of a line are separated.
#[derive(Clone, Copy)]
enum Delimiter {
    Char(char),
    Whitespace,
}

impl Delimiter {
    /// The delimiter of a file, from its first line.
    fn of(line: &str) -> Self {
        [',', ';', '\t']
            .into_iter()
            .find(|c| line.contains(*c))
            .map_or(Delimiter::Whitespace, Delimiter::Char)
    }

    /// The cells of a line, trimmed, without one empty cell after a trailing delimiter.
    fn cells(self, line: &str) -> Vec<&str> {
        let mut cells: Vec<&str> = match self {
            Delimiter::Char(c) => line.split(c).map(str::trim).collect(),
            Delimiter::Whitespace => line.split_whitespace().collect(),
        };
        if cells.len() > 1 && cells.last() == Some(&"") {
            cells.pop();
        }
        cells
    }
}

/// A header cell without its quotes.
fn unquoted(cell: &str) -> &str {
    for q in ['"', '\''] {
        if let Some(inner) = cell.strip_prefix(q).and_then(|c| c.strip_suffix(q)) {
            return inner.trim();
        }
    }
    cell
}

/// A finite number, or nothing.
fn number(cell: &str) -> Option<f64> {
    unquoted(cell).parse::<f64>().ok().filter(|v| v.is_finite())
}

/// The columns of `text` (a file called `file`) as variables, and the file line of each row.
pub fn parse(file: &str, text: &str) -> Result<(Vec<Variable>, Vec<usize>), DataError> {
    let mut rows = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#') && !l.starts_with('%'));
    let Some((first_line, first)) = rows.next() else {
        return Err(DataError::file(file, "no data: the file is empty"));
    };
    let delimiter = Delimiter::of(first);
    let first_cells = delimiter.cells(first);
    let headerless = first_cells.iter().all(|c| number(c).is_some());
    let names: Vec<String> = if headerless {
        (1..=first_cells.len()).map(|k| k.to_string()).collect()
    } else {
        first_cells
            .iter()
            .map(|c| unquoted(c).to_string())
            .collect()
    };
    for (i, name) in names.iter().enumerate() {
        if name.is_empty() {
            return Err(
                DataError::file(file, format!("column {} has no name", i + 1))
                    .at(first_line, RowUnit::Line),
            );
        }
        if let Some(j) = names[..i].iter().position(|n| n == name) {
            return Err(DataError::file(
                file,
                format!(
                    "the header names {name:?} twice (columns {} and {})",
                    j + 1,
                    i + 1
                ),
            )
            .at(first_line, RowUnit::Line));
        }
    }
    let mut variables: Vec<Variable> = names
        .iter()
        .map(|n| Variable::matrix(n, 0, 1, Vec::new()))
        .collect();
    let mut lines = Vec::new();
    let data_rows = headerless
        .then_some((first_line, first))
        .into_iter()
        .chain(rows);
    for (n, line) in data_rows {
        let cells = delimiter.cells(line);
        if cells.len() != names.len() {
            return Err(DataError::file(
                file,
                format!(
                    "{} cells where the {} has {}",
                    cells.len(),
                    if headerless { "first line" } else { "header" },
                    names.len()
                ),
            )
            .at(n, RowUnit::Line));
        }
        for (v, cell) in variables.iter_mut().zip(&cells) {
            let value = number(cell).unwrap_or_else(|| {
                if v.bad.is_none() {
                    v.bad = Some((n, cell.to_string()));
                }
                f64::NAN
            });
            v.data.push(value);
            v.rows += 1;
        }
        lines.push(n);
    }
    Ok((variables, lines))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoted_names_and_a_trailing_comma() {
        let (v, lines) = parse("d.csv", "\"z1\",\"u1\",\n0.5,1,\n0.25,-1,\n").unwrap();
        assert_eq!(v[0].name, "z1");
        assert_eq!(v[1].data, vec![1.0, -1.0]);
        assert_eq!(lines, vec![2, 3]);
    }

    #[test]
    fn headerless_whitespace_columns_are_numbered() {
        let (v, _) = parse("a.dat", "  2.2e-01\t -1.7e-01\t\n 3.9e-02\t -1.1e-01\n").unwrap();
        assert_eq!((v[0].name.as_str(), v[1].name.as_str()), ("1", "2"));
        assert_eq!(v[1].data, vec![-0.17, -0.11]);
    }

    #[test]
    fn bad_cells_are_kept_with_their_line() {
        let (v, _) = parse("d.csv", "# log\nt;y\n0;1\n1;oops\n2;NaN\n").unwrap();
        assert_eq!(v[1].bad, Some((4, "oops".to_string())));
        assert!(v[0].bad.is_none());
    }

    #[test]
    fn ragged_rows_and_duplicate_names_are_refused() {
        let e = parse("d.csv", "a,b\n1,2\n3\n").unwrap_err();
        assert_eq!(e.line, Some(3), "{e}");
        let e = parse("d.csv", "a,b,a\n1,2,3\n").unwrap_err();
        assert!(e.message.contains("twice"), "{e}");
    }
}
