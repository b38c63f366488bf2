//! The paper's open question on the physics backend: which door springs the robot opens and
//! passes, against its mass and servo torque. Runs `missions/door_pass.yaml` unchanged on a
//! grid of closing force × robot mass × stall torque and prints one table row per cell: the
//! outcome, why, the largest door angle, and whether the truth says the robot passed.
//!
//! `cargo run --release --example physics_door_sweep [FORCES_N] [MASS_SCALES] [TORQUE_SCALES]`
//! with comma-separated lists; default `2,6,10,20` × `0.5,1,2` × `0.5,1`. Each cell is a
//! full mission run (up to 120 s of simulated time); results in `docs/physics.md`.

use std::path::{Path, PathBuf};

use serpens::backend::physics::{PhysicsParams, XM540_W270_STALL_TORQUE_N_M};
use serpens::mission::launch::{run_in_physics, SimRun};
use serpens::robot::{DEFAULT_LINK_MASS_KG, DEFAULT_WHEEL_MASS_KG};

fn list(arg: Option<String>, default: &[f64]) -> Result<Vec<f64>, String> {
    match arg {
        None => Ok(default.to_vec()),
        Some(s) => s
            .split(',')
            .map(|v| {
                v.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite() && *x > 0.0)
                    .ok_or_else(|| format!("`{v}` is not a positive number"))
            })
            .collect(),
    }
}

/// A copy of the door mission in `dir` with its robot's masses scaled and the door's closing
/// force replaced; returns the mission path.
fn cell_files(root: &Path, dir: &Path, force_n: f64, mass_scale: f64) -> std::io::Result<PathBuf> {
    std::fs::create_dir_all(dir.join("robots"))?;
    std::fs::create_dir_all(dir.join("worlds"))?;
    let robot = std::fs::read_to_string(root.join("missions/robots/paper_snake15.yaml"))?;
    let robot = format!(
        "{robot}physics:\n  link_mass_kg: {}\n  wheel_mass_kg: {}\n",
        DEFAULT_LINK_MASS_KG * mass_scale,
        DEFAULT_WHEEL_MASS_KG * mass_scale
    );
    std::fs::write(dir.join("robots/paper_snake15.yaml"), robot)?;
    let world = std::fs::read_to_string(root.join("missions/worlds/paper_door.yaml"))?;
    let world = world.replace(
        "closing_force_n: 2.0",
        &format!("closing_force_n: {force_n}"),
    );
    std::fs::write(dir.join("worlds/paper_door.yaml"), world)?;
    let mission = dir.join("door_pass.yaml");
    std::fs::copy(root.join("missions/door_pass.yaml"), &mission)?;
    Ok(mission)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let forces = list(args.next(), &[2.0, 6.0, 10.0, 20.0])?;
    let masses = list(args.next(), &[0.5, 1.0, 2.0])?;
    let torques = list(args.next(), &[0.5, 1.0])?;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let base = std::env::temp_dir().join(format!("serpens-physics-sweep-{}", std::process::id()));
    println!("| closing force | mass | stall torque | outcome | reason | door max | passed |");
    println!("|---|---|---|---|---|---|---|");
    for &f in &forces {
        for &m in &masses {
            for &t in &torques {
                let dir = base.join(format!("f{f}-m{m}-t{t}"));
                let mission = cell_files(root, &dir, f, m)?;
                let params = PhysicsParams {
                    stall_torque_n_m: XM540_W270_STALL_TORQUE_N_M * t,
                    ..PhysicsParams::default()
                };
                let opts = SimRun {
                    time_limit_s: Some(130.0),
                    ..Default::default()
                };
                let row = match run_in_physics(&mission, &opts, params, &mut |_| {}) {
                    Ok((_, s)) => format!(
                        "{} | {} | {:.1}° | {}",
                        s.outcome,
                        s.reason,
                        s.door_max_angle_rad.unwrap_or(0.0).to_degrees(),
                        s.sim_passed.map_or("-", |p| if p { "yes" } else { "no" })
                    ),
                    Err(e) => format!("error | {e} | - | -"),
                };
                println!(
                    "| {f} N | {:.2} kg | {:.1} N·m | {row} |",
                    6.3 * m,
                    XM540_W270_STALL_TORQUE_N_M * t
                );
            }
        }
    }
    std::fs::remove_dir_all(&base).ok();
    Ok(())
}
