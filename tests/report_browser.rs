//! The report in a real browser: headless Chromium opens `report.html#selftest`, whose script
//! moves the replay slider and writes what it found into `<pre id="selftest">`; uncaught script
//! errors land there too. A screenshot is kept as `target/report-screenshot.png`.
//!
//! Without Chromium the test prints SKIPPED, unless `SERPENS_REQUIRE_BROWSER=1` (CI), where it
//! fails. Chromium: `apt-get update && apt-get install -y chromium` (Debian).

use std::path::{Path, PathBuf};
use std::process::Command;

use serpens::mission::launch::{run_in_sim, RunOptions, SimRun};

// The mission whose report is checked: the main job's.
const MISSION: &str = "missions/door_pass.yaml";

fn chromium() -> Option<PathBuf> {
    let from_env = std::env::var_os("SERPENS_CHROMIUM").map(PathBuf::from);
    from_env
        .into_iter()
        .chain(["/usr/bin/chromium", "/usr/bin/chromium-browser"].map(PathBuf::from))
        .find(|p| p.exists())
}

fn headless(browser: &Path, profile: &Path) -> Command {
    let mut c = Command::new(browser);
    c.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
    ])
    .arg(format!("--user-data-dir={}", profile.display()));
    c
}

#[test]
fn report_draws_plots_and_the_slider_moves_the_robot() {
    let Some(browser) = chromium() else {
        if std::env::var("SERPENS_REQUIRE_BROWSER").as_deref() == Ok("1") {
            panic!("SERPENS_REQUIRE_BROWSER=1 but no Chromium at /usr/bin/chromium");
        }
        eprintln!("SKIPPED report_browser: no Chromium (apt-get install -y chromium)");
        return;
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::temp_dir().join(format!("serpens-report-browser-{}", std::process::id()));
    let opts = SimRun::from(RunOptions {
        out_dir: Some(out.clone()),
        ..Default::default()
    });
    run_in_sim(&root.join(MISSION), &opts, &mut |_| {}).expect("mission runs");
    let report = out.join("report.html");
    assert!(report.exists());
    let url = format!("file://{}#selftest", report.display());

    let profile = out.join("chromium-profile");
    let dump = headless(&browser, &profile)
        .arg("--dump-dom")
        .arg(&url)
        .output()
        .expect("chromium runs");
    let dom = String::from_utf8_lossy(&dump.stdout);
    let result = dom
        .split("<pre id=\"selftest\">")
        .nth(1)
        .and_then(|r| r.split("</pre>").next())
        .unwrap_or_else(|| {
            panic!(
                "no #selftest in the dumped DOM (script did not run?); stderr: {}",
                String::from_utf8_lossy(&dump.stderr)
            )
        });
    assert!(result.starts_with("ok "), "report self-test: {result}");
    assert!(
        result.contains("plots=") && !result.contains("plots=0"),
        "{result}"
    );

    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let shot = target.join("report-screenshot.png");
    let _ = std::fs::remove_file(&shot);
    let status = headless(&browser, &out.join("chromium-profile-2"))
        .arg(format!("--screenshot={}", shot.display()))
        .arg("--window-size=1000,3000")
        .arg(format!("file://{}", report.display()))
        .output()
        .expect("chromium runs");
    let png = std::fs::read(&shot).unwrap_or_else(|e| {
        panic!(
            "no screenshot at {} ({e}); stderr: {}",
            shot.display(),
            String::from_utf8_lossy(&status.stderr)
        )
    });
    assert!(png.starts_with(b"\x89PNG") && png.len() > 10_000);
    eprintln!("report self-test: {result}; screenshot: {}", shot.display());
    let _ = std::fs::remove_dir_all(&out);
}
