//! `gimbal analyze`, `gimbal step-info`, `gimbal c2d`: the arguments of the analysis commands
//! (their results print as JSON).

use std::path::PathBuf;

use gimbal_sim::analysis::C2dMethod;

use crate::args::parse_assignment;

/// Arguments of `gimbal analyze`.
#[derive(clap::Args, Debug)]
pub struct AnalyzeArgs {
    /// Model: thesis-linear, plant, or a JSON file with A, B, C, D (SISO).
    #[arg(long)]
    pub model: String,
    /// Plant parameter overrides for `--model plant`.
    #[arg(long = "set", value_parser = parse_assignment)]
    pub set: Vec<(String, f64)>,
}

/// Arguments of `gimbal step-info`.
#[derive(clap::Args, Debug)]
pub struct StepInfoArgs {
    /// CSV file with a header row.
    pub csv: PathBuf,
    /// Column with the time (s).
    #[arg(long, default_value = "time")]
    pub time: String,
    /// Column with the response (the default is the rate in the CSV of `gimbal simulate -o`).
    #[arg(long, default_value = "omega")]
    pub signal: String,
    /// Final value to measure against (default: the last sample).
    #[arg(long = "final", allow_negative_numbers = true)]
    pub final_value: Option<f64>,
}

/// Arguments of `gimbal c2d`.
#[derive(clap::Args, Debug)]
pub struct C2dArgs {
    /// Model: thesis-linear, plant, or a JSON file with A, B, C, D.
    #[arg(long)]
    pub model: String,
    /// Sample time (s).
    #[arg(long)]
    pub ts: f64,
    /// Method.
    #[arg(long, value_enum, default_value = "zoh")]
    pub method: C2dMethod,
    /// Tustin pre-warp frequency (Hz).
    #[arg(long)]
    pub prewarp_hz: Option<f64>,
}
