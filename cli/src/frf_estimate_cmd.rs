//! `gimbal frf-estimate`: a frequency response from a time record, written in the format
//! `gimbal diagnose` reads.

use std::path::PathBuf;

use gimbal_diagnose::records::RECORD_SIGNALS;
use identify::estimate::{estimate, Averaging, Estimate, Request};
use identify::record::TimeRecord;
use measured::spectral::{Detrend, Welch, Window};

use crate::args::RecordLayoutArgs;

/// Segment tapers by name.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum WindowArg {
    /// Hann, periodic (scipy's default).
    Hann,
    /// Hann, symmetric (MATLAB's hann(N)).
    HannSymmetric,
    /// Hamming, periodic.
    Hamming,
    /// No taper.
    Rectangular,
}

/// Trend removal by name.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default)]
pub enum DetrendArg {
    /// Nothing.
    None,
    /// Each segment's mean (scipy's default).
    #[default]
    Constant,
    /// Each segment's straight line.
    Linear,
}

/// Arguments of `gimbal frf-estimate`.
#[derive(clap::Args, Debug)]
pub struct FrfEstimateArgs {
    /// The record (CSV or MATLAB v4/v5/v7.3 file).
    pub record: PathBuf,
    /// The excitation signal (e.g. u_cmd).
    #[arg(long)]
    pub input: String,
    /// The response signal (e.g. omega_meas; an angle with --differentiate).
    #[arg(long)]
    pub output: String,
    /// Where the signals are in the file.
    #[command(flatten)]
    pub layout: RecordLayoutArgs,
    /// Differentiate an angle output (theta, theta_meas) to the rate omega: the first
    /// difference, corrected exactly to the derivative's response.
    #[arg(long)]
    pub differentiate: bool,
    /// Welch segment taper.
    #[arg(long, value_enum, default_value = "hann")]
    pub window: WindowArg,
    /// Samples per Welch segment [default: the power of two giving about 16 segments].
    #[arg(long)]
    pub segment: Option<usize>,
    /// Samples shared by neighbouring segments [default: half a segment].
    #[arg(long)]
    pub overlap: Option<usize>,
    /// What each segment loses before its transform.
    #[arg(long, value_enum, default_value_t)]
    pub detrend: DetrendArg,
    /// Whole-period averaging: `auto` (when the input repeats), `off`, or the period in samples.
    #[arg(long, default_value = "auto")]
    pub periodic: String,
    /// Log-spaced points the bins are summed into, or `all` for every bin.
    #[arg(long, default_value = "200")]
    pub points: String,
    /// Lowest frequency kept (Hz) [default: the first bin].
    #[arg(long, allow_negative_numbers = true)]
    pub from_hz: Option<f64>,
    /// Highest frequency kept (Hz) [default: the Nyquist frequency].
    #[arg(long, allow_negative_numbers = true)]
    pub to_hz: Option<f64>,
    /// Add the spectra (pxx, pyy, pxy_re, pxy_im; density-scaled, summed over each point's
    /// bins) as columns.
    #[arg(long)]
    pub spectra: bool,
    /// Where to write the response (CSV; standard output when absent). `-o` is `--out` here:
    /// `--output` names the response signal.
    #[arg(short = 'o', long = "out")]
    pub output_file: Option<PathBuf>,
}

/// The default segment: the power of two that cuts `n` samples into about 16 half-overlapping
/// segments (at least 64 samples, at most the record).
fn default_segment(n: usize) -> usize {
    let target = (2 * n / 17).max(64);
    (1usize << target.ilog2()).min(n)
}

/// Run `gimbal frf-estimate`; returns the CSV, or where it was written and how.
pub fn run(args: &FrfEstimateArgs) -> Result<String, String> {
    let estimate = estimated(args)?;
    let source = args.record.display().to_string();
    let text = estimate.to_csv(&source, args.spectra);
    Ok(match &args.output_file {
        Some(path) => {
            gimbal_sim::output::write_file(path, &text)?;
            format!(
                "wrote {} ({} points, {} to {} Hz; {})",
                path.display(),
                estimate.frf.freq_hz.len(),
                estimate.frf.freq_hz[0],
                estimate.frf.freq_hz[estimate.frf.freq_hz.len() - 1],
                estimate.describe()
            )
        }
        None => text,
    })
}

/// The response `gimbal frf-estimate` estimates from its record.
pub fn estimated(args: &FrfEstimateArgs) -> Result<Estimate, String> {
    let columns = args.layout.column_map()?;
    let record = TimeRecord::load(
        &args.record,
        args.layout.layout(columns.as_ref()),
        RECORD_SIGNALS,
    )
    .map_err(|e| e.to_string())?;
    let n = record.time.len() - usize::from(args.differentiate);
    let segment = args.segment.unwrap_or_else(|| default_segment(n));
    let welch = Welch {
        window: match args.window {
            WindowArg::Hann => Window::Hann,
            WindowArg::HannSymmetric => Window::HannSymmetric,
            WindowArg::Hamming => Window::Hamming,
            WindowArg::Rectangular => Window::Rectangular,
        },
        segment,
        overlap: args.overlap.unwrap_or(segment / 2),
        detrend: match args.detrend {
            DetrendArg::None => Detrend::None,
            DetrendArg::Constant => Detrend::Constant,
            DetrendArg::Linear => Detrend::Linear,
        },
    };
    let averaging = match args.periodic.as_str() {
        "auto" => Averaging::Auto(welch),
        "off" => Averaging::Welch(welch),
        p => Averaging::Periods(p.parse::<usize>().ok().filter(|p| *p >= 4).ok_or_else(|| {
            let flag = crate::said_flag("--periodic");
            format!("{flag} {p:?}: auto, off, or a period of at least 4 samples")
        })?),
    };
    let points = match args.points.as_str() {
        "all" => None,
        p => Some(p.parse::<usize>().ok().filter(|p| *p >= 1).ok_or_else(|| {
            let flag = crate::said_flag("--points");
            format!("{flag} {p:?}: a number of points, or all")
        })?),
    };
    let request = Request {
        input: args.input.clone(),
        output: args.output.clone(),
        averaging,
        differentiate: args.differentiate,
        points,
        from_hz: args.from_hz,
        to_hz: args.to_hz,
    };
    estimate(&record, &request).map_err(|e| format!("{}: {e}", args.record.display()))
}
