//! `gimbal`: the command line over the gimbal-sim library (see the `gimbal_cli` library).

use std::process::ExitCode;

use clap::Parser;
use gimbal_cli::{run, Cli};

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
