//! The shipped sweeps load, and their cases are the documented perturbations: each case's
//! world and start, as validated for the run, against the files as written.

use std::path::Path;

use serpens::backend::sim::World;
use serpens::mission::Mission;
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
    let mission = Mission::load(&root().join("missions/door_pass.yaml")).expect("mission");
    let (pd, ps) = (
        paper.door.clone().expect("door"),
        mission.start.clone().expect("start"),
    );
    let mut changes = Vec::new();
    for i in 0..sweep.samples {
        let (m, _, w) = load_case(&sweep, &trees, i).unwrap_or_else(|e| panic!("case {i}: {e}"));
        let (d, s) = (w.door.expect("door"), m.start.expect("start"));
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
        if s.base_x_m != ps.base_x_m {
            changed.push("start_x");
        }
        if s.base_y_m != ps.base_y_m {
            changed.push("start_y");
        }
        if s.base_yaw_rad != ps.base_yaw_rad {
            changed.push("start_yaw");
        }
        changes.push(changed.join("+"));
    }
    let count = |c: &str| changes.iter().filter(|x| x.as_str() == c).count();
    assert_eq!(count("width"), 2);
    assert_eq!(count("width+knob_distance"), 1);
    assert_eq!(count("knob_height"), 8);
    assert_eq!(count("spring"), 3);
    assert_eq!(count("start_x"), 7);
    assert_eq!(count("start_y"), 5);
    assert_eq!(count("start_yaw"), 8);
}

#[test]
fn door_family_draws_doors_of_the_family() {
    let (sweep, trees) =
        Sweep::load(&root().join("missions/sweeps/door_family.yaml")).expect("loads");
    let paper = World::load(&root().join("missions/worlds/paper_door.yaml")).expect("world");
    let pd = paper.door.clone().expect("door");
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
        // The latch-side wall ends 3 cm beyond the closed leaf's free edge.
        let latch = w
            .walls
            .iter()
            .find(|x| x.name == "wall_latch_side")
            .expect("wall");
        assert!((latch.capsule.a.y - (d.width_m + 0.03)).abs() < 1e-12);
    }
}

#[test]
fn the_overhead_sweep_loads() {
    let (sweep, trees) = Sweep::load(&root().join("tests/sweeps/trivial.yaml")).expect("loads");
    assert_eq!(sweep.samples, 200);
    let (m, _, _) = load_case(&sweep, &trees, 7).expect("case 7");
    assert!((0.5..=1.5).contains(&m.params.k_v), "{}", m.params.k_v);
}
