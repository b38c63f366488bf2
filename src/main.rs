//! The `serpens` command line. Argument parsing and exit codes only; the library does the work.
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a mission without running it; prints `file:line:col: message`, exits with 2 on
    /// errors.
    Check { mission: PathBuf },
}

fn main() -> ExitCode {
    match Cli::parse().command {
        None => {
            println!("serpens {}", env!("CARGO_PKG_VERSION"));
            ExitCode::SUCCESS
        }
        Some(Command::Check { mission }) => {
            let diagnostics = serpens::mission::check_mission(&mission);
            for d in &diagnostics {
                eprintln!("{d}");
            }
            if serpens::mission::check::has_errors(&diagnostics) {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            }
        }
    }
}
