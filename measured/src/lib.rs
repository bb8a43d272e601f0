//! Measured data as instruments and DAQs write it, read without assumptions about the names:
//!
//! - [`Source`]: the numeric variables of one file: the columns of delimited text (a header of
//!   any names, quoted or not, or none) or the matrices of a MATLAB file (v4, v5, v7.3/HDF5);
//! - [`ColumnMap`]: `SIGNAL=COLUMN[*SCALE],...`, which picks the signals of a record out of a
//!   source (`VAR[:,K]` for column K of a matrix) and scales them into SI units;
//! - [`spectral`]: frequency responses from records (Welch's H1 estimate with coherence, or
//!   whole-period averaging of a periodic excitation).
//!
//! Every refusal is a [`DataError`] that names the file and, where it applies, the variable or
//! column and the line or row.

mod columns;
mod mat;
pub mod spectral;
mod text;

use std::fmt;
use std::path::Path;

pub use columns::{ColumnMap, ColumnRef, Signals};

/// What the rows of a source are called in messages: lines of a text file, rows of a matrix.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RowUnit {
    /// A line of a text file (1-based, counting every line of the file).
    #[default]
    Line,
    /// A row of a matrix variable (1-based).
    Row,
}

impl RowUnit {
    /// "line" or "row".
    pub fn word(self) -> &'static str {
        match self {
            RowUnit::Line => "line",
            RowUnit::Row => "row",
        }
    }
}

/// Why a file was refused.
#[derive(Clone, Debug, PartialEq)]
pub struct DataError {
    /// The file.
    pub file: String,
    /// 1-based line (text) or row (matrix), if the problem is on one.
    pub line: Option<usize>,
    /// Whether `line` counts lines of text or rows of a matrix.
    pub unit: RowUnit,
    /// Column or variable, if the problem is in one.
    pub column: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl DataError {
    /// A problem with the file as a whole.
    pub fn file(file: &str, message: impl Into<String>) -> Self {
        Self {
            file: file.to_string(),
            line: None,
            unit: RowUnit::Line,
            column: None,
            message: message.into(),
        }
    }

    /// The same problem located at `line` (counted in `unit`).
    pub fn at(mut self, line: usize, unit: RowUnit) -> Self {
        self.line = Some(line);
        self.unit = unit;
        self
    }

    /// The same problem located in `column`.
    pub fn in_column(mut self, column: &str) -> Self {
        self.column = Some(column.to_string());
        self
    }
}

impl fmt::Display for DataError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(line) = self.line {
            write!(f, ", {} {line}", self.unit.word())?;
        }
        if let Some(column) = &self.column {
            write!(f, ", column {column}")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for DataError {}

/// The text of a data file; a failure names the file.
pub fn read_text(path: &Path) -> Result<String, DataError> {
    std::fs::read_to_string(path)
        .map_err(|e| DataError::file(&path.display().to_string(), e.to_string()))
}

/// One numeric variable of a source: a text column (rows × 1) or a matrix, column-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// Its name: the column's header (or its number, from 1, in a file without a header), or
    /// the MATLAB variable's name.
    pub name: String,
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// The values, column after column (NaN where a text cell was not a number: see `bad`).
    pub data: Vec<f64>,
    /// The first cell of a text column that is not a number, with its line and text.
    pub bad: Option<(usize, String)>,
}

impl Variable {
    /// A matrix (or vector) variable.
    pub fn matrix(name: &str, rows: usize, cols: usize, data: Vec<f64>) -> Self {
        debug_assert_eq!(data.len(), rows * cols);
        Self {
            name: name.to_string(),
            rows,
            cols,
            data,
            bad: None,
        }
    }

    /// Its shape as MATLAB prints it (`20000x7`).
    pub fn shape(&self) -> String {
        format!("{}x{}", self.rows, self.cols)
    }

    /// Column `k` (0-based).
    pub fn column(&self, k: usize) -> &[f64] {
        &self.data[k * self.rows..(k + 1) * self.rows]
    }
}

/// The kind of file a source was read from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Delimited text (CSV, tab- or space-separated).
    Text,
    /// MATLAB Level 4.
    MatV4,
    /// MATLAB Level 5 (v5 to v7).
    MatV5,
    /// MATLAB v7.3 (HDF5).
    MatV73,
}

impl Format {
    /// How its rows are counted in messages.
    pub fn unit(self) -> RowUnit {
        match self {
            Format::Text => RowUnit::Line,
            _ => RowUnit::Row,
        }
    }
}

/// The numeric variables of one file.
#[derive(Clone, Debug, PartialEq)]
pub struct Source {
    /// The file, as messages name it.
    pub file: String,
    /// What it was read as.
    pub format: Format,
    /// Its variables, in file order.
    pub variables: Vec<Variable>,
    /// For text, the file line of each row; empty for a matrix file (row k is k + 1).
    pub lines: Vec<usize>,
}

impl Source {
    /// Read a file, telling MATLAB files from text by their content (not their extension).
    pub fn read(path: &Path) -> Result<Self, DataError> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| DataError::file(&file, e.to_string()))?;
        Self::parse(&file, &bytes)
    }

    /// Parse the bytes of a file called `file`.
    pub fn parse(file: &str, bytes: &[u8]) -> Result<Self, DataError> {
        match mat::detect(bytes) {
            Some(format) => Ok(Self {
                file: file.to_string(),
                format,
                variables: mat::read(file, format, bytes)?,
                lines: Vec::new(),
            }),
            None => {
                let text = std::str::from_utf8(bytes).map_err(|e| {
                    DataError::file(
                        file,
                        format!(
                            "neither a MATLAB file (v4, v5 or v7.3) nor text: {e} (a truncated or damaged file?)"
                        ),
                    )
                })?;
                let (variables, lines) = text::parse(file, text)?;
                Ok(Self {
                    file: file.to_string(),
                    format: Format::Text,
                    variables,
                    lines,
                })
            }
        }
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The file line (text) or row (matrix) of row `k` (0-based).
    pub fn line_of(&self, k: usize) -> usize {
        self.lines.get(k).copied().unwrap_or(k + 1)
    }

    /// The variables' names and shapes, for messages (`data (20000x7), Tvz (1x1)`).
    pub fn inventory(&self) -> String {
        self.variables
            .iter()
            .map(|v| match self.format {
                Format::Text => v.name.clone(),
                _ => format!("{} ({})", v.name, v.shape()),
            })
            .collect::<Vec<_>>()
            .join(", ")
    }
}
