//! `serpens model` as scripts drive it: JSON keys, values, exit codes.

use std::process::Command;

use nalgebra::{DMatrix, DVector};

const ROBOT: &str = "missions/robots/paper_snake15.yaml";

fn check_psi() -> String {
    let mut psi: Vec<f64> = vec![0.2, -0.5, 0.1, -0.3, -0.2, 0.6];
    psi.extend((0..12).map(|j| 0.7 * (0.8 * j as f64).sin()));
    psi.iter()
        .map(|v| format!("{v:.17}"))
        .collect::<Vec<_>>()
        .join(",")
}

fn serpens(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_serpens"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("serpens runs")
}

fn model_json(args: &[&str]) -> serde_json::Value {
    let out = serpens(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    serde_json::from_value(v.clone()).unwrap()
}

fn matrix(v: &serde_json::Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = serde_json::from_value(v.clone()).unwrap();
    DMatrix::from_fn(rows.len(), rows[0].len(), |r, c| rows[r][c])
}

fn csv(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:e}"))
        .collect::<Vec<_>>()
        .join(",")
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// The paper's defaults (Sec. 6), as `serpens model` uses them without `--params`.
const W_V: [f64; 3] = [1.5, 2e-3, 3e8];
const K_V: f64 = 1.0;

/// `V1 = −Σ f(c_k, |ψ_k|)` (Eq. 30) over all joints, the base pitch joints at 0.
fn v1_of(psi_model: &[f64]) -> f64 {
    use std::f64::consts::PI;
    let (c_yaw, c_pitch) = (10.0 * PI / 27.0, 4.0 * PI / 9.0);
    // ψ~ = [ψ_1..ψ_6, ψ_7, ψ_9, ..]: the first six alternate yaw/pitch, the rest are yaw.
    psi_model
        .iter()
        .enumerate()
        .map(|(i, q)| {
            let c = if i < 6 && i % 2 == 1 { c_pitch } else { c_yaw };
            -((q.abs() - c).max(0.0)).powi(2)
        })
        .sum()
}

/// One phase of the conventions' check value through `serpens model --json`: the shapes, ranks,
/// `V2`, `V3` and `|u_c|` to the digits the conventions give; `v`, `u_c`, `u_ker`, `u` against
/// their definitions evaluated here from the printed matrices; `η` against central differences
/// of the printed `v` at perturbed joints, the head pose held (a partial derivative, Eq. 15).
fn check_phase(phase: &str, mode: &str, pdot: &str, expect: (usize, usize, f64, f64, f64)) {
    let (rows, cols_a, v2_ref, v3_ref, u_ref) = expect;
    let psi_arg = check_psi();
    let psi: Vec<f64> = psi_arg.split(',').map(|x| x.parse().unwrap()).collect();
    let args = |placement: &[&str], psi: &str| {
        let mut a = vec!["model", "--robot", ROBOT];
        a.extend_from_slice(placement);
        a.extend_from_slice(&["--psi", psi, "--mode", mode, "--phase", phase]);
        a.extend_from_slice(&["--pdot", pdot, "--json"]);
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let run = |a: Vec<String>| model_json(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let v = run(args(&["--base-pose", "0,0,0"], &psi_arg));
    let (a, b) = (matrix(&v["A"]), matrix(&v["B"]));
    assert_eq!(a.shape(), (rows, cols_a));
    assert_eq!(b.shape(), (rows, 18));
    assert_eq!(v["rank_a"], cols_a);
    assert_eq!(v["rank_b"], rows);
    let (v2, v3) = (v["v2"].as_f64().unwrap(), v["v3"].as_f64().unwrap());
    assert!((v2 / v2_ref - 1.0).abs() < 1e-4, "V2 = {v2}");
    assert!((v3 / v3_ref - 1.0).abs() < 1e-3, "V3 = {v3:e}");
    let (u_c, u_ker, u) = (floats(&v["u_c"]), floats(&v["u_ker"]), floats(&v["u"]));
    assert!((norm(&u_c) - u_ref).abs() < 1e-5, "|u_c| = {}", norm(&u_c));
    assert_eq!(v["limited"], false);

    // V (Eq. 23) from the conventions' V2, V3 and V1 computed here.
    let v1 = v1_of(&psi);
    assert!((v["v1"].as_f64().unwrap() - v1).abs() < 1e-12);
    let v_ref = W_V[0] * v1 + W_V[1] * v2_ref + W_V[2] * v3_ref;
    let v_out = v["v"].as_f64().unwrap();
    assert!(
        (v_out - v_ref).abs() < 1e-3 * v_ref.abs(),
        "V = {v_out} vs {v_ref}"
    );

    // u_c = B⁺ A ẇ_d (Eq. 13), u_ker = k_v (I − B⁺B) η (Eq. 14), u = u_c + u_ker, from the
    // printed A and B with nalgebra's pseudo-inverse.
    let b_pinv = b.clone().pseudo_inverse(1e-12).unwrap();
    let wdot: Vec<f64> = pdot.split(',').map(|x| x.parse().unwrap()).collect();
    let u_c_ref = &b_pinv * (&a * DVector::from_column_slice(&wdot));
    let eta_out = DVector::from_vec(floats(&v["eta"]));
    let u_ker_ref = (&eta_out - &b_pinv * (&b * &eta_out)) * K_V;
    for i in 0..18 {
        assert!((u_c[i] - u_c_ref[i]).abs() < 1e-9, "u_c[{i}]");
        assert!(
            (u_ker[i] - u_ker_ref[i]).abs() < 1e-9 * (1.0 + eta_out.norm()),
            "u_ker[{i}]"
        );
        assert!((u[i] - u_c[i] - u_ker[i]).abs() < 1e-12, "u[{i}]");
    }
    assert!(norm(&u_ker) > 1e-6, "u_ker is not trivially zero");

    // η = ∂V/∂ψ~ with p_h held fixed: central differences of the printed v at the printed head
    // pose.
    let head = floats(&v["head_pose"]);
    let head_arg = csv(&head);
    let h = 1e-5;
    let v_at = |j: usize, d: f64| {
        let mut q = psi.clone();
        q[j] += d;
        run(args(&["--head-pose", &head_arg], &csv(&q)))["v"]
            .as_f64()
            .unwrap()
    };
    let eta_fd: Vec<f64> = (0..psi.len())
        .map(|j| (v_at(j, h) - v_at(j, -h)) / (2.0 * h))
        .collect();
    let scale = norm(&eta_fd);
    assert!(scale > 1e-3, "η is not trivially zero: {eta_fd:?}");
    for (j, (e, fd)) in eta_out.iter().zip(&eta_fd).enumerate() {
        assert!(
            (e - fd).abs() < 1e-5 * scale,
            "η[{j}] = {e} vs finite difference {fd}"
        );
    }
}

#[test]
fn model_json_reproduces_the_check_value_phase_1() {
    check_phase(
        "1",
        "LLGGGLGGLLGGLLG",
        "0.02,0,0.01,0,0,0.05",
        (11, 6, 20.007, 9.103e-12, 0.21405),
    );
}

#[test]
fn model_json_reproduces_the_check_value_phase_2() {
    check_phase(
        "2",
        "LLGLLGGLGLGLGLL",
        "0.02,0,0.01,0,0,0.05,0,-0.03,0",
        (12, 9, 9.2141, 1.2164e-10, 0.85785),
    );
    let psi = check_psi();
    let v = model_json(&[
        "model",
        "--robot",
        ROBOT,
        "--base-pose",
        "0,0,0",
        "--psi",
        &psi,
        "--mode",
        "LLGLLGGLGLGLGLL",
        "--phase",
        "2",
        "--json",
    ]);
    let tail = floats(&v["tail_pose"]);
    assert!((tail[0] + 1.37265).abs() < 1e-5 && (tail[1] + 1.32591).abs() < 1e-5);
    assert!((tail[2] - 1.70399).abs() < 1e-5);
    let head = floats(&v["head_pose"]);
    let head_ref = [0.53949, 0.03786, 0.17021, -0.12311, 0.17840, -0.14974];
    for (x, r) in head.iter().zip(head_ref) {
        assert!((x - r).abs() < 1e-5, "head pose {head:?}");
    }
    assert_eq!(v["wheels"].as_array().unwrap().len(), 15);
    assert_eq!(v["wheels"][2]["grounded"], true);
    assert_eq!(v["wheels"][3]["grounded"], false);
    assert!((v["wheels"][2]["center"][2].as_f64().unwrap() - 0.04).abs() < 1e-12);
    assert!(v["u"].is_null(), "no input without --pdot");
}

#[test]
fn model_rejects_bad_arguments_with_exit_code_2() {
    let psi = check_psi();
    let cases: Vec<Vec<&str>> = vec![
        vec![
            "--psi",
            "0.1,0.2",
            "--mode",
            "LLGGGLGGLLGGLLG",
            "--phase",
            "1",
        ],
        vec!["--psi", &psi, "--mode", "LLGGG", "--phase", "1"],
        vec!["--psi", &psi, "--mode", "LLGGGLGGLLGGLLG", "--phase", "2"], // tail grounded: (v)
        vec!["--psi", &psi, "--mode", "LLGGGLGGLLGGLLG", "--phase", "3"],
        vec![
            "--psi",
            &psi,
            "--mode",
            "LLGGGLGGLLGGLLG",
            "--phase",
            "1",
            "--pdot",
            "1,2",
        ],
        vec!["--psi", "a,b", "--mode", "LLGGGLGGLLGGLLG", "--phase", "1"],
    ];
    for case in cases {
        let mut args = vec!["model", "--robot", ROBOT, "--base-pose", "0,0,0"];
        args.extend(case.iter().copied());
        let out = serpens(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("error"), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    let out = serpens(&[
        "model",
        "--robot",
        "missions/robots/nope.yaml",
        "--base-pose",
        "0,0,0",
        "--psi",
        &psi,
        "--mode",
        "L",
        "--phase",
        "1",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope.yaml"));
}
