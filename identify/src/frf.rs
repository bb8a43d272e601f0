//! Frequency-response files: `freq_hz,mag_db,phase_deg[,coherence]` with optional `#` comment
//! lines before the header (`# input: u_cmd`, `# output: omega_meas`). Every refusal names the
//! file, line and column; nothing is written on a refusal.

use std::path::Path;

use measured::RowUnit;
pub use measured::{read_text, DataError};

use nalgebra::Complex;

/// Fewer points than this say nothing about a residual's shape.
pub const MIN_POINTS: usize = 10;

/// A measured or simulated frequency response.
#[derive(Clone, Debug, PartialEq)]
pub struct Frf {
    /// Frequencies (Hz), strictly increasing and positive.
    pub freq_hz: Vec<f64>,
    /// Gain (dB).
    pub mag_db: Vec<f64>,
    /// Phase (deg), unwrapped.
    pub phase_deg: Vec<f64>,
    /// Coherence (0..1) per point, if measured.
    pub coherence: Option<Vec<f64>>,
    /// Input signal name (`u_cmd` unless the file says otherwise).
    pub input: String,
    /// Output signal name (`omega_meas` unless the file says otherwise).
    pub output: String,
}

/// The header row of a response file and the signal names of the comments above it.
struct Header<'a> {
    /// Line number of the header row.
    line: usize,
    /// The header row.
    text: &'a str,
    /// The input signal (`# input: NAME`; `u_cmd` if not said).
    input: String,
    /// The output signal (`# output: NAME`; `omega_meas` if not said).
    output: String,
}

/// Where each column of a response file is.
struct Columns {
    freq_hz: usize,
    mag_db: usize,
    phase_deg: usize,
    coherence: Option<usize>,
}

impl<'a> Header<'a> {
    /// The header of `lines` (numbered, trimmed), read up to it; `None` if there is none.
    fn read(lines: &mut impl Iterator<Item = (usize, &'a str)>) -> Option<Self> {
        let (mut input, mut output) = ("u_cmd".to_string(), "omega_meas".to_string());
        for (n, l) in lines {
            if l.is_empty() {
                continue;
            }
            let Some(comment) = l.strip_prefix('#') else {
                return Some(Header {
                    line: n,
                    text: l,
                    input,
                    output,
                });
            };
            let body = comment.trim_start_matches('#').trim();
            if let Some(v) = body.strip_prefix("input:") {
                input = v.trim().to_string();
            } else if let Some(v) = body.strip_prefix("output:") {
                output = v.trim().to_string();
            }
        }
        None
    }

    /// The columns it names; the error (in `file`) says which are missing.
    fn columns(&self, file: &str) -> Result<Columns, DataError> {
        let names: Vec<&str> = self.text.split(',').map(str::trim).collect();
        let index = |name: &str| names.iter().position(|c| *c == name);
        let (Some(freq_hz), Some(mag_db), Some(phase_deg)) =
            (index("freq_hz"), index("mag_db"), index("phase_deg"))
        else {
            let message = format!(
                "the header must name freq_hz, mag_db and phase_deg (found {:?}); a time record \
                 needs a time column",
                self.text
            );
            return Err(located(file, Some(self.line), None, message));
        };
        Ok(Columns {
            freq_hz,
            mag_db,
            phase_deg,
            coherence: index("coherence"),
        })
    }
}

/// An error in `file`, at `line` and in `column` where known.
fn located(file: &str, line: Option<usize>, column: Option<&str>, message: String) -> DataError {
    let e = DataError::file(file, message);
    let e = match line {
        Some(l) => e.at(l, RowUnit::Line),
        None => e,
    };
    match column {
        Some(c) => e.in_column(c),
        None => e,
    }
}

/// Wrap phases into a continuous curve (steps above 180° are taken as wraps).
pub fn unwrap_deg(phase: &mut [f64]) {
    for k in 1..phase.len() {
        let mut d = phase[k] - phase[k - 1];
        while d > 180.0 {
            phase[k] -= 360.0;
            d -= 360.0;
        }
        while d < -180.0 {
            phase[k] += 360.0;
            d += 360.0;
        }
    }
}

impl Frf {
    /// From complex responses at `freq_hz`.
    pub fn from_complex(freq_hz: Vec<f64>, h: &[Complex<f64>], input: &str, output: &str) -> Self {
        let mag_db = h.iter().map(|z| 20.0 * z.norm().log10()).collect();
        let mut phase_deg: Vec<f64> = h.iter().map(|z| z.arg().to_degrees()).collect();
        unwrap_deg(&mut phase_deg);
        Self {
            freq_hz,
            mag_db,
            phase_deg,
            coherence: None,
            input: input.into(),
            output: output.into(),
        }
    }

    /// The complex response at each point.
    pub fn complex(&self) -> Vec<Complex<f64>> {
        self.mag_db
            .iter()
            .zip(&self.phase_deg)
            .map(|(m, p)| Complex::from_polar(10f64.powf(m / 20.0), p.to_radians()))
            .collect()
    }

    /// Parse the text of a file called `file`.
    pub fn parse(file: &str, text: &str) -> Result<Self, DataError> {
        let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim()));
        let header = Header::read(&mut lines).ok_or_else(|| {
            located(
                file,
                None,
                None,
                "no header row freq_hz,mag_db,phase_deg".into(),
            )
        })?;
        let columns = header.columns(file)?;
        let mut out = Frf {
            freq_hz: Vec::new(),
            mag_db: Vec::new(),
            phase_deg: Vec::new(),
            coherence: columns.coherence.map(|_| Vec::new()),
            input: header.input,
            output: header.output,
        };
        for (n, l) in lines {
            if !(l.is_empty() || l.starts_with('#')) {
                out.push_row(&columns, l, |column, message| {
                    located(file, Some(n), Some(column), message)
                })?;
            }
        }
        if out.freq_hz.len() < MIN_POINTS {
            let message = format!(
                "{} points; at least {MIN_POINTS} are needed",
                out.freq_hz.len()
            );
            return Err(located(file, None, None, message));
        }
        unwrap_deg(&mut out.phase_deg);
        Ok(out)
    }

    /// Add the point of the data row `line`; `err` locates a refusal in its column.
    fn push_row(
        &mut self,
        columns: &Columns,
        line: &str,
        err: impl Fn(&str, String) -> DataError,
    ) -> Result<(), DataError> {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let cell = |i: usize, name: &str| -> Result<f64, DataError> {
            let text = cells.get(i).copied().unwrap_or("");
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(err(name, format!("{text:?} is not a finite number"))),
            }
        };
        let f = cell(columns.freq_hz, "freq_hz")?;
        if f <= 0.0 {
            return Err(err("freq_hz", format!("{f} Hz is not positive")));
        }
        if self.freq_hz.last().is_some_and(|&last| f <= last) {
            return Err(err("freq_hz", format!("{f} Hz does not increase")));
        }
        self.freq_hz.push(f);
        self.mag_db.push(cell(columns.mag_db, "mag_db")?);
        self.phase_deg.push(cell(columns.phase_deg, "phase_deg")?);
        if let (Some(i), Some(c)) = (columns.coherence, self.coherence.as_mut()) {
            let v = cell(i, "coherence")?;
            if !(0.0..=1.0).contains(&v) {
                return Err(err("coherence", format!("{v} is outside [0, 1]")));
            }
            c.push(v);
        }
        Ok(())
    }

    /// Read a file.
    pub fn read(path: &Path) -> Result<Self, DataError> {
        Self::parse(&path.display().to_string(), &read_text(path)?)
    }

    /// The file text in the same format.
    pub fn to_csv(&self) -> String {
        let mut out = format!("# input: {}\n# output: {}\n", self.input, self.output);
        out += if self.coherence.is_some() {
            "freq_hz,mag_db,phase_deg,coherence\n"
        } else {
            "freq_hz,mag_db,phase_deg\n"
        };
        for k in 0..self.freq_hz.len() {
            out += &format!(
                "{:?},{:?},{:?}",
                self.freq_hz[k], self.mag_db[k], self.phase_deg[k]
            );
            if let Some(c) = &self.coherence {
                out += &format!(",{:?}", c[k]);
            }
            out.push('\n');
        }
        out
    }
}

/// `n` log-spaced frequencies from `from_hz` to `to_hz`.
pub fn log_space(from_hz: f64, to_hz: f64, n: usize) -> Vec<f64> {
    let (a, b) = (from_hz.log10(), to_hz.log10());
    (0..n)
        .map(|k| 10f64.powf(a + (b - a) * k as f64 / (n.max(2) - 1) as f64))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(rows: usize) -> String {
        let mut s = String::from("# synthetic\n# input: u_cmd\n# output: omega_meas\nfreq_hz,mag_db,phase_deg,coherence\n");
        for k in 0..rows {
            s += &format!(
                "{},{},{},0.99\n",
                1.0 + k as f64,
                -(k as f64),
                -170.0 - 20.0 * k as f64
            );
        }
        s
    }

    #[test]
    fn reads_and_unwraps_and_round_trips() {
        let frf = Frf::parse("a.csv", &sample(12)).unwrap();
        assert_eq!(frf.freq_hz.len(), 12);
        assert!((frf.phase_deg[11] - (-170.0 - 220.0)).abs() < 1e-9);
        let again = Frf::parse("b.csv", &frf.to_csv()).unwrap();
        assert_eq!(frf, again);
    }

    #[test]
    fn bad_files_name_the_line_and_column() {
        let e = Frf::parse("x.csv", "freq,mag\n1,2\n").unwrap_err();
        assert_eq!(e.line, Some(1));
        let bad = sample(12).replace("3,-2,", "3,abc,");
        let e = Frf::parse("x.csv", &bad).unwrap_err();
        assert_eq!((e.line, e.column.as_deref()), (Some(7), Some("mag_db")));
        assert!(e.to_string().starts_with("x.csv, line 7, column mag_db"));
        let bad = sample(12).replace("\n5,", "\n4,");
        assert!(Frf::parse("x.csv", &bad)
            .unwrap_err()
            .message
            .contains("does not increase"));
        assert!(Frf::parse("x.csv", &sample(5))
            .unwrap_err()
            .message
            .contains("at least"));
        let bad = sample(12).replace("0.99\n", "NaN\n");
        assert_eq!(
            Frf::parse("x.csv", &bad).unwrap_err().column.as_deref(),
            Some("coherence")
        );
        let bad = sample(12).replace("\n1,", "\n-1,");
        assert!(Frf::parse("x.csv", &bad)
            .unwrap_err()
            .message
            .contains("not positive"));
    }
}
