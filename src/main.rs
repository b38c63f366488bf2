//! The `serpens` command line. Argument parsing and exit codes only; the library does the work.
//!
//! Exit codes: 0 success, 1 a mission failed or aborted, 2 bad input.
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use serpens::inspect::{self, Placement, Request};
use serpens::robot::Robot;

#[derive(Parser)]
#[command(
    name = "serpens",
    version,
    about = "Missions for wheeled snake robots, simulated or on Dynamixel servos"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Look inside one configuration: matrices, ranks, V2/V3, poses, wheels (and the input).
    Model(ModelArgs),
    /// Time the control core on the paper robot (run with --release).
    Bench(BenchArgs),
}

#[derive(clap::Args)]
struct ModelArgs {
    /// Robot description file.
    #[arg(long)]
    robot: PathBuf,
    /// Head pose x,y,z,R,P,Y (m, rad).
    #[arg(
        long,
        allow_hyphen_values = true,
        conflicts_with = "base_pose",
        required_unless_present = "base_pose"
    )]
    head_pose: Option<String>,
    /// Base pose x,y,yaw of the first base link (m, rad).
    #[arg(long, allow_hyphen_values = true)]
    base_pose: Option<String>,
    /// The n + n_h + 1 entries of ψ~ (rad), in the conventions' order.
    #[arg(long, allow_hyphen_values = true)]
    psi: String,
    /// Wheel mode, head to tail, e.g. LLGGGLGGLLGGLLG.
    #[arg(long)]
    mode: String,
    /// 1 (head pose model, Eq. 3) or 2 (two-point model, Eq. 7).
    #[arg(long)]
    phase: u32,
    /// Commanded rate ẇ_d: 6 values (phase 1) or 9 (phase 2); adds u_c, u_ker, u, v1, v, eta.
    #[arg(long, allow_hyphen_values = true)]
    pdot: Option<String>,
    /// Controller parameters (YAML); default: the paper's.
    #[arg(long)]
    params: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
struct BenchArgs {
    /// Robot description file.
    #[arg(long, default_value = "missions/robots/paper_snake15.yaml")]
    robot: PathBuf,
    /// Timed repetitions per figure.
    #[arg(long, default_value_t = 20)]
    repeats: usize,
    /// Evaluate candidates on one thread.
    #[arg(long)]
    sequential: bool,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// An error that ends the program with a code.
struct Failure {
    code: u8,
    message: String,
}

fn bad_input(message: impl std::fmt::Display) -> Failure {
    Failure {
        code: 2,
        message: message.to_string(),
    }
}

fn numbers(flag: &str, text: &str) -> Result<Vec<f64>, Failure> {
    text.split(',')
        .map(|t| {
            t.trim()
                .parse::<f64>()
                .map_err(|_| bad_input(format!("{flag}: `{t}` is not a number")))
        })
        .collect()
}

fn fixed<const N: usize>(flag: &str, text: &str) -> Result<[f64; N], Failure> {
    let v = numbers(flag, text)?;
    v.try_into()
        .map_err(|v: Vec<f64>| bad_input(format!("{flag} needs {N} values (got {})", v.len())))
}

fn model(args: &ModelArgs) -> Result<(), Failure> {
    let robot = Robot::load(&args.robot).map_err(bad_input)?;
    let placement = match (&args.head_pose, &args.base_pose) {
        (Some(h), _) => Placement::Head(fixed::<6>("--head-pose", h)?),
        (None, Some(b)) => Placement::Base(fixed::<3>("--base-pose", b)?),
        (None, None) => return Err(bad_input("give --head-pose or --base-pose")),
    };
    let params = match &args.params {
        Some(p) => inspect::load_params(p).map_err(bad_input)?,
        None => Default::default(),
    };
    let req = Request {
        placement,
        psi: numbers("--psi", &args.psi)?,
        mode: args.mode.clone(),
        phase: args.phase,
        pdot: args
            .pdot
            .as_deref()
            .map(|p| numbers("--pdot", p))
            .transpose()?,
        params,
    };
    let report = inspect::inspect(&robot, &req).map_err(bad_input)?;
    if args.json {
        let text = serde_json::to_string(&report).map_err(|e| Failure {
            code: 1,
            message: e.to_string(),
        })?;
        println!("{text}");
    } else {
        print!("{}", report.render());
    }
    Ok(())
}

fn bench(args: &BenchArgs) -> Result<(), Failure> {
    let robot = Robot::load(&args.robot).map_err(bad_input)?;
    let params = serpens::control::ControlParams {
        parallel: !args.sequential,
        ..Default::default()
    };
    let r = serpens::perf::run(&robot, &params, args.repeats.max(1));
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&r).map_err(|e| Failure {
                code: 1,
                message: e.to_string()
            })?
        );
    } else {
        println!(
            "robot {} (n = {}, n_h = {}), {} thread(s), median of {} runs",
            robot.name, robot.n, robot.n_h, r.threads, r.repeats
        );
        println!(
            "  control step (mode fixed)            {:>10.1} µs",
            r.control_step_us
        );
        println!(
            "  mode selection, 5 candidates          {:>10.2} ms",
            r.select_5_ms
        );
        println!(
            "  mode selection, all {:>4} of phase 1   {:>10.1} ms",
            r.modes_phase1, r.select_all_phase1_ms
        );
        println!(
            "  mode selection, all {:>4} of phase 2   {:>10.1} ms",
            r.modes_phase2, r.select_all_phase2_ms
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    let result = match &cli.command {
        Command::Model(a) => model(a),
        Command::Bench(a) => bench(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
