//! `gimbal frf`: the plant's frequency response from `u_cmd` to an output, analytic (from the
//! linearisation) or measured through the plant FMU by stepped sines, as the real test was.

use std::f64::consts::TAU;
use std::path::PathBuf;

use control_design::{Complex, DMatrix, DVector};
use gimbal_physics::{DriveParams, LinearDrive};
use identify::frf::{log_space, Frf};

use crate::master::{Fmu, Slave};
use crate::models;

/// How the response is obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// From the plant's linearisation at rest (friction reduced to its viscous part).
    Analytic,
    /// Sine by sine through the plant FMU, fitted in steady state (set the friction to zero
    /// for a linear measurement).
    SteppedSine,
}

/// Arguments of `gimbal frf`.
#[derive(clap::Args, Debug)]
pub struct FrfArgs {
    /// Plant parameters (NAME=VALUE, repeatable).
    #[arg(long = "set", value_parser = models::parse_assignment)]
    pub set: Vec<(String, f64)>,
    /// Plant parameters from an SSP parameter-value file (.ssv); `--set` overrides them.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Lowest frequency (Hz).
    #[arg(long)]
    pub from_hz: f64,
    /// Highest frequency (Hz).
    #[arg(long)]
    pub to_hz: f64,
    /// Number of log-spaced points.
    #[arg(long, default_value_t = 100)]
    pub points: usize,
    /// Analytic or stepped-sine.
    #[arg(long, value_enum, default_value = "analytic")]
    pub method: Method,
    /// Output: omega_meas, omega, theta or current.
    #[arg(long, default_value = "omega_meas")]
    pub output: String,
    /// Where to write the response (CSV; standard output when absent).
    #[arg(short = 'o', long)]
    pub out: Option<PathBuf>,
    /// Folder with GimbalAzimuthPlant.fmu (stepped-sine).
    #[arg(long, default_value = "build/fmus")]
    pub fmu_dir: PathBuf,
}

/// Index of `output` in [`LinearDrive`]'s outputs.
pub fn output_index(output: &str) -> Result<usize, String> {
    ["theta", "omega", "omega_meas", "current"]
        .iter()
        .position(|o| *o == output)
        .ok_or_else(|| format!("output {output:?}: the plant's linear outputs are theta, omega, omega_meas, current"))
}

/// The analytic response of the plant with `params` at `freq_hz`.
pub fn analytic(
    params: &DriveParams,
    output: usize,
    freq_hz: &[f64],
) -> Result<Vec<Complex<f64>>, String> {
    let lin = LinearDrive::new(params).map_err(|e| format!("--set: {e}"))?;
    Ok(freq_hz
        .iter()
        .map(|&f| lin.frequency_response(f, output, 0))
        .collect())
}

/// Amplitude of the command in a stepped-sine test (V): small, far from the amplifier limit.
const SINE_AMPLITUDE: f64 = 0.05;

/// One stepped-sine point: settle, then fit sine, cosine, offset and drift over 4 periods,
/// with the zero-order hold's effect on the input divided out.
pub fn sine_point(
    fmu: &Fmu,
    set: &[(String, f64)],
    output: &str,
    f: f64,
) -> Result<Complex<f64>, String> {
    let per_period = (1.0 / (f * 1e-3)).ceil().max(32.0) as usize;
    let h = 1.0 / (f * per_period as f64);
    let settle = (12.0 * f).ceil() as usize * per_period;
    let total = settle + 4 * per_period;
    let mut slave = Slave::new(fmu, "sine")?;
    slave.enter_initialization(0.0)?;
    for (name, value) in set {
        slave.set(name, *value)?;
    }
    slave.exit_initialization()?;
    let w = TAU * f;
    let mut rows = Vec::with_capacity(4 * per_period);
    for k in 0..total {
        slave.set("u_cmd", SINE_AMPLITUDE * (w * k as f64 * h).sin())?;
        slave.do_step(k as f64 * h, h)?;
        if k >= settle {
            let t = (k + 1) as f64 * h;
            rows.push((t, slave.get(output)?));
        }
    }
    let t0 = rows[0].0;
    let a = DMatrix::from_fn(rows.len(), 4, |i, j| {
        let t = rows[i].0;
        [(w * t).sin(), (w * t).cos(), 1.0, t - t0][j]
    });
    let y = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.1));
    let coef = a
        .svd(true, true)
        .solve(&y, 1e-12)
        .map_err(|e| e.to_string())?;
    let x = std::f64::consts::PI * f * h;
    let hold = Complex::from_polar(x.sin() / x, -x);
    Ok(Complex::new(coef[0], coef[1]) / SINE_AMPLITUDE / hold)
}

/// Run `gimbal frf`; returns the CSV text written or to print.
pub fn frf(args: &FrfArgs) -> Result<String, String> {
    if !(args.from_hz > 0.0 && args.to_hz > args.from_hz && (2..=1_000_000).contains(&args.points))
    {
        return Err(format!(
            "--from-hz {} --to-hz {} --points {}: need 0 < from < to and 2 to 1000000 points",
            args.from_hz, args.to_hz, args.points
        ));
    }
    let freq = log_space(args.from_hz, args.to_hz, args.points);
    let index = output_index(&args.output)?;
    let assignments = models::with_file(args.params.as_deref(), &args.set)?;
    let params = models::plant_params(&assignments)?;
    let h = match args.method {
        Method::Analytic => analytic(&params, index, &freq)?,
        Method::SteppedSine => {
            let fmu = Fmu::load(&args.fmu_dir.join("GimbalAzimuthPlant.fmu"))?;
            let mut out = Vec::with_capacity(freq.len());
            for (k, &f) in freq.iter().enumerate() {
                if k % 20 == 0 || k + 1 == freq.len() {
                    eprintln!("[{}/{}] {f:.3} Hz", k + 1, freq.len());
                }
                out.push(sine_point(&fmu, &assignments, &args.output, f)?);
            }
            out
        }
    };
    let text = Frf::from_complex(freq, &h, "u_cmd", &args.output).to_csv();
    if let Some(path) = &args.out {
        std::fs::write(path, &text).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(text)
}
