//! `serpens model` and `serpens bench` as scripts drive them: JSON keys, values, exit codes.

use std::process::Command;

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

#[test]
fn model_json_reproduces_the_check_value() {
    let psi = check_psi();
    let out = serpens(&[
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
        "--pdot",
        "0.02,0,0.01,0,0,0.05,0,-0.03,0",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["A"].as_array().unwrap().len(), 12);
    assert_eq!(v["A"][0].as_array().unwrap().len(), 9);
    assert_eq!(v["B"][0].as_array().unwrap().len(), 18);
    assert_eq!(v["rank_a"], 9);
    assert_eq!(v["rank_b"], 12);
    assert!((v["v2"].as_f64().unwrap() - 9.2141).abs() < 1e-3);
    assert!((v["v3"].as_f64().unwrap() / 1.2164e-10 - 1.0).abs() < 1e-3);
    let tail: Vec<f64> = serde_json::from_value(v["tail_pose"].clone()).unwrap();
    assert!((tail[0] + 1.37265).abs() < 1e-4 && (tail[2] - 1.70399).abs() < 1e-4);
    let head: Vec<f64> = serde_json::from_value(v["head_pose"].clone()).unwrap();
    assert!((head[0] - 0.53949).abs() < 1e-4);
    assert_eq!(v["wheels"].as_array().unwrap().len(), 15);
    assert_eq!(v["wheels"][2]["grounded"], true);
    assert_eq!(v["wheels"][3]["grounded"], false);
    assert!((v["wheels"][2]["center"][2].as_f64().unwrap() - 0.04).abs() < 1e-12);
    let u_c: Vec<f64> = serde_json::from_value(v["u_c"].clone()).unwrap();
    let norm = u_c.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!((norm - 0.85785).abs() < 1e-4, "{norm}");
    for key in ["u_ker", "u", "v1", "v", "eta"] {
        assert!(!v[key].is_null(), "missing {key}");
    }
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
