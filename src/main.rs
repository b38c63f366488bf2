//! The `serpens` command line. Argument parsing and exit codes only; the library does the work.
#![forbid(unsafe_code)]

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use serpens::backend::dynamixel::cli::{run_emulate, run_servo, EmulateArgs, ServoCommand};

#[derive(Parser)]
#[command(name = "serpens", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Cmd>,
}

#[derive(Subcommand)]
enum Cmd {
    /// Talk to Dynamixel servos (bring-up, diagnosis).
    #[command(subcommand)]
    Servo(ServoCommand),
    /// Serve an emulated servo chain on a pseudo-terminal.
    Emulate(EmulateArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => {
            println!("serpens {}", env!("CARGO_PKG_VERSION"));
            return ExitCode::SUCCESS;
        }
        Some(Cmd::Servo(cmd)) => run_servo(&cmd, &mut std::io::stdout().lock()),
        Some(Cmd::Emulate(args)) => run_emulate(&args).map(|()| 0),
    };
    match result {
        Ok(code) => ExitCode::from(u8::try_from(code).unwrap_or(1)),
        Err(e) => {
            eprintln!("serpens: {e}");
            ExitCode::FAILURE
        }
    }
}
