//! Evaluate the kinematic model at a posture: place the paper robot by its base, build the
//! phase-1 matrices of a Table 3 mode, and print their ranks, V2 and V3.

use serpens::kinematics::rank::{gram_det_columns, gram_det_rows, numerical_rank};
use serpens::kinematics::{head_pose_for_base, Chain, Geometry, Mode, ModelPhase, ModelRows};
use serpens::robot::Robot;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let robot = Robot::load(std::path::Path::new("missions/robots/paper_snake15.yaml"))?;
    let g = Geometry::of(&robot);
    // ψ~: head-part joints, then the base yaw joints (a gentle wave).
    let mut psi_model = vec![0.2, -0.5, 0.1, -0.3, -0.2, 0.6];
    psi_model.extend((0..12).map(|j| 0.7 * (0.8 * j as f64).sin()));
    let mut psi = vec![0.0; g.joint_count()];
    g.expand_model(&psi_model, &mut psi);
    let head = head_pose_for_base(&g, 0.0, 0.0, 0.0, &psi);
    let chain = Chain::new(&g, &head, &psi);
    let mode: Mode = "LLGGGLGGLLGGLLG".parse()?;
    let (a, b) = ModelRows::of(&chain).matrices(&mode, ModelPhase::HeadPose);
    println!("head pose {head:.5?}");
    println!(
        "A {}x{} rank {}, B {}x{} rank {}",
        a.nrows(),
        a.ncols(),
        numerical_rank(&a)?,
        b.nrows(),
        b.ncols(),
        numerical_rank(&b)?
    );
    println!(
        "V2 = {:.4}, V3 = {:.4e}",
        gram_det_columns(&a)?,
        gram_det_rows(&b)?
    );
    Ok(())
}
