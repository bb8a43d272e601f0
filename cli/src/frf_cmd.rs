//! `gimbal frf`: the arguments, and the response written as CSV.

use std::path::PathBuf;

use gimbal_sim::frf::{FrfRequest, Method};
use gimbal_sim::parameters::{plant_params, with_file};
use identify::frf::Frf;

use crate::args::parse_assignment;
use crate::progress::Progress;

/// Arguments of `gimbal frf`.
#[derive(clap::Args, Debug)]
pub struct FrfArgs {
    /// Plant parameters (NAME=VALUE, repeatable).
    #[arg(long = "set", value_parser = parse_assignment)]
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
    /// The plant output measured: omega_meas, omega, theta or current.
    #[arg(long, default_value = "omega_meas")]
    pub signal: String,
    /// Where to write the response (CSV; standard output when absent).
    #[arg(short = 'o', long, visible_alias = "out")]
    pub output: Option<PathBuf>,
    /// Where the FMUs are (stepped-sine).
    #[command(flatten)]
    pub fmu_dir: crate::args::FmuDirArg,
}

/// Progress of a stepped-sine measurement of `stage` on `progress`: point k of n at f Hz.
pub fn sine_progress<'a>(
    progress: &'a Progress,
    stage: &'static str,
) -> impl Fn(usize, usize, f64) + 'a {
    move |k, n, f| progress.update(k, n, stage, &format!("at {f:.3} Hz"))
}

/// Run `gimbal frf`; returns the CSV, or where it was written.
pub fn run(args: &FrfArgs) -> Result<String, String> {
    let text = response(args)?.to_csv();
    Ok(match &args.output {
        Some(path) => {
            gimbal_sim::output::write_file(path, &text)?;
            format!("wrote {}", path.display())
        }
        None => text,
    })
}

/// The frequency response `gimbal frf` prints.
pub fn response(args: &FrfArgs) -> Result<Frf, String> {
    let request = FrfRequest {
        set: with_file(args.params.as_deref(), &args.set).map_err(crate::said)?,
        from_hz: args.from_hz,
        to_hz: args.to_hz,
        points: args.points,
        method: args.method,
        output: args.signal.clone(),
    };
    if request.method == Method::SteppedSine {
        let params = plant_params(&request.set).map_err(crate::said)?;
        if params.breakaway_torque() > 0.0 {
            eprintln!(
                "warning: friction.static and friction.coulomb are on: the stepped sine's small \
                 command stays below breakaway where the response is weak (the load never moves: \
                 -inf dB) and sticks at every reversal elsewhere, so the result is no frequency \
                 response; set both to 0 for a linear test, as `gimbal diagnose --rerun-fmu` does"
            );
        }
    }
    let fmu_dir = match request.method {
        Method::SteppedSine => args.fmu_dir.resolve()?,
        Method::Analytic => std::path::PathBuf::new(),
    };
    let progress = Progress::on_stderr();
    let frf = gimbal_sim::frf::frf(
        &request,
        &fmu_dir,
        &sine_progress(&progress, "stepped sine"),
    )
    .map_err(crate::said)?;
    Ok(frf)
}
