//! Time records: the signals of a file (delimited text or a MATLAB file, see [`measured`]) with
//! their sample times (s, strictly increasing; sampling may be non-uniform and have gaps),
//! named after FMU variables (`u_cmd`, `rate_cmd`, `theta`, `omega_meas`, `current`): by the
//! file's own names, or by a [`ColumnMap`] with scale factors. Non-numeric or NaN cells, a time
//! that does not increase and records too short to say anything are refused with an error
//! naming the file, the line (text) or row (matrix) and the column.

pub use measured::{ColumnMap, RowUnit};
use measured::{DataError, Signals, Source};

/// Fewer samples than this say nothing about friction, bias or latency.
pub const MIN_SAMPLES: usize = 50;

/// A recorded experiment.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeRecord {
    /// Sample times (s).
    pub time: Vec<f64>,
    /// The signals by name, in the file's (or the column map's) order.
    pub columns: Vec<(String, Vec<f64>)>,
    /// The file line (text) or matrix row of each sample.
    pub lines: Vec<usize>,
    /// Whether `lines` are lines of text or rows of a matrix.
    pub unit: RowUnit,
    /// Where each signal came from (`data[:,4]*0.001`; the time's `sample time 0.001 s`).
    pub sources: Vec<(String, String)>,
}

/// A stretch of a record without samples: what was applied in it is unknown (a replay holds the
/// command of the sample before).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gap {
    /// File line (or row) of the sample after the gap.
    pub line: usize,
    /// Time of the sample before (s).
    pub from: f64,
    /// Time of the sample after (s).
    pub to: f64,
}

/// An interval longer than this many times the median one is a gap.
const GAP_FACTOR: f64 = 10.0;

/// How to find a record's signals in its file.
#[derive(Clone, Copy, Debug, Default)]
pub struct Layout<'a> {
    /// Which column is which signal; without it, columns and variables named after a signal
    /// (`time` among them) are that signal, and others are ignored.
    pub columns: Option<&'a ColumnMap>,
    /// The sample interval (s), for a file without a time column.
    pub sample_time: Option<f64>,
}

impl TimeRecord {
    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }

    /// A record of checked signals, refused when it is too short.
    pub fn from_signals(s: Signals) -> Result<Self, DataError> {
        if s.time.len() < MIN_SAMPLES {
            return Err(DataError::file(
                &s.file,
                format!(
                    "{} samples; at least {MIN_SAMPLES} are needed",
                    s.time.len()
                ),
            ));
        }
        Ok(Self {
            time: s.time,
            columns: s.columns,
            lines: s.lines,
            unit: s.unit,
            sources: s.sources,
        })
    }

    /// The record in `source`, laid out as `layout` says; `signals` are the names a signal may
    /// have (with `time`).
    pub fn from_source(
        source: &Source,
        layout: Layout,
        signals: &[&str],
    ) -> Result<Self, DataError> {
        let by_name;
        let map = match layout.columns {
            Some(map) => map,
            None => {
                by_name = ColumnMap::by_name(source, signals);
                if by_name.entries.is_empty() {
                    return Err(DataError::file(
                        &source.file,
                        format!(
                            "no column is named after a signal ({}); the file has {}: map each signal to its column (SIGNAL=COLUMN)",
                            signals.join(", "),
                            source.inventory()
                        ),
                    ));
                }
                &by_name
            }
        };
        Self::from_signals(map.select(source, layout.sample_time)?)
    }

    /// Read the record in `path`.
    pub fn load(
        path: &std::path::Path,
        layout: Layout,
        signals: &[&str],
    ) -> Result<Self, DataError> {
        Self::from_source(&Source::read(path)?, layout, signals)
    }

    /// Parse the text of a CSV file called `file` whose header names every column.
    pub fn parse(file: &str, text: &str) -> Result<Self, DataError> {
        let source = Source::parse(file, text.as_bytes())?;
        let names: Vec<&str> = source.variables.iter().map(|v| v.name.as_str()).collect();
        if !names.contains(&"time") {
            return Err(DataError::file(
                file,
                format!("no time column (the file has {})", source.inventory()),
            ));
        }
        Self::from_source(&source, Layout::default(), &names)
    }

    /// Intervals over [`GAP_FACTOR`] times the median interval.
    pub fn gaps(&self) -> Vec<Gap> {
        let mut intervals: Vec<f64> = self.time.windows(2).map(|w| w[1] - w[0]).collect();
        intervals.sort_by(f64::total_cmp);
        let median = intervals[intervals.len() / 2];
        self.time
            .windows(2)
            .zip(&self.lines[1..])
            .filter(|(w, _)| w[1] - w[0] > GAP_FACTOR * median)
            .map(|(w, &line)| Gap {
                line,
                from: w[0],
                to: w[1],
            })
            .collect()
    }

    /// Whether the text of a file looks like a time record (its header names `time`).
    pub fn looks_like(text: &str) -> bool {
        text.lines()
            .map(str::trim)
            .find(|l| !l.is_empty() && !l.starts_with('#'))
            .is_some_and(|h| h.split(',').any(|c| c.trim() == "time"))
    }
}

/// Normalised root-mean-square error ‖y − ŷ‖ / ‖y − mean(y)‖ and the fit (%) = 100 (1 − NRMSE),
/// as Matlab's `compare` reports it.
pub fn nrmse(measured: &[f64], simulated: &[f64]) -> (f64, f64) {
    let mean = measured.iter().sum::<f64>() / measured.len() as f64;
    let err: f64 = measured
        .iter()
        .zip(simulated)
        .map(|(y, s)| (y - s).powi(2))
        .sum();
    let spread: f64 = measured.iter().map(|y| (y - mean).powi(2)).sum();
    let n = (err / spread.max(f64::MIN_POSITIVE)).sqrt();
    (n, 100.0 * (1.0 - n))
}

/// The thesis's breakaway analysis (Fig. 2.11, eq. 2.2–2.3) of a slow current ramp both ways.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Breakaway {
    /// Current when the load first moves forward (A).
    pub current_positive: f64,
    /// Current when the load first moves backward (A).
    pub current_negative: f64,
    /// I_c = |I_pos − I_neg| / 2 (A).
    pub current: f64,
    /// The midpoint (I_pos + I_neg) / 2 (A): for a commanded current, minus the current-loop bias.
    pub offset: f64,
}

/// Find the breakaway currents, forward and backward: the first time the angle rises more than
/// `threshold` (rad) above its lowest value so far (forward) or falls that much below its highest
/// (backward), traced back to the sample where that excursion began. The current there is the
/// breakaway current. Noise well below `threshold` does not trigger it.
pub fn breakaway(theta: &[f64], current: &[f64], threshold: f64) -> Option<Breakaway> {
    let start_of = |excursion: &dyn Fn(usize) -> f64| -> Option<f64> {
        let detected = (0..theta.len()).find(|&k| excursion(k) > threshold)?;
        let mut start = detected;
        while start > 0 && excursion(start - 1) > threshold / 40.0 {
            start -= 1;
        }
        Some(current[start])
    };
    let low: Vec<f64> = theta
        .iter()
        .scan(f64::INFINITY, |m, &t| {
            *m = m.min(t);
            Some(*m)
        })
        .collect();
    let high: Vec<f64> = theta
        .iter()
        .scan(f64::NEG_INFINITY, |m, &t| {
            *m = m.max(t);
            Some(*m)
        })
        .collect();
    let p = start_of(&|k| theta[k] - low[k])?;
    let n = start_of(&|k| high[k] - theta[k])?;
    Some(Breakaway {
        current_positive: p,
        current_negative: n,
        current: (p - n).abs() / 2.0,
        offset: (p + n) / 2.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(n: usize) -> String {
        let mut s = String::from("# synthetic\ntime,u_cmd,omega_meas\n");
        for k in 0..n {
            s += &format!("{},{},{}\n", k as f64 * 1e-3, 0.1, k as f64);
        }
        s
    }

    #[test]
    fn reads_columns_and_refuses_bad_rows_by_line() {
        let r = TimeRecord::parse("r.csv", &sample(60)).unwrap();
        assert_eq!(r.column("omega_meas").unwrap()[59], 59.0);
        assert!(TimeRecord::looks_like(&sample(60)));
        let bad = sample(60).replace("\n0.005,0.1,5\n", "\n0.005,NaN,5\n");
        let e = TimeRecord::parse("r.csv", &bad).unwrap_err();
        assert_eq!(
            (e.line, e.column.as_deref()),
            (Some(8), Some("u_cmd")),
            "{e}"
        );
        let bad = sample(60).replace("\n0.005,", "\n0.001,");
        assert!(TimeRecord::parse("r.csv", &bad)
            .unwrap_err()
            .message
            .contains("does not increase"));
        assert!(TimeRecord::parse("r.csv", &sample(10))
            .unwrap_err()
            .message
            .contains("at least"));
        assert!(TimeRecord::parse("r.csv", "u_cmd\n1\n")
            .unwrap_err()
            .message
            .contains("no time column"));
    }

    #[test]
    fn fit_percent_is_matlab_compare() {
        let y = [0.0, 1.0, 2.0, 3.0];
        assert_eq!(nrmse(&y, &y), (0.0, 100.0));
        let (n, fit) = nrmse(&y, &[1.5; 4]);
        assert!((n - 1.0).abs() < 1e-12 && fit.abs() < 1e-9);
    }

    #[test]
    fn breakaway_of_a_biased_ramp() {
        // Current ramps up then down; the load moves above +1.2 A and below -0.8 A (bias 0.2 A).
        let current: Vec<f64> = (0..4000)
            .map(|k| {
                if k < 2000 {
                    k as f64 * 1e-3
                } else {
                    (4000 - k) as f64 * 1e-3 - 2.0
                }
            })
            .collect();
        let mut theta = vec![0.0; current.len()];
        for k in 1..current.len() {
            let moving = current[k] > 1.2 || current[k] < -0.8;
            theta[k] = theta[k - 1]
                + if moving {
                    current[k].signum() * 1e-3
                } else {
                    0.0
                };
        }
        let b = breakaway(&theta, &current, 1e-4).unwrap();
        assert!(
            (b.current - 1.0).abs() < 0.01 && (b.offset - 0.2).abs() < 0.01,
            "{b:?}"
        );
    }
}
