//! `gimbal`: the command line over the gimbal-sim library (see the `gimbal_cli` library).

use std::process::ExitCode;

use gimbal_cli::{run, Cli};

fn main() -> ExitCode {
    // Ctrl-C: the file being written is removed, not left half-written (the outputs themselves
    // appear only when complete).
    let _ = ctrlc::set_handler(|| {
        gimbal_sim::output::remove_partial_files();
        std::process::exit(130);
    });
    match run(Cli::from_env()) {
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
