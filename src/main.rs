//! The `serpens` command line. Argument parsing and exit codes only; the library does the work.
//!
//! Exit codes: 0 success, 1 a mission failed or aborted, 2 bad input, 141 standard output
//! closed by its reader (`serpens … | head`).
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use serpens::backend::dynamixel::cli::{run_emulate, run_servo, EmulateArgs, ServoCommand};
use serpens::inspect::{self, Placement, Request};
use serpens::mission::operator::{Console, LiveKind, LiveOperator};
use serpens::robot::Robot;

/// `println!` to standard output, except that a reader who has gone away (`serpens run … |
/// head -1`) ends the program quietly with 141, the shell's code for a broken pipe, instead of
/// a panic; any other write error ends it with a message and 1.
macro_rules! outln {
    ($($arg:tt)*) => {
        write_stdout(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `print!` as [`outln!`] does it.
macro_rules! out {
    ($($arg:tt)*) => {
        write_stdout(format_args!($($arg)*))
    };
}

fn write_stdout(args: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = stdout.write_fmt(args).and_then(|()| stdout.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(141);
        }
        eprintln!("error: standard output: {e}");
        std::process::exit(1);
    }
}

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
    /// Validate a mission without moving anything.
    Check(CheckArgs),
    /// Show a mission before running it: start poses and contact, V2/V3, targets, warnings.
    Preview(PreviewArgs),
    /// Write a commented mission to start from: door, head, transport or blank.
    New(NewArgs),
    /// Run a mission (on the simulator by default).
    Run(RunArgs),
    /// Run every mission under the paths on the simulator against its expectations.
    Test(TestArgs),
    /// Rebuild report.html from a telemetry file.
    Report(ReportArgs),
    /// Export a telemetry file for Foxglove, Lichtblick or Rerun (MCAP, Foxglove schemas).
    Export(ExportArgs),
    /// Talk to Dynamixel servos (bring-up, diagnosis).
    #[command(subcommand)]
    Servo(ServoCommand),
    /// Serve an emulated servo chain on a pseudo-terminal.
    Emulate(EmulateArgs),
    /// Robustness campaigns: one mission on many perturbed worlds, robots and starts
    /// (docs/sweeps.md).
    #[command(subcommand)]
    Sweep(SweepCommand),
    /// Print the JSON Schema of a file format (the committed copies are in schemas/).
    Schema(SchemaArgs),
}

#[derive(clap::Args)]
struct SchemaArgs {
    /// The file format.
    #[arg(value_enum)]
    kind: serpens::schema::SchemaKind,
}

#[derive(Subcommand)]
enum SweepCommand {
    /// Run every case on this machine (resumable: cases already done are skipped).
    Run(SweepRunArgs),
    /// Write DIR/report.html from DIR/cases.jsonl.
    Report(SweepDirArgs),
    /// Write the case list and sbatch scripts for a Slurm job array.
    Plan(SweepPlanArgs),
    /// Run one planned case and write its result file (what each array task runs).
    Case(SweepCaseArgs),
    /// Merge the result files into DIR/cases.jsonl and DIR/results.csv; list the cases that
    /// did not run.
    Collect(SweepDirArgs),
}

#[derive(clap::Args)]
struct SweepDraw {
    /// Sweep file (docs/sweeps.md).
    sweep: PathBuf,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    /// Number of cases (replaces the file's `samples`).
    #[arg(long)]
    samples: Option<u64>,
    /// Seed of the draws (replaces the file's `seed`).
    #[arg(long)]
    seed: Option<u64>,
    /// Keep telemetry and report of passed cases too (failed ones are always kept).
    #[arg(long)]
    keep_passed: bool,
}

#[derive(clap::Args)]
struct SweepRunArgs {
    #[command(flatten)]
    draw: SweepDraw,
    /// Cases run at once; default: the number of cores.
    #[arg(long)]
    jobs: Option<usize>,
}

#[derive(clap::Args)]
struct SweepPlanArgs {
    #[command(flatten)]
    draw: SweepDraw,
    /// Write sbatch scripts for Slurm (the only scheduler supported).
    #[arg(long, required = true)]
    slurm: bool,
    /// At most this many array tasks at once.
    #[arg(long)]
    array_max: Option<u32>,
    /// Slurm partition.
    #[arg(long)]
    partition: Option<String>,
    /// Time limit of one case's task (Slurm format, e.g. 00:10:00).
    #[arg(long)]
    time: Option<String>,
    /// Submit with sbatch and print the job ids.
    #[arg(long)]
    submit: bool,
    /// Plan only the cases without a result in --out (after a collect listed them).
    #[arg(long)]
    missing: bool,
}

#[derive(clap::Args)]
struct SweepCaseArgs {
    /// Sweep folder written by `serpens sweep plan`.
    dir: PathBuf,
    /// Case index (the array task id).
    #[arg(long)]
    index: u64,
}

#[derive(clap::Args)]
struct SweepDirArgs {
    /// Sweep folder.
    dir: PathBuf,
}

#[derive(clap::Args)]
struct CheckArgs {
    /// Mission file (.yaml or .rhai).
    mission: PathBuf,
    /// Replace the mission's world file (the start is checked in it).
    #[arg(long)]
    world: Option<PathBuf>,
    /// `text`: one `file:line:col: message` a line on stderr; `json`: one JSON object on stdout
    /// (file, line, column, end, severity, message of each diagnostic) for editors and CI.
    #[arg(long, value_enum, default_value = "text")]
    format: CheckFormat,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum CheckFormat {
    Text,
    Json,
}

#[derive(clap::Args)]
struct NewArgs {
    /// The template: door (the door pass), head (raise, look, lower the head), transport
    /// (move the tail, head held) or blank.
    #[arg(value_parser = clap::builder::PossibleValuesParser::new(serpens::new::TEMPLATES))]
    template: String,
    /// The mission's name; the file is NAME.yaml.
    name: String,
    /// Folder to write it into.
    #[arg(long, default_value = ".")]
    dir: PathBuf,
}

#[derive(clap::Args)]
struct PreviewArgs {
    /// Mission file (.yaml or .rhai).
    mission: PathBuf,
    /// Replace the mission's world file.
    #[arg(long)]
    world: Option<PathBuf>,
    /// Also draw the start posture, the walls and door and the target paths (top and side view).
    #[arg(long, value_name = "FILE")]
    svg: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum BackendChoice {
    Sim,
    /// The rigid-body simulator (docs/physics.md).
    Physics,
    Dynamixel,
}

#[derive(clap::Args)]
struct RunArgs {
    /// Mission file (.yaml or .rhai).
    mission: PathBuf,
    /// Where the mission runs.
    #[arg(long, value_enum, default_value = "sim")]
    backend: BackendChoice,
    /// Replace the mission's world file: in simulation the world; on hardware the measured door
    /// (its `door:` section) and the frames (docs/world-file.md).
    #[arg(long)]
    world: Option<PathBuf>,
    /// Output folder for telemetry.jsonl and report.html.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Write the summary as JSON to this file.
    #[arg(long)]
    summary_json: Option<PathBuf>,
    /// Pace the simulation in real time (implied by a live operator and by --live).
    #[arg(long)]
    realtime: bool,
    /// Serve the run live on the Foxglove WebSocket protocol (connect Foxglove or Lichtblick to
    /// ws://ADDR); the topics and schemas of `serpens export --mcap` (docs/telemetry.md).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = serpens::telemetry::live::DEFAULT_ADDR)]
    live: Option<String>,
    /// Operator input: a scripted operator file (YAML or CSV), or a person driving live with
    /// `keyboard` (in a terminal) or `gamepad` (a build with `--features gamepad`). A live
    /// operator implies --realtime on the simulator. A file named `keyboard` or `gamepad`: give
    /// it as `./keyboard`. Key map: docs/door_pass.md, "Driving it yourself".
    #[arg(long, value_name = "FILE|keyboard|gamepad", value_parser = operator_arg)]
    operator: Option<OperatorArg>,
    /// Stop after this much mission time (s).
    #[arg(long, default_value_t = 600.0)]
    time_limit_s: f64,
    /// Serial device of the bus (--backend dynamixel), e.g. /dev/ttyUSB0 or the pty of
    /// `serpens emulate`.
    #[arg(long, required_if_eq("backend", "dynamixel"))]
    port: Option<String>,
    /// Bus baud rate (bit/s) for --backend dynamixel; default: the robot file's.
    #[arg(long)]
    baud: Option<u32>,
    /// Rigid-body time step (s) for --backend physics; default 0.005 (docs/physics.md).
    #[arg(long)]
    physics_step_s: Option<f64>,
    /// Solver iterations per step for --backend physics; default 4 (docs/physics.md).
    #[arg(long)]
    physics_iterations: Option<usize>,
    /// Gauss–Seidel iterations per solver iteration for --backend physics; default 1.
    #[arg(long)]
    physics_pgs_iterations: Option<usize>,
    /// How the wheels turn on their links for --backend physics; default multibody
    /// (docs/physics.md, "Speed").
    #[arg(long, value_enum, value_name = "AXLES")]
    physics_wheel_axles: Option<serpens::backend::physics::WheelAxles>,
    /// What drives the head estimate: the commanded input (the paper's) or the measured joint
    /// motion (docs/control.md, "Estimator"); default: the mission's `estimate:`, else
    /// commanded.
    #[arg(long, value_enum, value_name = "SOURCE")]
    estimate: Option<serpens::control::EstimateSource>,
    #[command(flatten)]
    noise: Noise,
}

/// How much a run prints.
#[derive(clap::Args, Clone, Copy, Debug, Default)]
struct Noise {
    /// Print only the outcome line (and errors): no phases, no `log()` lines, no summary table.
    #[arg(short, long, conflicts_with = "verbose")]
    quiet: bool,
    /// More detail: `-v` also shows each mission's phases and `log()` lines under `serpens
    /// test` and the library's info messages; `-vv` its debug messages (RUST_LOG overrides).
    #[arg(short, long, action = clap::ArgAction::Count)]
    verbose: u8,
}

/// `--operator`: a file, or a live device named by its bare word.
#[derive(Clone, Debug, PartialEq)]
enum OperatorArg {
    File(PathBuf),
    Live(LiveKind),
}

fn operator_arg(text: &str) -> Result<OperatorArg, String> {
    Ok(match text {
        "keyboard" => OperatorArg::Live(LiveKind::Keyboard),
        "gamepad" => OperatorArg::Live(LiveKind::Gamepad),
        "" => return Err("give an operator file, `keyboard` or `gamepad`".into()),
        file => OperatorArg::File(PathBuf::from(file)),
    })
}

#[derive(clap::Args)]
struct TestArgs {
    /// Mission files or folders (searched for .yaml and .rhai missions).
    #[arg(default_value = "missions")]
    paths: Vec<PathBuf>,
    #[command(flatten)]
    noise: Noise,
}

#[derive(clap::Args)]
struct ExportArgs {
    /// Telemetry file (telemetry.jsonl).
    telemetry: PathBuf,
    /// MCAP file to write (Foxglove schemas, JSON; see docs/telemetry.md).
    #[arg(long, required_unless_present = "svg_summary")]
    mcap: Option<PathBuf>,
    /// Also (or instead) write Fig. 9(b) as one standalone SVG (docs/report.md); the same file
    /// as `serpens report --figures DIR` writes to DIR/fig9b.svg.
    #[arg(long)]
    svg_summary: Option<PathBuf>,
}

#[derive(clap::Args)]
struct ReportArgs {
    /// Telemetry file (telemetry.jsonl).
    telemetry: PathBuf,
    /// Output file; default: report.html next to the telemetry.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write Fig. 9(b) (the weighted evaluation functions and the mode raster) as one
    /// standalone SVG, DIR/fig9b.svg, for a paper, and as DIR/fig9b.png for slides
    /// (docs/report.md).
    #[arg(long, value_name = "DIR")]
    figures: Option<PathBuf>,
    /// Pixels of fig9b.png per SVG unit (the SVG is 900 units wide), 0.25 to 8.
    #[arg(
        long,
        value_name = "FACTOR",
        default_value_t = serpens::telemetry::raster::DEFAULT_SCALE,
        value_parser = png_scale,
        requires = "figures"
    )]
    png_scale: f64,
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
    /// World of the simulator figure (one simulated second of the robot in it).
    #[arg(long, default_value = "missions/worlds/paper_door.yaml")]
    world: PathBuf,
    /// Mission of the whole-run figure (simulated runs, no telemetry files).
    #[arg(long, default_value = "missions/door_pass.yaml")]
    door_mission: PathBuf,
    /// Timed runs of the whole-run figure (its median; every run's figure is in the JSON).
    #[arg(long, default_value_t = 5)]
    door_runs: usize,
    /// Skip the two simulator figures (null in the JSON).
    #[arg(long)]
    skip_sim: bool,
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
        outln!("{text}");
    } else {
        out!("{}", report.render());
    }
    Ok(())
}

fn bench(args: &BenchArgs) -> Result<(), Failure> {
    let robot = Robot::load(&args.robot).map_err(bad_input)?;
    let params = serpens::control::ControlParams {
        parallel: !args.sequential,
        ..Default::default()
    };
    let mut r = serpens::perf::run(&robot, &params, args.repeats.max(1));
    let mut door_outcome = None;
    if !args.skip_sim {
        let world = serpens::backend::sim::World::load(&args.world).map_err(bad_input)?;
        r.sim_realtime_factor = Some(
            serpens::perf::sim_realtime_factor(&robot, &world, args.repeats.max(1))
                .map_err(bad_input)?,
        );
        let run = serpens::perf::door_run_realtime_factor(&args.door_mission, args.door_runs)
            .map_err(bad_input)?;
        r.door_run_realtime_factor = Some(run.realtime_factor);
        r.door_run_realtime_factors = run.realtime_factors;
        r.door_run_selections = Some(serpens::perf::door_run_selections(
            &robot,
            &run.selections,
            &params,
        ));
        door_outcome = Some(run.outcome);
    }
    if args.json {
        outln!(
            "{}",
            serde_json::to_string(&r).map_err(|e| Failure {
                code: 1,
                message: e.to_string()
            })?
        );
    } else {
        outln!(
            "robot {} (n = {}, n_h = {}), {} thread(s), median of {} runs",
            robot.name,
            robot.n,
            robot.n_h,
            r.threads,
            r.repeats
        );
        outln!(
            "  control step (mode fixed)            {:>10.1} µs",
            r.control_step_us
        );
        outln!(
            "  mode selection, 5 candidates          {:>10.2} ms",
            r.select_5_ms
        );
        outln!(
            "  mode selection, all {:>4} of phase 1   {:>10.1} ms",
            r.modes_phase1,
            r.select_all_phase1_ms
        );
        outln!(
            "  mode selection, all {:>4} of phase 2   {:>10.1} ms",
            r.modes_phase2,
            r.select_all_phase2_ms
        );
        outln!(
            "  the same with the reference kernels    {:>10.1} ms, {:.1} ms",
            r.select_all_phase1_reference_ms,
            r.select_all_phase2_reference_ms
        );
        outln!(
            "  the same with the fast Jacobi kernels  {:>10.1} ms, {:.1} ms",
            r.select_all_phase1_jacobi_ms,
            r.select_all_phase2_jacobi_ms
        );
        if let (Some(sim), Some(run), Some(outcome)) = (
            r.sim_realtime_factor,
            r.door_run_realtime_factor,
            door_outcome,
        ) {
            outln!("  simulator, one simulated second       {sim:>10.0}× real time");
            if let Some(d) = &r.door_run_selections {
                outln!(
                    "  the door run's {:>3} selections         {:>10.1} ms each (longest {:.1} ms); \
                     {} chosen differently from the reference",
                    d.count, d.mean_ms, d.max_ms, d.agreement.chosen_differently
                );
                for (phase, t) in [(1, &d.all_modes_phase1), (2, &d.all_modes_phase2)] {
                    outln!(
                        "  the same {:>3} of phase {phase} over all {:>4} modes {:>8.1} ms each \
                         (longest {:.1} ms)",
                        t.count,
                        t.modes,
                        t.mean_ms,
                        t.max_ms
                    );
                }
            }
            let each: Vec<String> = r
                .door_run_realtime_factors
                .iter()
                .map(|f| format!("{f:.1}"))
                .collect();
            outln!(
                "  whole run of {}  {run:>10.1}× real time ({outcome}; median of {})",
                args.door_mission.display(),
                each.join(", ")
            );
        }
    }
    Ok(())
}

fn preview(args: &PreviewArgs) -> Result<(), Failure> {
    checked(&args.mission)?;
    let p = serpens::preview::preview(&args.mission, args.world.as_deref()).map_err(bad_input)?;
    if args.json {
        let text = serde_json::to_string(&p).map_err(|e| Failure {
            code: 1,
            message: e.to_string(),
        })?;
        outln!("{text}");
    } else {
        out!("{}", p.render());
    }
    if let Some(path) = &args.svg {
        std::fs::write(path, p.svg()).map_err(|e| Failure {
            code: 1,
            message: format!("{}: cannot write: {e}", path.display()),
        })?;
        if !args.json {
            outln!("svg: {}", path.display());
        }
    }
    Ok(())
}

fn new_mission(args: &NewArgs) -> Result<(), Failure> {
    let file =
        serpens::new::write_mission(&args.template, &args.name, &args.dir).map_err(bad_input)?;
    outln!("wrote {}", file.display());
    outln!(
        "next: serpens check {0} · serpens preview {0} · serpens run {0}",
        file.display()
    );
    Ok(())
}

fn check(args: &CheckArgs) -> Result<(), Failure> {
    if args.format == CheckFormat::Json {
        let mut diags = serpens::mission::check_mission(&args.mission);
        if !serpens::mission::check::has_errors(&diags) && args.mission.is_file() {
            diags.extend(start_diagnostics(&args.mission, args.world.as_deref()));
        }
        let json = serpens::mission::check::diagnostics_json(&args.mission, &diags);
        outln!("{json}");
        if serpens::mission::check::has_errors(&diags) {
            return Err(Failure {
                code: 2,
                message: format!("{}: the mission has errors", args.mission.display()),
            });
        }
        return Ok(());
    }
    checked(&args.mission)?;
    start_checked(&args.mission, args.world.as_deref())?;
    outln!("{}: ok", args.mission.display());
    Ok(())
}

/// Prints every diagnostic of the mission at `path` (`file:line:col: message`, on stderr);
/// exit code 2 if any is an error. `serpens check`, `preview` and `run` share it.
fn checked(path: &std::path::Path) -> Result<(), Failure> {
    let diags = serpens::mission::check_mission(path);
    for d in &diags {
        eprintln!("{d}");
    }
    if serpens::mission::check::has_errors(&diags) {
        return Err(Failure {
            code: 2,
            message: format!("{}: the mission has errors", path.display()),
        });
    }
    Ok(())
}

/// The start of the mission at `path`, with its robot in its world (`world` replaces the
/// mission's): exit code 2 if the robot has no start posture, a warning (on stderr) for each
/// problem of the posture, e.g. it tips under the first phase's modes. `serpens check` and
/// `serpens run` share it.
fn start_checked(path: &std::path::Path, world: Option<&std::path::Path>) -> Result<(), Failure> {
    if path.is_file() {
        let found = serpens::preview::start_check(path, world).map_err(|e| Failure {
            code: 2,
            message: format!("{}: the start: {e}", path.display()),
        })?;
        for w in found.start {
            eprintln!("{}: warning: {w}", path.display());
        }
        for d in found.targets {
            eprintln!("{d}");
        }
    }
    Ok(())
}

/// [`start_checked`]'s findings as diagnostics for `check --format json`: the start's own at the
/// mission file without a position (line 0), the targets' at their positions; a start the robot
/// cannot take is an error.
fn start_diagnostics(
    path: &std::path::Path,
    world: Option<&std::path::Path>,
) -> Vec<serpens::mission::Diagnostic> {
    use serpens::mission::Diagnostic;
    match serpens::preview::start_check(path, world) {
        Ok(found) => found
            .start
            .into_iter()
            .map(|w| Diagnostic::warning(path, 0, 0, w))
            .chain(found.targets)
            .collect(),
        Err(e) => vec![Diagnostic::error(path, 0, 0, format!("the start: {e}"))],
    }
}

fn print_summary(s: &serpens::telemetry::Summary, quiet: bool) {
    outln!("outcome: {} ({})", s.outcome, s.reason);
    for why in &s.diagnosis {
        outln!("  why: {why}");
    }
    if quiet {
        return;
    }
    outln!("duration: {:.1} s", s.duration_s);
    // Phase names as wide as the longest, so the times line up whatever the names.
    let width = s
        .phases
        .iter()
        .map(|p| p.name.chars().count())
        .max()
        .unwrap_or(0)
        .max(16);
    for p in &s.phases {
        outln!(
            "  phase {:<width$} {:>7.1} s … {:>7.1} s  {}",
            p.name,
            p.start_s,
            p.end_s,
            p.exit
        );
    }
    outln!(
        "mode switches: {}   input-limit trips: {}",
        s.mode_switches,
        s.limit_trips
    );
    if s.v_evaluated {
        outln!("min V2: {:.4e}   min V3: {:.4e}", s.min_v2, s.min_v3);
    } else {
        outln!("min V2, V3: not evaluated (no head_pose or two_point phase ran)");
    }
    outln!(
        "largest joint angle: {:.1} % of its limit",
        100.0 * s.max_joint_ratio
    );
    outln!("collisions: {}", s.collisions);
    if let Some(c) = s.min_wall_clearance_m {
        outln!("closest approach to a wall: {:.1} mm", c * 1e3);
    }
    if let Some(d) = s.door_max_angle_rad {
        outln!("largest door angle: {:.1}°", d.to_degrees());
    }
    if let Some(e) = s.max_estimate_error_m {
        outln!("largest head estimate error: {e:.3} m");
    }
    if let Some(p) = s.sim_passed {
        outln!(
            "simulator: robot through the door and the door closed: {}",
            if p { "yes" } else { "no" }
        );
    }
}

fn run(args: &RunArgs) -> Result<(), Failure> {
    use serpens::backend::physics::PhysicsParams;
    use serpens::mission::launch::{
        run_in_physics, run_in_sim, run_on_dynamixel, LaunchError, RunOptions, SimRun,
    };
    use serpens::mission::runtime::Progress;
    // Checked first, as `serpens check` does: a mission with errors does not start.
    checked(&args.mission)?;
    start_checked(&args.mission, args.world.as_deref())?;
    let console = Console::default();
    // Opened next: a live device that is not there fails before anything moves. It holds the
    // terminal (raw mode) until dropped, after the run.
    let live = match &args.operator {
        Some(OperatorArg::Live(kind)) => Some(
            LiveOperator::open(*kind, &console)
                .map_err(|e| bad_input(format!("--operator {kind}: {e}")))?,
        ),
        _ => None,
    };
    if let Some(l) = &live {
        for line in l.describe() {
            console.line(&line);
        }
    }
    let opts = RunOptions {
        world: args.world.clone(),
        out_dir: Some(args.out.clone()),
        operator: match &args.operator {
            Some(OperatorArg::File(p)) => Some(p.clone()),
            _ => None,
        },
        live_operator: live.as_ref().map(LiveOperator::source),
        time_limit_s: Some(args.time_limit_s),
        estimate_source: args.estimate,
        observers: run_observers(args, live.is_some())?,
        telemetry_only: false,
    };
    let realtime = args.realtime || live.is_some() || args.live.is_some();
    let quiet = args.noise.quiet;
    let mut progress = |p: &Progress| match p {
        Progress::PhaseEntered { name, t_s } => {
            console.set_phase(name);
            if !quiet {
                console.line(&format!("[{t_s:>7.1} s] phase {name}"));
            }
        }
        Progress::Event { t_s, message } if !quiet => {
            console.line(&format!("[{t_s:>7.1} s] {message}"))
        }
        Progress::Event { .. } => {}
    };
    let launched = match (args.backend, &args.port) {
        (BackendChoice::Sim, _) => {
            let opts = SimRun {
                run: opts,
                realtime,
                sim: None,
            };
            run_in_sim(&args.mission, &opts, &mut progress)
        }
        (BackendChoice::Physics, _) => {
            let d = PhysicsParams::default();
            let params = PhysicsParams {
                step_s: args.physics_step_s.unwrap_or(d.step_s),
                solver_iterations: args.physics_iterations.unwrap_or(d.solver_iterations),
                pgs_iterations: args.physics_pgs_iterations.unwrap_or(d.pgs_iterations),
                wheel_axles: args.physics_wheel_axles.unwrap_or(d.wheel_axles),
                realtime,
                ..d
            };
            params.validate().map_err(|e| {
                bad_input(format!(
                    "--physics-step-s / --physics-iterations / --physics-pgs-iterations: {e}"
                ))
            })?;
            run_in_physics(&args.mission, &opts, params, &mut progress)
        }
        (BackendChoice::Dynamixel, Some(port)) => {
            run_on_dynamixel(&args.mission, port, args.baud, &opts, &mut progress)
        }
        (BackendChoice::Dynamixel, None) => {
            return Err(bad_input("--backend dynamixel needs --port"))
        }
    };
    console.finish();
    drop(live);
    let (_, summary) = launched.map_err(|e| match e {
        LaunchError::Runtime(r) => Failure {
            code: 1,
            message: r.to_string(),
        },
        other => bad_input(other),
    })?;
    print_summary(&summary, quiet);
    if !quiet {
        outln!("telemetry: {}", args.out.join("telemetry.jsonl").display());
        outln!("report: {}", args.out.join("report.html").display());
    }
    if let Some(path) = &args.summary_json {
        let text = serde_json::to_string_pretty(&summary).map_err(|e| Failure {
            code: 1,
            message: e.to_string(),
        })?;
        std::fs::write(path, text).map_err(|e| bad_input(format!("{}: {e}", path.display())))?;
    }
    if summary.outcome == "passed" {
        Ok(())
    } else {
        Err(Failure {
            code: 1,
            message: format!("mission {}: {}", summary.outcome, summary.reason),
        })
    }
}

/// What `serpens run` shows each tick: the live view (`--live`) and the progress bar (on a
/// terminal stdout, not with a live operator, whose status line owns the terminal).
fn run_observers(
    args: &RunArgs,
    live_operator: bool,
) -> Result<serpens::telemetry::TickObservers, Failure> {
    use std::sync::{Arc, Mutex};
    let mut observers = serpens::telemetry::TickObservers::default();
    if let Some(addr) = &args.live {
        let server = serpens::telemetry::live::LivePublisher::bind(addr).map_err(bad_input)?;
        outln!("live view: ws://{}", server.addr());
        observers.push(Arc::new(Mutex::new(server)));
    }
    if !live_operator {
        let bar = serpens::telemetry::progress::RunProgress::new(args.time_limit_s);
        observers.push(Arc::new(Mutex::new(bar)));
    }
    Ok(observers)
}

fn test(args: &TestArgs) -> Result<(), Failure> {
    use serpens::mission::testing::{run_paths_with, Verbosity};
    let verbosity = match (args.noise.quiet, args.noise.verbose) {
        (true, _) => Verbosity::Quiet,
        (false, 0) => Verbosity::Normal,
        (false, _) => Verbosity::Verbose,
    };
    let report = run_paths_with(&args.paths, verbosity).map_err(bad_input)?;
    for line in &report.lines {
        outln!("{line}");
    }
    if report.skipped > 0 && verbosity != Verbosity::Quiet {
        outln!(
            "{} passed, {} failed ({} file(s) that are not missions skipped)",
            report.passed,
            report.failed,
            report.skipped
        );
    } else {
        outln!("{} passed, {} failed", report.passed, report.failed);
    }
    if report.failed > 0 {
        return Err(Failure {
            code: 1,
            message: format!("{} mission(s) failed", report.failed),
        });
    }
    Ok(())
}

/// `--png-scale`: a number in the range `raster::check_scale` accepts.
fn png_scale(text: &str) -> Result<f64, String> {
    let v: f64 = text.parse().map_err(|e| format!("{text}: {e}"))?;
    serpens::telemetry::raster::check_scale(v).map_err(|e| e.to_string())
}

fn report(args: &ReportArgs) -> Result<(), Failure> {
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.telemetry.with_file_name("report.html"));
    serpens::telemetry::report::write_report(&args.telemetry, &out).map_err(bad_input)?;
    outln!("report: {}", out.display());
    if let Some(dir) = &args.figures {
        let figures =
            serpens::telemetry::report::write_figures(&args.telemetry, dir, args.png_scale)
                .map_err(bad_input)?;
        outln!("svg: {}", figures.svg.display());
        outln!("png: {}", figures.png.display());
    }
    Ok(())
}

fn export(args: &ExportArgs) -> Result<(), Failure> {
    if let Some(path) = &args.mcap {
        let stats =
            serpens::telemetry::mcap::export_mcap(&args.telemetry, path).map_err(bad_input)?;
        let total: u64 = stats.messages.values().sum();
        outln!("mcap: {} ({total} messages)", path.display());
    }
    if let Some(path) = &args.svg_summary {
        serpens::telemetry::report::write_summary_svg(&args.telemetry, path).map_err(bad_input)?;
        outln!("svg: {}", path.display());
    }
    Ok(())
}

fn load_sweep(
    d: &SweepDraw,
) -> Result<(serpens::sweep::Sweep, serpens::sweep::spec::Trees), Failure> {
    let path = d
        .sweep
        .canonicalize()
        .map_err(|e| bad_input(format!("{}: {e}", d.sweep.display())))?;
    let (mut s, trees) = serpens::sweep::Sweep::load(&path).map_err(bad_input)?;
    if let Some(n) = d.samples {
        if n == 0 {
            return Err(bad_input("--samples must be at least 1"));
        }
        s.samples = n;
    }
    if let Some(seed) = d.seed {
        s.seed = seed;
    }
    Ok((s, trees))
}

fn print_collected(dir: &std::path::Path, c: &serpens::sweep::store::Collected) {
    let (passed, failed, invalid) = c.counts();
    outln!(
        "{} cases: {passed} passed, {failed} failed, {invalid} invalid",
        c.records.len()
    );
    outln!("{}", serpens::sweep::report::text_summary(&c.records));
    if !c.missing.is_empty() {
        let list: Vec<String> = c.missing.iter().map(u64::to_string).collect();
        outln!("did not run: {}", list.join(" "));
    }
    outln!("cases: {}", dir.join("cases.jsonl").display());
    outln!("results: {}", dir.join("results.csv").display());
}

fn sweep(cmd: &SweepCommand) -> Result<(), Failure> {
    use serpens::sweep::{local, report, slurm, store};
    let failure = |e: serpens::sweep::SweepError| Failure {
        code: 1,
        message: e.to_string(),
    };
    match cmd {
        SweepCommand::Run(a) => {
            let (s, trees) = load_sweep(&a.draw)?;
            let jobs = a
                .jobs
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            if jobs == 0 {
                return Err(bad_input("--jobs must be at least 1"));
            }
            let opts = local::RunOptions {
                jobs,
                keep_passed: a.draw.keep_passed,
                progress: true,
            };
            let c = local::run(&s, &trees, &a.draw.out, &opts).map_err(failure)?;
            print_collected(&a.draw.out, &c);
        }
        SweepCommand::Report(a) => {
            let out = report::write_report(&a.dir).map_err(bad_input)?;
            outln!("report: {}", out.display());
        }
        SweepCommand::Plan(a) => {
            let (s, _) = load_sweep(&a.draw)?;
            let opts = slurm::SlurmOptions {
                array_max: a.array_max,
                partition: a.partition.clone(),
                time: a.time.clone(),
                missing: a.missing,
                serpens: None,
                keep_passed: a.draw.keep_passed,
            };
            let p = slurm::plan(&s, &a.draw.out, &opts).map_err(bad_input)?;
            outln!("{} case(s) planned", p.indices.len());
            outln!("array: {}", p.array_script.display());
            outln!("collect: {}", p.collect_script.display());
            if a.submit {
                let (array, collect) = slurm::submit(&p).map_err(failure)?;
                outln!("submitted: array job {array}, collect job {collect}");
            } else {
                outln!(
                    "submit: id=$(sbatch --parsable {}) && sbatch --dependency=afterany:$id {}",
                    p.array_script.display(),
                    p.collect_script.display()
                );
            }
        }
        SweepCommand::Case(a) => {
            let r = slurm::case(&a.dir, a.index).map_err(bad_input)?;
            outln!("case {}: {} {}", r.index, r.status.as_str(), r.reason);
        }
        SweepCommand::Collect(a) => {
            let c = store::collect(&a.dir).map_err(bad_input)?;
            print_collected(&a.dir, &c);
            if !c.missing.is_empty() {
                return Err(Failure {
                    code: 1,
                    message: format!(
                        "{} case(s) did not run: `serpens sweep plan … --missing` plans them again",
                        c.missing.len()
                    ),
                });
            }
        }
    }
    Ok(())
}

/// Maps the servo tools' result: their own exit code, or 1 on a bus or servo error.
fn servo_exit<E: std::fmt::Display>(r: Result<i32, E>) -> Result<(), Failure> {
    match r {
        Ok(0) => Ok(()),
        Ok(code) => Err(Failure {
            code: u8::try_from(code).unwrap_or(1),
            message: "servo command failed".into(),
        }),
        Err(e) => Err(Failure {
            code: 1,
            message: e.to_string(),
        }),
    }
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
    let verbose = match &cli.command {
        Command::Run(a) => a.noise.verbose,
        Command::Test(a) => a.noise.verbose,
        _ => 0,
    };
    let filter = match (std::env::var_os("RUST_LOG"), verbose) {
        (None, 1) => tracing_subscriber::EnvFilter::new("info"),
        (None, v) if v >= 2 => tracing_subscriber::EnvFilter::new("debug"),
        _ => tracing_subscriber::EnvFilter::from_default_env(),
    };
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .init();
    let result = match &cli.command {
        Command::Model(a) => model(a),
        Command::Bench(a) => bench(a),
        Command::Check(a) => check(a),
        Command::Preview(a) => preview(a),
        Command::New(a) => new_mission(a),
        Command::Run(a) => run(a),
        Command::Test(a) => test(a),
        Command::Report(a) => report(a),
        Command::Export(a) => export(a),
        Command::Servo(cmd) => servo_exit(run_servo(cmd, &mut std::io::stdout().lock())),
        Command::Emulate(args) => servo_exit(run_emulate(args).map(|()| 0)),
        Command::Sweep(cmd) => sweep(cmd),
        Command::Schema(a) => {
            out!("{}", serpens::schema::schema_text(a.kind));
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn operator_of(args: &[&str]) -> Option<OperatorArg> {
        let cli = Cli::try_parse_from(args).expect("parses");
        match cli.command {
            Command::Run(r) => r.operator,
            _ => panic!("not `run`"),
        }
    }

    #[test]
    fn operator_takes_a_file_or_a_live_device() {
        let run = ["serpens", "run", "m.yaml", "--operator"];
        let with = |v: &str| operator_of(&[&run[..], &[v]].concat());
        assert_eq!(
            with("keyboard"),
            Some(OperatorArg::Live(LiveKind::Keyboard))
        );
        assert_eq!(with("gamepad"), Some(OperatorArg::Live(LiveKind::Gamepad)));
        assert_eq!(
            with("./keyboard"),
            Some(OperatorArg::File(PathBuf::from("./keyboard")))
        );
        assert_eq!(
            with("missions/operator/door_pass_teleop.yaml"),
            Some(OperatorArg::File(PathBuf::from(
                "missions/operator/door_pass_teleop.yaml"
            )))
        );
        assert_eq!(operator_of(&["serpens", "run", "m.yaml"]), None);
        assert!(Cli::try_parse_from([&run[..], &[""]].concat()).is_err());
    }
}
