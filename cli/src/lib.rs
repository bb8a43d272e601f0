//! The `gimbal` command line as a library: argument parsing, text and JSON reports, and plots
//! over the gimbal-sim library. The `gimbal` binary runs a command line through [`run`]; the
//! Python package (`gimbal_fmi`) builds each command's typed arguments ([`SimulateArgs`], ...)
//! from its keyword arguments and calls the command's function ([`simulation`], ...) inside
//! [`worded`], so both give the same numbers and the same refusals.

mod analyze_cmd;
pub mod args;
mod design_cmd;
mod diagnose_cmd;
mod fmu_cache;
mod frf_cmd;
mod frf_estimate_cmd;
mod html;
mod parameters;
mod plot;
mod progress;
mod records_report;
mod reproduce_cmd;
mod simulate_cmd;

pub use design_cmd::{design, DesignArgs};
pub use diagnose_cmd::{diagnosis, DiagnoseArgs};
pub use frf_cmd::{response, FrfArgs};
pub use frf_estimate_cmd::{estimated as frf_estimate, FrfEstimateArgs};
pub use parameters::{declared_parameters, DeclaredParameter};
pub use simulate_cmd::{simulation, SimulateArgs, Simulation};

use clap::{Parser, Subcommand};
use gimbal_sim::simulate::ControllerParam;

/// The command line: one subcommand.
#[derive(Parser)]
#[command(
    name = "gimbal",
    version,
    about = "Control design and analysis for the gimbal azimuth drive FMUs"
)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
    /// The command line as given, quoted as a shell reads it (reports cite it).
    #[arg(skip)]
    invocation: String,
}

impl Cli {
    /// Parse the process's command line, keeping it for the reports that cite it.
    pub fn from_env() -> Self {
        let mut cli = Self::parse();
        cli.invocation = shell_words::join(std::env::args());
        cli
    }
}

#[derive(Subcommand)]
enum Command {
    /// State-feedback and observer design with checks (controllability, observability, Riccati residual).
    Design(design_cmd::DesignArgs),
    /// Poles, DC gain, rank tests, gain/phase margins and -3 dB bandwidth of a SISO model (JSON).
    Analyze(analyze_cmd::AnalyzeArgs),
    /// Rise time (10-90 %), settling time (2 %) and overshoot of a recorded step response (JSON).
    StepInfo(analyze_cmd::StepInfoArgs),
    /// Discretise a model by zero-order hold or (pre-warped) Tustin (JSON).
    C2d(analyze_cmd::C2dArgs),
    /// Run the plant and controller FMUs in closed loop and measure the rate step response.
    Simulate(simulate_cmd::SimulateArgs),
    /// The plant's frequency response (analytic or stepped-sine through the FMU), as CSV.
    Frf(frf_cmd::FrfArgs),
    /// A frequency response from a time record (H1 with coherence: Welch, or whole periods),
    /// written as the CSV that `diagnose` reads.
    FrfEstimate(frf_estimate_cmd::FrfEstimateArgs),
    /// Compare a measured frequency response with the model: errors, named causes, the gain.
    Diagnose(diagnose_cmd::DiagnoseArgs),
    /// The thesis's Tables 3.2 and 3.3 next to this project's numbers, plots, and the pole search.
    Reproduce(reproduce_cmd::ReproduceArgs),
    /// Write the closed loop as an SSP package (SystemStructure.ssd with both FMUs as resources).
    Ssp(SspArgs),
}

/// Arguments of `gimbal ssp`.
#[derive(clap::Args, Debug)]
struct SspArgs {
    /// The .ssp file to write.
    #[arg(short = 'o', long, default_value = "build/GimbalRateLoop.ssp")]
    output: std::path::PathBuf,
    /// Where the FMUs are.
    #[command(flatten)]
    fmu_dir: args::FmuDirArg,
    /// The control law and filterset bound in the package.
    #[command(flatten)]
    law: args::LawArgs,
    /// Give the system its own connectors (rate_cmd in; omega, omega_meas, u_cmd out), for
    /// masters that drive inputs only through them, like fmpy's simulate_ssp. libcosim and Ecos
    /// load only the package without them.
    #[arg(long)]
    system_inputs: bool,
}

/// How errors name what the caller gave: the command line's flags, or the Python package's
/// keyword arguments.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wording {
    /// `--poles-hz`, `--set`: the command line.
    Flags,
    /// `poles_hz`, `params`: the Python package's keywords.
    Keywords,
}

thread_local! {
    /// The wording of the call running on this thread (the Python package sets it per call).
    static WORDING: std::cell::Cell<Wording> = const { std::cell::Cell::new(Wording::Flags) };
}

/// Run `call` with errors worded `wording`: a caller that builds a command's arguments itself
/// (the Python package) builds and runs them inside it.
pub fn worded<R>(wording: Wording, call: impl FnOnce() -> R) -> R {
    let before = WORDING.with(|w| w.replace(wording));
    let out = call();
    WORDING.with(|w| w.set(before));
    out
}

/// The start values of both FMUs in `fmu_dir` (the nominal values of a study), by name.
pub fn start_values(fmu_dir: &std::path::Path) -> Result<Vec<(String, f64)>, String> {
    gimbal_sim::cosim::start_values(fmu_dir).map_err(said)
}

/// The one name of the control law `text` spells as the command line reads it (`place`, `PP`,
/// `pole-placement` or 2 are `pole_placement`); `None` for no law.
pub fn law_named(text: &str) -> Option<&'static str> {
    gimbal_sim::simulate::Law::parse(text).map(gimbal_sim::simulate::Law::name)
}

/// A library error as the caller says it: a setting by its flag, or by its keyword.
pub(crate) fn said(e: gimbal_sim::Error) -> String {
    match WORDING.with(std::cell::Cell::get) {
        Wording::Flags => e.worded(|s| flag(s).to_string()),
        Wording::Keywords => e.worded(|s| keyword(s).to_string()),
    }
}

/// The Python package's keyword of a library setting (its own name, but plant parameters
/// are `params`).
fn keyword(setting: gimbal_sim::Setting) -> &'static str {
    match setting {
        gimbal_sim::Setting::Set => "params",
        other => other.name(),
    }
}

/// A command-line flag as the caller says it: `--law`, or `law` in the Python package.
pub(crate) fn said_flag(flag: &str) -> String {
    match WORDING.with(std::cell::Cell::get) {
        Wording::Flags => flag.to_string(),
        Wording::Keywords => keyword_of_flag(flag),
    }
}

/// The keyword of a command-line argument as clap names it (`--rate-cmd <RATE_CMD>`: rate_cmd;
/// `--set`: params; `--params`: params_file).
fn keyword_of_flag(argument: &str) -> String {
    let flag = argument.split_whitespace().next().unwrap_or(argument);
    match flag.trim_start_matches('-') {
        "set" => "params".into(),
        "params" => "params_file".into(),
        name => name.replace('-', "_"),
    }
}

/// The command-line flag of a library setting.
fn flag(setting: gimbal_sim::Setting) -> &'static str {
    use gimbal_sim::Setting::*;
    match setting {
        Model => "--model",
        PolesHz => "--poles-hz",
        ObserverHz => "--observer-hz",
        Q => "--q",
        R => "--r",
        Weights => "--q/--r",
        WriteParams => "--write-params",
        Set => "--set",
        Discretisation => "--ts/--prewarp-hz",
        Segments => "--segments",
        FrequencyRange => "--from-hz/--to-hz/--points",
        StepSize => "--step-size",
        Duration => "--duration",
        Step => "--step",
        Margins => "--margins",
    }
}

/// Pretty JSON of a result, or its error's message.
fn json<T: serde::Serialize>(result: gimbal_sim::Result<T>) -> Result<String, String> {
    result
        .map(|v| serde_json::to_string_pretty(&v).expect("results serialise"))
        .map_err(said)
}

/// Run a parsed command line; returns the text to print or the error's message.
pub fn run(cli: Cli) -> Result<String, String> {
    use gimbal_sim::analysis;
    match cli.command {
        Command::Design(args) => design_cmd::run(&args),
        Command::Analyze(a) => json(analysis::analyze(&a.model, &a.set)),
        Command::StepInfo(a) => json(analysis::step_metrics(
            &a.csv,
            &a.time,
            &a.signal,
            a.final_value,
        )),
        Command::C2d(a) => json(analysis::discretise(&a.model, a.ts, a.method, a.prewarp_hz)),
        Command::Reproduce(args) => reproduce_cmd::run(&args),
        Command::Frf(args) => frf_cmd::run(&args),
        Command::FrfEstimate(args) => frf_estimate_cmd::run(&args),
        Command::Diagnose(mut args) => {
            args.invocation = cli.invocation;
            diagnose_cmd::run(&args)
        }
        Command::Ssp(args) => {
            let (law, filterset) = args.law.resolve(&[])?;
            let params = vec![
                (
                    ControllerParam::Law.name().to_string(),
                    gimbal_sim::ssp::Value::Integer(law.into()),
                ),
                (
                    ControllerParam::Filterset.name().to_string(),
                    gimbal_sim::ssp::Value::Integer(filterset.into()),
                ),
            ];
            gimbal_sim::ssp::write_ssp(
                &args.output,
                &args.fmu_dir.resolve()?,
                &params,
                args.system_inputs,
            )?;
            Ok(format!("wrote {}", args.output.display()))
        }
        Command::Simulate(args) => simulate_cmd::run(&args),
    }
}

/// Parse `argv` (without the program name) and run it, as `gimbal ARGV...` would; a parse error
/// is clap's message, without its `error: ` prefix.
pub fn run_args<I, T>(argv: I) -> Result<String, String>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let argv: Vec<std::ffi::OsString> = std::iter::once(std::ffi::OsString::from("gimbal"))
        .chain(argv.into_iter().map(Into::into))
        .collect();
    let mut cli = Cli::try_parse_from(&argv).map_err(parse_error)?;
    cli.invocation = shell_words::join(argv.iter().map(|a| a.to_string_lossy()));
    run(cli)
}

/// A parse error's message as the command line prints it, without clap's `error: ` prefix; in
/// keyword wording, an invalid value is said by its keyword with the values it may take.
fn parse_error(e: clap::Error) -> String {
    use clap::error::{ContextKind, ContextValue};
    use std::error::Error as _;
    if WORDING.with(std::cell::Cell::get) == Wording::Keywords {
        let text = |kind| match e.get(kind) {
            Some(ContextValue::String(s)) => Some(s.clone()),
            Some(ContextValue::Strings(v)) => Some(v.join(", ")),
            _ => None,
        };
        if let (Some(argument), Some(value)) = (
            text(ContextKind::InvalidArg),
            text(ContextKind::InvalidValue),
        ) {
            let mut out = format!("{}={value:?}: invalid value", keyword_of_flag(&argument));
            if let Some(valid) = text(ContextKind::ValidValue) {
                out += &format!(" (one of {valid})");
            }
            if let Some(suggested) = text(ContextKind::SuggestedValue) {
                out += &format!("; did you mean {suggested:?}?");
            }
            if let Some(source) = e.source() {
                out += &format!(": {source}");
            }
            return out;
        }
    }
    let text = e.render().to_string();
    text.strip_prefix("error: ")
        .unwrap_or(&text)
        .trim_end()
        .to_string()
}

#[cfg(test)]
mod tests {
    use super::{design, run_args, worded, DesignArgs, Wording};

    #[test]
    fn errors_name_flags_on_the_command_line_and_keywords_for_python() {
        let bad_law = ["simulate", "--law", "lqx"];
        assert!(run_args(bad_law).unwrap_err().contains("'--law <LAW>'"));
        let two_poles = DesignArgs {
            model: "thesis-linear".into(),
            poles_hz: vec![-10.0, -15.0],
            ..DesignArgs::default()
        };
        let e = worded(Wording::Keywords, || design(&two_poles)).unwrap_err();
        assert!(e.starts_with("poles_hz: 2 values given"), "{e}");
        let cli = ["design", "--model", "thesis-linear", "--poles-hz=-10,-15"];
        let e = run_args(cli).unwrap_err();
        assert!(e.starts_with("--poles-hz: 2 values given"), "{e}");
        let e = worded(Wording::Keywords, || super::args::assignment("law", "pid")).unwrap_err();
        assert!(e.starts_with("params law") && !e.contains("--"), "{e}");
    }

    #[test]
    fn the_design_defaults_are_the_commands() {
        use clap::{Args, FromArgMatches};
        let parser = DesignArgs::augment_args(clap::Command::new("design"));
        let parsed = DesignArgs::from_arg_matches(&parser.get_matches_from(["design"])).unwrap();
        assert_eq!(
            format!("{parsed:?}"),
            format!("{:?}", DesignArgs::default())
        );
    }
}
