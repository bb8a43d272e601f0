//! `gimbal`: control design and analysis for the gimbal azimuth drive.

mod analyze_cmd;
mod design_cmd;
mod master;
mod models;
mod plot;
mod simulate_cmd;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "gimbal",
    version,
    about = "Control design and analysis for the gimbal azimuth drive FMUs"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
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
}

fn run(cli: Cli) -> Result<String, String> {
    let pretty =
        |v: serde_json::Value| serde_json::to_string_pretty(&v).expect("JSON values serialise");
    match cli.command {
        Command::Design(args) => {
            let design = design_cmd::design(&args)?;
            Ok(if args.json {
                serde_json::to_string_pretty(&design).expect("designs serialise")
            } else {
                design_cmd::report(&design)
            })
        }
        Command::Analyze(args) => analyze_cmd::analyze(&args).map(pretty),
        Command::StepInfo(args) => analyze_cmd::step_info_of(&args).map(pretty),
        Command::C2d(args) => analyze_cmd::c2d_of(&args).map(pretty),
        Command::Simulate(args) => {
            let trace = simulate_cmd::run(&args)?;
            let metrics = simulate_cmd::metrics(&args, &trace)?;
            if let Some(path) = &args.output {
                simulate_cmd::write_csv(path, &trace)?;
            }
            if let Some(path) = &args.plot {
                simulate_cmd::draw(
                    path,
                    &format!("Rate step response, {:?} law", args.law),
                    &trace,
                )?;
            }
            Ok(if args.json {
                serde_json::to_string_pretty(&metrics).expect("metrics serialise")
            } else {
                simulate_cmd::report(&metrics)
            })
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(text) => {
            println!("{}", text.trim_end());
            ExitCode::SUCCESS
        }
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::from(2)
        }
    }
}
