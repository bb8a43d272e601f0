//! `gimbal`: control design and analysis for the gimbal azimuth drive.

mod analyze_cmd;
mod design_cmd;
mod diagnose_cmd;
mod frf_cmd;
mod master;
mod models;
mod plot;
mod record_fit;
mod replay;
mod replay_cmd;
mod reproduce_cmd;
mod simulate_cmd;
mod ssp;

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
    /// The plant's frequency response (analytic or stepped-sine through the FMU), as CSV.
    Frf(frf_cmd::FrfArgs),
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
    /// Folder with GimbalAzimuthPlant.fmu and GimbalRateController.fmu.
    #[arg(long, default_value = "build/fmus")]
    fmu_dir: std::path::PathBuf,
    /// Control law for resources/parameters.ssv.
    #[arg(long, value_enum, default_value = "classical")]
    law: simulate_cmd::LawArg,
    /// Filterset of the classical law.
    #[arg(long, value_enum, default_value = "gimbal")]
    filterset: simulate_cmd::FiltersetArg,
}

fn run(cli: Cli) -> Result<String, String> {
    let pretty =
        |v: serde_json::Value| serde_json::to_string_pretty(&v).expect("JSON values serialise");
    match cli.command {
        Command::Design(args) => {
            let design = design_cmd::design(&args)?;
            if let Some(path) = &args.write_params {
                let params = design_cmd::controller_parameters(&args)?;
                ssp::write_ssv(path, "GimbalRateController", &params)?;
            }
            Ok(if args.json {
                serde_json::to_string_pretty(&design).expect("designs serialise")
            } else {
                design_cmd::report(&design)
            })
        }
        Command::Analyze(args) => analyze_cmd::analyze(&args).map(pretty),
        Command::StepInfo(args) => analyze_cmd::step_info_of(&args).map(pretty),
        Command::C2d(args) => analyze_cmd::c2d_of(&args).map(pretty),
        Command::Reproduce(args) => reproduce_cmd::reproduce(&args),
        Command::Frf(args) => {
            let text = frf_cmd::frf(&args)?;
            Ok(match &args.out {
                Some(path) => format!("wrote {}", path.display()),
                None => text,
            })
        }
        Command::Diagnose(args) => {
            let result = diagnose_cmd::run(&args)?;
            Ok(if args.json {
                pretty(result)
            } else if result["kind"] == "time" {
                replay_cmd::report(&result)
            } else {
                diagnose_cmd::report(&result)
            })
        }
        Command::Ssp(args) => {
            let params = vec![
                ("law".to_string(), ssp::Value::Integer(args.law as i32)),
                (
                    "classical.filterset".to_string(),
                    ssp::Value::Integer(args.filterset as i32),
                ),
            ];
            ssp::write_ssp(&args.output, &args.fmu_dir, &params)?;
            Ok(format!("wrote {}", args.output.display()))
        }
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
