//! The shipped sweeps load, and their cases are the documented perturbations: each case's
//! world and placement, as validated for the run, against the files as written.

use std::path::Path;

use serpens::backend::sim::World;
use serpens::sweep::case::load_case;
use serpens::sweep::Sweep;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn door_sweep_changes_one_thing_at_a_time() {
    let (sweep, trees) =
        Sweep::load(&root().join("missions/sweeps/door_sweep.yaml")).expect("loads");
    assert_eq!(
        sweep.samples, 34,
        "the table of docs/door_pass.md has 34 runs"
    );
    let paper = World::load(&root().join("missions/worlds/paper_door.yaml")).expect("world");
    let pd = paper.door.clone().expect("door");
    let mut changes = Vec::new();
    for i in 0..sweep.samples {
        let (_, _, w) = load_case(&sweep, &trees, i).unwrap_or_else(|e| panic!("case {i}: {e}"));
        let (d, p) = (w.door.expect("door"), w.placement_error);
        let mut changed = Vec::new();
        if d.width_m != pd.width_m {
            changed.push("width");
        }
        if d.knob_distance_m != pd.knob_distance_m {
            changed.push("knob_distance");
        }
        if d.knob_height_m != pd.knob_height_m {
            changed.push("knob_height");
        }
        if d.closing_force_n != pd.closing_force_n {
            assert!(
                (d.stiffness_n_m_per_rad / pd.stiffness_n_m_per_rad
                    - d.closing_force_n / pd.closing_force_n)
                    .abs()
                    < 1e-12
            );
            changed.push("spring");
        }
        if p.dy_m != 0.0 {
            changed.push("placed_along");
        }
        if p.dx_m != 0.0 {
            changed.push("placed_toward_wall");
        }
        if p.yaw_rad != 0.0 {
            changed.push("placed_turn");
        }
        changes.push(changed.join("+"));
    }
    let count = |c: &str| changes.iter().filter(|x| x.as_str() == c).count();
    assert_eq!(count("width"), 2);
    assert_eq!(count("width+knob_distance"), 1);
    assert_eq!(count("knob_height"), 8);
    assert_eq!(count("spring"), 3);
    assert_eq!(count("placed_along"), 7);
    assert_eq!(count("placed_toward_wall"), 5);
    assert_eq!(count("placed_turn"), 8);
}

#[test]
fn door_family_draws_doors_of_the_family() {
    let (sweep, trees) =
        Sweep::load(&root().join("missions/sweeps/door_family.yaml")).expect("loads");
    let paper = World::load(&root().join("missions/worlds/paper_door.yaml")).expect("world");
    let pd = paper.door.clone().expect("door");
    let (mut mirrored, mut placed) = (0, 0);
    for i in 0..40 {
        let (_, _, w) = load_case(&sweep, &trees, i).unwrap_or_else(|e| panic!("case {i}: {e}"));
        let d = w.door.expect("door");
        assert!((0.40..=0.65).contains(&d.width_m));
        assert!((0.01..=0.03).contains(&d.thickness_m));
        let from_edge = d.width_m - d.knob_distance_m;
        assert!(
            (0.03 - 1e-12..=0.08 + 1e-12).contains(&from_edge),
            "{from_edge}"
        );
        assert!((0.20..=0.30).contains(&d.knob_height_m));
        assert!((0.03..=0.05).contains(&d.knob_standoff_m));
        assert!((1.0..=4.0).contains(&d.closing_force_n));
        let k = d.stiffness_n_m_per_rad / pd.stiffness_n_m_per_rad;
        let c = d.damping_n_m_s_per_rad / pd.damping_n_m_s_per_rad;
        assert!((0.5..=2.0).contains(&k) && (0.5..=2.0).contains(&c));
        assert!((d.inertia_kg_m2 - 1.5 * d.width_m * d.width_m / 3.0).abs() < 1e-12);
        // Either hand: the leaf runs along ±y from the hinge, and each wall ends 3 cm from the
        // closed leaf (beyond the free edge, and behind the hinge).
        let along = d.frame.along.y;
        assert!((along.abs() - 1.0).abs() < 1e-12 && d.frame.along.x == 0.0);
        mirrored += (along < 0.0) as usize;
        let hinge_y = d.frame.hinge.y;
        let edge_y = hinge_y + along * d.width_m;
        let wall_end = |name: &str, toward: f64| {
            let wall = w.walls.iter().find(|x| x.name == name).expect("wall");
            let (a, b) = (wall.capsule.a.y, wall.capsule.b.y);
            // The end nearer the doorway.
            if (a - toward).abs() < (b - toward).abs() {
                a
            } else {
                b
            }
        };
        let latch = wall_end("wall_latch_side", edge_y);
        let hinge = wall_end("wall_hinge_side", hinge_y);
        assert!((latch - (edge_y + along * 0.03)).abs() < 1e-12, "case {i}");
        assert!((hinge - (hinge_y - along * 0.03)).abs() < 1e-12, "case {i}");
        // The robot placed by hand within ±3 cm and ±3°.
        let p = w.placement_error;
        assert!(p.dx_m.abs() <= 0.03 && p.dy_m.abs() <= 0.03, "case {i}");
        assert!(p.yaw_rad.abs() <= 3f64.to_radians(), "case {i}");
        placed += (p.dx_m != 0.0 && p.dy_m != 0.0 && p.yaw_rad != 0.0) as usize;
    }
    assert!((10..=30).contains(&mirrored), "{mirrored} of 40 mirrored");
    assert_eq!(placed, 40);
}

#[test]
fn the_overhead_sweep_loads() {
    let (sweep, trees) = Sweep::load(&root().join("tests/sweeps/trivial.yaml")).expect("loads");
    assert_eq!(sweep.samples, 200);
    let (m, _, _) = load_case(&sweep, &trees, 7).expect("case 7");
    assert!((0.5..=1.5).contains(&m.params.k_v), "{}", m.params.k_v);
}

#[test]
fn the_physics_force_sweeps_are_the_documented_grid() {
    use serpens::sweep::spec::BackendKind;
    // docs/physics.md: force × mass × torque at 2.5 ms (on multibody axles, and on impulse
    // axles with 40 g hubs), the paper robot at 3 and 4 N, and the first grid with the step
    // halved. (file, step, cases, closing forces)
    let grids: [(&str, f64, u64, &[f64]); 4] = [
        (
            "missions/sweeps/physics_door_force.yaml",
            0.0025,
            24,
            &[2.0, 5.0, 10.0, 20.0],
        ),
        (
            "missions/sweeps/physics_door_force_axles.yaml",
            0.0025,
            24,
            &[2.0, 5.0, 10.0, 20.0],
        ),
        (
            "missions/sweeps/physics_door_force_between.yaml",
            0.0025,
            2,
            &[3.0, 4.0],
        ),
        (
            "missions/sweeps/physics_door_force_fine_step.yaml",
            0.00125,
            24,
            &[2.0, 5.0, 10.0, 20.0],
        ),
    ];
    for (file, step_s, samples, expected) in grids {
        let (sweep, trees) = Sweep::load(&root().join(file)).expect("loads");
        assert_eq!(sweep.backend, BackendKind::Physics, "{file}");
        assert_eq!(sweep.solver.map(|s| s.step_s), Some(step_s), "{file}");
        assert_eq!(sweep.samples, samples, "{file}");
        let mut cases = Vec::new();
        for i in 0..sweep.samples {
            let (_, robot, world) =
                load_case(&sweep, &trees, i).unwrap_or_else(|e| panic!("{file} case {i}: {e}"));
            let p = robot.physics;
            assert_eq!(
                p.servo_stiffness_n_m_per_rad,
                Some(200.0),
                "{file} case {i}"
            );
            let force = world.door.expect("door").closing_force_n;
            cases.push((p.link_mass_kg, p.servo_stall_torque_n_m, force));
        }
        cases.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
        cases.dedup();
        assert_eq!(cases.len() as u64, samples, "{file}: every case differs");
        let forces: std::collections::BTreeSet<u64> = cases.iter().map(|c| c.2.to_bits()).collect();
        assert_eq!(
            forces,
            expected.iter().map(|f| f.to_bits()).collect(),
            "{file}"
        );
    }
}

#[test]
fn the_solver_variants_of_the_force_sweep_are_its_grid_case_for_case() {
    use serpens::sweep::spec::Solver;
    // docs/physics.md compares these sweeps with the force sweep case by case: each changes one
    // solver setting (the step or the substeps halved, the Gauss–Seidel iterations raised to
    // four, the step quartered for the paper robot at 5 N) and nothing else. (file, solver, the
    // force sweep's cases it runs, in order)
    let load = |file: &str| Sweep::load(&root().join(file)).expect(file);
    let (coarse, coarse_trees) = load("missions/sweeps/physics_door_force.yaml");
    let base = coarse.solver.expect("the force sweep's solver");
    let all: Vec<u64> = (0..coarse.samples).collect();
    let variants: [(&str, Solver, &[u64]); 4] = [
        (
            "missions/sweeps/physics_door_force_fine_step.yaml",
            Solver {
                step_s: base.step_s / 2.0,
                ..base
            },
            &all,
        ),
        (
            "missions/sweeps/physics_door_force_half_iterations.yaml",
            Solver {
                solver_iterations: base.solver_iterations / 2,
                ..base
            },
            &all,
        ),
        (
            "missions/sweeps/physics_door_force_more_pgs.yaml",
            Solver {
                pgs_iterations: 4,
                ..base
            },
            &all,
        ),
        (
            "missions/sweeps/physics_door_force_finest_step.yaml",
            Solver {
                step_s: base.step_s / 4.0,
                ..base
            },
            // Case 1: the paper robot's mass and torque at 5 N.
            &[1],
        ),
    ];
    assert_eq!(base.pgs_iterations, 1);
    for (file, solver, cases) in variants {
        let (sweep, trees) = load(file);
        assert_eq!(sweep.solver, Some(solver), "{file}");
        assert_eq!(sweep.samples, cases.len() as u64, "{file}");
        assert_eq!(sweep.time_limit_s, coarse.time_limit_s, "{file}");
        for (j, &i) in cases.iter().enumerate() {
            let (m0, r0, w0) = load_case(&coarse, &coarse_trees, i).expect("force sweep case");
            let (m1, r1, w1) =
                load_case(&sweep, &trees, j as u64).unwrap_or_else(|e| panic!("{file}: {e}"));
            assert_eq!(
                format!("{r0:?}"),
                format!("{r1:?}"),
                "{file} case {i}: robot"
            );
            assert_eq!(w0, w1, "{file} case {i}: world");
            assert_eq!(
                format!("{m0:?}"),
                format!("{m1:?}"),
                "{file} case {i}: mission"
            );
        }
    }
}

#[test]
fn the_physics_door_variants_change_one_thing_each_from_the_physics_mission() {
    use serpens::control::EstimateSource;
    use serpens::sweep::spec::BackendKind;
    // docs/physics.md: missions/door_pass_physics.yaml as it is (case 0), then one change per
    // case, at the default step.
    let file = "missions/sweeps/physics_door_variants.yaml";
    let (sweep, trees) = Sweep::load(&root().join(file)).expect("loads");
    assert_eq!(sweep.backend, BackendKind::Physics);
    assert_eq!(
        sweep.solver.map(|s| s.step_s),
        Some(0.005),
        "the default step"
    );
    assert_eq!(sweep.samples, 9);
    let mission = serpens::mission::Mission::load(&root().join("missions/door_pass_physics.yaml"))
        .expect("loads");
    let robot = mission.load_robot().expect("robot");
    let facts = |i: u64| {
        let (m, r, _) = load_case(&sweep, &trees, i).unwrap_or_else(|e| panic!("case {i}: {e}"));
        let enter = m.phase_index("enter").expect("enter");
        (
            m.estimate,
            m.phases[0].clone(),
            m.phases[enter].clone(),
            r.physics.servo_stiffness_n_m_per_rad,
            r.lift_height_m,
            r.physics.wheel_friction,
        )
    };
    let nominal = facts(0);
    assert_eq!(nominal.0, Some(EstimateSource::Measured));
    assert_eq!(nominal.1, mission.phases[0], "case 0: the mission's reach");
    assert_eq!(nominal.3, robot.physics.servo_stiffness_n_m_per_rad);
    assert_eq!(nominal.3, Some(200.0));
    assert_eq!(
        (nominal.4, nominal.5),
        (robot.lift_height_m, robot.physics.wheel_friction)
    );
    for i in 1..sweep.samples {
        let f = facts(i);
        let changed = [
            f.0 != nominal.0,
            f.1 != nominal.1,
            f.2 != nominal.2,
            f.3 != nominal.3,
            f.4 != nominal.4,
            f.5 != nominal.5,
        ];
        assert_eq!(
            changed.iter().filter(|c| **c).count(),
            1,
            "case {i} changes one thing: {changed:?}"
        );
    }
    assert_eq!(facts(1).0, Some(EstimateSource::Commanded));
}

#[test]
fn the_weak_door_sweep_runs_the_physics_mission_on_doors_below_2_n() {
    use serpens::control::EstimateSource;
    let (sweep, trees) =
        Sweep::load(&root().join("missions/sweeps/physics_door_weak.yaml")).expect("loads");
    assert_eq!(
        sweep.solver.map(|s| s.step_s),
        Some(0.005),
        "the default step"
    );
    let mut forces = Vec::new();
    for i in 0..sweep.samples {
        let (m, r, w) = load_case(&sweep, &trees, i).unwrap_or_else(|e| panic!("case {i}: {e}"));
        assert_eq!(m.estimate, Some(EstimateSource::Measured), "case {i}");
        assert_eq!(
            r.physics.servo_stiffness_n_m_per_rad,
            Some(200.0),
            "case {i}"
        );
        forces.push(w.door.expect("door").closing_force_n);
    }
    assert_eq!(forces, [0.5, 1.0]);
}

#[test]
fn the_impulse_axle_force_sweep_scales_the_heavier_hubs_with_the_mass() {
    use serpens::backend::physics::WheelAxles;
    let (sweep, trees) =
        Sweep::load(&root().join("missions/sweeps/physics_door_force_axles.yaml")).expect("loads");
    let solver = sweep.solver.expect("a physics sweep");
    assert_eq!(
        (solver.wheel_axles, solver.pgs_iterations),
        (WheelAxles::Impulse, 4)
    );
    let mut masses = std::collections::BTreeSet::new();
    for i in 0..sweep.samples {
        let (_, r, _) = load_case(&sweep, &trees, i).expect("case");
        let p = r.physics;
        // The hub is 0.04 / 0.17 of a link at every mass factor.
        assert!((p.wheel_mass_kg / p.link_mass_kg - 0.04 / 0.17).abs() < 1e-12);
        masses.insert((p.total_mass_kg(r.n) * 1e6).round() as u64);
    }
    assert_eq!(
        masses.into_iter().collect::<Vec<_>>(),
        [3_150_000, 6_300_000, 12_600_000],
        "×0.5, ×1, ×2 of 6.3 kg"
    );
}

#[test]
fn the_axles_sweep_runs_the_physics_mission_with_impulse_axles_and_heavier_hubs() {
    use serpens::backend::physics::WheelAxles;
    use serpens::control::EstimateSource;
    let (sweep, trees) =
        Sweep::load(&root().join("missions/sweeps/physics_door_axles.yaml")).expect("loads");
    let solver = sweep.solver.expect("a physics sweep");
    assert_eq!(solver.wheel_axles, WheelAxles::Impulse);
    assert_eq!(solver.pgs_iterations, 4);
    assert_eq!(solver.step_s, 0.005, "the default step");
    assert_eq!(sweep.samples, 1);
    let (m, r, w) = load_case(&sweep, &trees, 0).expect("case 0");
    assert_eq!(m.estimate, Some(EstimateSource::Measured));
    assert_eq!(r.physics.servo_stiffness_n_m_per_rad, Some(200.0));
    assert_eq!(
        (r.physics.link_mass_kg, r.physics.wheel_mass_kg),
        (0.17, 0.04)
    );
    assert!(
        (r.physics.total_mass_kg(r.n) - 6.3).abs() < 1e-9,
        "the same robot mass"
    );
    assert_eq!(w.door.expect("door").closing_force_n, 2.0);
}
