//! A frequency response estimated from a time record, in the format `gimbal diagnose` reads:
//! H1 with coherence, by Welch's averaging or, when the input repeats, by averaging whole
//! periods ([`measured::spectral`]); an angle output differentiated to a rate when asked; the
//! bins reduced to log-spaced points.

use measured::spectral::{self, CrossSpectra, Welch};
use nalgebra::Complex;

use crate::frf::Frf;
use crate::record::TimeRecord;

/// How the spectra are averaged.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Averaging {
    /// Whole periods when the input repeats ([`spectral::period`]), else Welch with `welch`.
    Auto(Welch),
    /// Welch's segments, whatever the input.
    Welch(Welch),
    /// Whole periods of this many samples.
    Periods(usize),
}

/// What to estimate.
#[derive(Clone, Debug, PartialEq)]
pub struct Request {
    /// The input signal (a column of the record).
    pub input: String,
    /// The output signal.
    pub output: String,
    /// How to average.
    pub averaging: Averaging,
    /// Differentiate an angle output (`theta`, `theta_meas`) to the rate `omega`.
    pub differentiate: bool,
    /// Log-spaced points to reduce the bins to; `None` keeps every bin.
    pub points: Option<usize>,
    /// The lowest frequency kept (Hz); `None` for the first bin above 0.
    pub from_hz: Option<f64>,
    /// The highest frequency kept (Hz); `None` for the Nyquist frequency.
    pub to_hz: Option<f64>,
}

/// How the estimate was made, for the file's comments and the report.
#[derive(Clone, Debug, PartialEq)]
pub enum Method {
    /// Welch's segments.
    Welch {
        /// The settings.
        settings: Welch,
        /// Segments averaged.
        segments: usize,
    },
    /// Whole periods.
    Periods {
        /// Samples per period.
        period: usize,
        /// Periods averaged.
        periods: usize,
        /// Periods skipped at the start (the transient).
        skipped: usize,
    },
}

/// An estimated response and the spectra it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// The response with its coherence.
    pub frf: Frf,
    /// The spectra at the response's points (summed over each point's bins).
    pub spectra: CrossSpectra,
    /// How it was averaged.
    pub method: Method,
    /// Sample rate (Hz).
    pub fs: f64,
    /// Samples used.
    pub samples: usize,
}

/// Angles an estimate may differentiate, and the rate each becomes.
const ANGLES: &[(&str, &str)] = &[("theta", "omega"), ("theta_meas", "omega")];

/// The uniform sample interval of `time`, or why it is not uniform.
fn sample_interval(time: &[f64]) -> Result<f64, String> {
    let n = time.len();
    let dt = (time[n - 1] - time[0]) / (n - 1) as f64;
    if let Some(k) = time
        .windows(2)
        .position(|w| ((w[1] - w[0]) / dt - 1.0).abs() > 1e-3)
    {
        return Err(format!(
            "the sampling is not uniform (sample {} is {} s after the one before, the mean interval is {dt} s): a spectral estimate needs a uniform record",
            k + 2,
            time[k + 1] - time[k]
        ));
    }
    Ok(dt)
}

/// Estimate the response of `request.output` to `request.input` in `record`.
pub fn estimate(record: &TimeRecord, request: &Request) -> Result<Estimate, String> {
    let column = |name: &str| {
        record.column(name).ok_or_else(|| {
            let have: Vec<&str> = record.columns.iter().map(|(n, _)| n.as_str()).collect();
            format!(
                "no signal {name} in the record (it has {})",
                have.join(", ")
            )
        })
    };
    let x = column(&request.input)?;
    let y = column(&request.output)?;
    let dt = sample_interval(&record.time)?;
    let fs = 1.0 / dt;
    let output = estimated_output(request)?;
    // An angle's first difference over T; the input shortened to match.
    let difference: Vec<f64>;
    let (x, y) = if request.differentiate {
        difference = y.windows(2).map(|w| (w[1] - w[0]) / dt).collect();
        (&x[..x.len() - 1], difference.as_slice())
    } else {
        (x, y)
    };
    let (mut spectra, method) = averaged(x, y, fs, request.averaging)?;
    if request.differentiate {
        for (p, f) in spectra.pxy.iter_mut().zip(&spectra.freq_hz) {
            *p *= spectral::difference_to_derivative(*f, dt);
        }
        for (p, f) in spectra.pyy.iter_mut().zip(&spectra.freq_hz) {
            *p *= spectral::difference_to_derivative(*f, dt).norm_sqr();
        }
    }
    let keep = excited(&spectra, &method);
    let nyquist = fs / 2.0;
    let from = request
        .from_hz
        .unwrap_or_else(|| spectra.freq_hz.get(1).copied().unwrap_or(nyquist));
    let to = request.to_hz.unwrap_or(nyquist);
    if !(from > 0.0 && to > from) {
        return Err(format!("the band {from} to {to} Hz is empty"));
    }
    let reduced = match request.points {
        Some(points) => spectral::log_bands(&spectra, from, to, points.max(1), &keep),
        None => spectral::bins(&spectra, from, to, &keep),
    };
    if reduced.freq_hz.len() < crate::frf::MIN_POINTS {
        return Err(format!(
            "{} points between {from} and {to} Hz; at least {} are needed (a longer record, longer segments or a wider band)",
            reduced.freq_hz.len(),
            crate::frf::MIN_POINTS
        ));
    }
    let h: Vec<Complex<f64>> = reduced.h1();
    let mut frf = Frf::from_complex(reduced.freq_hz.clone(), &h, &request.input, output);
    frf.coherence = Some(reduced.coherence());
    Ok(Estimate {
        frf,
        spectra: reduced,
        method,
        fs,
        samples: x.len(),
    })
}

/// The signal the estimate is a response of: the output, or its rate when it is an angle
/// differentiated.
fn estimated_output(request: &Request) -> Result<&str, String> {
    if !request.differentiate {
        return Ok(request.output.as_str());
    }
    ANGLES
        .iter()
        .find(|(a, _)| *a == request.output)
        .map(|(_, rate)| *rate)
        .ok_or_else(|| {
            format!(
                "{} is not an angle: only {} are differentiated",
                request.output,
                ANGLES.iter().map(|a| a.0).collect::<Vec<_>>().join(" and ")
            )
        })
}

/// The cross-spectra of `x` and `y` sampled at `fs` (Hz), averaged over whole periods (given,
/// or found by looking when `averaging` is automatic) or by Welch's method, and how.
fn averaged(
    x: &[f64],
    y: &[f64],
    fs: f64,
    averaging: Averaging,
) -> Result<(CrossSpectra, Method), String> {
    let period = match averaging {
        Averaging::Auto(_) => spectral::period(x),
        Averaging::Welch(_) => None,
        Averaging::Periods(p) => Some(p),
    };
    match (period, averaging) {
        (Some(p), averaging) => {
            // A period found by looking needs two to be seen; a period the user gives may be
            // the whole record.
            let whole = x.len() / p;
            let needed = if matches!(averaging, Averaging::Periods(_)) {
                1
            } else {
                2
            };
            if whole < needed {
                return Err(format!("{} samples hold no whole period of {p}", x.len()));
            }
            let skipped = usize::from(whole >= 3);
            let s = spectral::period_average(x, y, fs, p, skipped)?;
            let periods = s.segments;
            let method = Method::Periods {
                period: p,
                periods,
                skipped,
            };
            Ok((s, method))
        }
        (None, Averaging::Auto(w) | Averaging::Welch(w)) => {
            let s = spectral::welch(x, y, fs, &w)?;
            let segments = s.segments;
            let method = Method::Welch {
                settings: w,
                segments,
            };
            Ok((s, method))
        }
        (None, Averaging::Periods(_)) => unreachable!("a period is given"),
    }
}

/// Which bins the input excites: over whole periods, those within [`spectral::EXCITED`] of the
/// strongest; by Welch's method, every bin with input power.
fn excited(spectra: &CrossSpectra, method: &Method) -> Vec<bool> {
    let strongest = spectra.pxx.iter().skip(1).fold(0.0f64, |m, v| m.max(*v));
    spectra
        .pxx
        .iter()
        .map(|p| match method {
            Method::Periods { .. } => *p >= spectral::EXCITED * strongest,
            Method::Welch { .. } => *p > 0.0,
        })
        .collect()
}

impl Estimate {
    /// One line on how it was made.
    pub fn describe(&self) -> String {
        match &self.method {
            Method::Welch { settings, segments } => format!(
                "H1 by Welch: {} window of {} samples, overlap {}, {segments} segments, {} Hz",
                settings.window.name(),
                settings.segment,
                settings.overlap,
                self.fs
            ),
            Method::Periods {
                period,
                periods,
                skipped,
            } => format!(
                "H1 over whole periods: {periods} periods of {period} samples averaged ({skipped} skipped as the transient), {} Hz",
                self.fs
            ),
        }
    }

    /// The file `gimbal diagnose` reads, with the spectra as extra columns when asked.
    pub fn to_csv(&self, source: &str, spectra: bool) -> String {
        let mut out = format!("# estimated from {source}: {}\n", self.describe());
        let frf = self.frf.to_csv();
        if !spectra {
            return out + &frf;
        }
        for (k, line) in frf.lines().enumerate() {
            out += line;
            if line.starts_with('#') {
                out.push('\n');
                continue;
            }
            let row = k - frf.lines().take_while(|l| l.starts_with('#')).count();
            if row == 0 {
                out += ",pxx,pyy,pxy_re,pxy_im\n";
            } else {
                let s = &self.spectra;
                let i = row - 1;
                out += &format!(
                    ",{:?},{:?},{:?},{:?}\n",
                    s.pxx[i], s.pyy[i], s.pxy[i].re, s.pxy[i].im
                );
            }
        }
        out
    }
}
