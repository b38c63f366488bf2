//! The sweep report in a real browser: headless Chromium opens `report.html#selftest`, whose
//! script checks that every variable's plot has its bars and writes the result into
//! `<pre id="selftest">` (uncaught script errors land there too).
//!
//! Without Chromium the test prints SKIPPED, unless `SERPENS_REQUIRE_BROWSER=1` (CI).

mod common;

use std::path::PathBuf;
use std::process::Command;

fn chromium() -> Option<PathBuf> {
    let from_env = std::env::var_os("SERPENS_CHROMIUM").map(PathBuf::from);
    from_env
        .into_iter()
        .chain(["/usr/bin/chromium", "/usr/bin/chromium-browser"].map(PathBuf::from))
        .find(|p| p.exists())
}

#[test]
fn sweep_report_shows_rate_plots_and_links_to_failed_runs() {
    let dir = common::out_dir("sweep-report", "short");
    let d = dir.to_str().expect("utf-8");
    let serpens = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_serpens"))
            .args(args)
            .current_dir(common::root())
            .output()
            .expect("serpens runs");
        assert!(o.status.success(), "{}", common::text(&o));
    };
    serpens(&["sweep", "run", "tests/sweeps/short.yaml", "--out", d]);
    serpens(&["sweep", "report", d]);
    let html = std::fs::read_to_string(dir.join("report.html")).expect("report");
    // Two of the six cases pass (the sweep's grid: a small input limit fails, a negative gain
    // is invalid).
    assert!(html.contains("(2 of 6)"), "no pass count");
    assert!(
        html.contains("aborted: input limit tripped</td><td>2</td>"),
        "failure group"
    );
    assert!(
        html.contains("invalid mission</td><td>2</td>"),
        "invalid group"
    );
    // Every link to a failed case's report points at a file that exists.
    let links: Vec<&str> = html
        .split("class=\"case\" href=\"")
        .skip(1)
        .filter_map(|s| s.split('"').next())
        .collect();
    assert!(!links.is_empty());
    for l in &links {
        assert!(dir.join(l).is_file(), "link to a missing report: {l}");
    }

    let Some(browser) = chromium() else {
        if std::env::var("SERPENS_REQUIRE_BROWSER").as_deref() == Ok("1") {
            panic!("SERPENS_REQUIRE_BROWSER=1 but no Chromium at /usr/bin/chromium");
        }
        eprintln!("SKIPPED sweep_report_browser: no Chromium (apt-get install -y chromium)");
        return;
    };
    let dump = Command::new(&browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
        ])
        .arg(format!(
            "--user-data-dir={}",
            dir.join("chromium-profile").display()
        ))
        .arg("--dump-dom")
        .arg(format!(
            "file://{}#selftest",
            dir.join("report.html").display()
        ))
        .output()
        .expect("chromium runs");
    let dom = String::from_utf8_lossy(&dump.stdout);
    let result = dom
        .split("<pre id=\"selftest\">")
        .nth(1)
        .and_then(|r| r.split("</pre>").next())
        .unwrap_or_else(|| {
            panic!(
                "no #selftest in the dumped DOM; stderr: {}",
                String::from_utf8_lossy(&dump.stderr)
            )
        });
    // One plot per variable and derived field of the sweep file.
    assert!(
        result.starts_with("ok plots=5 "),
        "report self-test: {result}"
    );
    eprintln!("sweep report self-test: {result}");
    let _ = std::fs::remove_dir_all(&dir);
}
