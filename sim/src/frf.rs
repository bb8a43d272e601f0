//! The plant's frequency response from `u_cmd` to an output: analytic (from the linearisation)
//! or measured through the plant FMU by stepped sines, as the real test was.

use std::f64::consts::TAU;
use std::path::Path;

use control_design::{Complex, DMatrix, DVector};
use gimbal_physics::{DriveParams, LinearDrive};
use identify::frf::{log_space, Frf};

use crate::cosim::{Fmus, Rig};
use crate::error::{Error, Result, Setting};
use crate::parameters::{plant_params, Assignments};

/// How a response is obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Method {
    /// From the plant's linearisation at rest (friction reduced to its viscous part).
    Analytic,
    /// Sine by sine through the plant FMU, fitted in steady state (set the friction to zero
    /// for a linear measurement).
    SteppedSine,
}

/// The outputs of the plant's linearisation, in [`LinearDrive`]'s order.
pub const LINEAR_OUTPUTS: [&str; 4] = ["theta", "omega", "omega_meas", "current"];

/// Index of `output` in [`LINEAR_OUTPUTS`].
pub fn output_index(output: &str) -> Result<usize> {
    LINEAR_OUTPUTS
        .iter()
        .position(|o| *o == output)
        .ok_or_else(|| {
            format!(
                "output {output:?}: the plant's linear outputs are {}",
                LINEAR_OUTPUTS.join(", ")
            )
            .into()
        })
}

/// The analytic response of the plant with `params` at `freq_hz`.
pub fn analytic(params: &DriveParams, output: usize, freq_hz: &[f64]) -> Result<Vec<Complex<f64>>> {
    let lin =
        LinearDrive::new(params).map_err(|e| Error::setting(Setting::Set, format!(": {e}")))?;
    Ok(freq_hz
        .iter()
        .map(|&f| lin.frequency_response(f, output, 0))
        .collect())
}

/// Amplitude of the command in a stepped-sine test (V): small, far from the amplifier limit.
const SINE_AMPLITUDE: f64 = 0.05;

/// One stepped-sine point through the plant FMU with the plant parameters `set`: settle, then
/// fit sine, cosine, offset and drift over 4 periods, with the zero-order hold's effect on the
/// input divided out.
pub fn sine_point(
    fmus: &Fmus,
    set: &[(String, f64)],
    output: &str,
    f: f64,
) -> Result<Complex<f64>> {
    let per_period = (1.0 / (f * 1e-3)).ceil().max(32.0) as usize;
    let h = 1.0 / (f * per_period as f64);
    let settle = (12.0 * f).ceil() as usize * per_period;
    let total = settle + 4 * per_period;
    let mut rig = Rig::open_loop(fmus, set, 0.0)?;
    let y = [rig.plant_real(output)?];
    let w = TAU * f;
    let mut rows = Vec::with_capacity(4 * per_period);
    let mut value = [0.0];
    for k in 0..total {
        rig.set_command(SINE_AMPLITUDE * (w * k as f64 * h).sin())?;
        rig.advance_to((k + 1) as f64 * h)?;
        if k >= settle {
            rig.read(&y, &mut value)?;
            rows.push(((k + 1) as f64 * h, value[0]));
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

/// A frequency-response request.
#[derive(Clone, Debug)]
pub struct FrfRequest {
    /// Plant parameters.
    pub set: Assignments,
    /// Lowest frequency (Hz).
    pub from_hz: f64,
    /// Highest frequency (Hz).
    pub to_hz: f64,
    /// Number of log-spaced points.
    pub points: usize,
    /// Analytic or stepped sine.
    pub method: Method,
    /// Output: one of [`LINEAR_OUTPUTS`].
    pub output: String,
}

/// The stepped-sine response of `fmus`' plant at every frequency of `freq_hz`; `progress` hears
/// of each point (index, count, frequency).
pub fn stepped_sine(
    fmus: &Fmus,
    set: &[(String, f64)],
    output: &str,
    freq_hz: &[f64],
    progress: &dyn Fn(usize, usize, f64),
) -> Result<Vec<Complex<f64>>> {
    freq_hz
        .iter()
        .enumerate()
        .map(|(k, &f)| {
            progress(k, freq_hz.len(), f);
            sine_point(fmus, set, output, f)
        })
        .collect()
}

/// The response `request` asks for (stepped sines through the plant FMU in `fmu_dir`).
pub fn frf(
    request: &FrfRequest,
    fmu_dir: &Path,
    progress: &dyn Fn(usize, usize, f64),
) -> Result<Frf> {
    let r = request;
    if !(r.from_hz > 0.0 && r.to_hz > r.from_hz && (2..=1_000_000).contains(&r.points)) {
        return Err(Error::setting(
            Setting::FrequencyRange,
            format!(
                "{} to {} Hz in {} points: need 0 < from < to and 2 to 1000000 points",
                r.from_hz, r.to_hz, r.points
            ),
        ));
    }
    let freq = log_space(r.from_hz, r.to_hz, r.points);
    let index = output_index(&r.output)?;
    let params = plant_params(&r.set)?;
    let h = match r.method {
        Method::Analytic => analytic(&params, index, &freq)?,
        Method::SteppedSine => {
            let fmus = Fmus::load(fmu_dir, false)?;
            stepped_sine(&fmus, &r.set, &r.output, &freq, progress)?
        }
    };
    Ok(Frf::from_complex(freq, &h, "u_cmd", &r.output))
}
