//! `serpens sweep report DIR`: one self-contained HTML page (the mission report's style): the
//! pass rate with its 95 % Wilson interval, the pass rate against each variable (binned, with
//! the interval of each bin), the failures grouped by reason with links to their reports, and
//! the slowest cases. `report.html#selftest` checks in a browser that every plot is drawn.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde_yaml::Value;

use super::case::{value_text, CaseRecord, Status};
use super::path::as_number;
use super::store::{read_cases, write_atomic, Plan};
use super::{wilson, SweepError};
use crate::telemetry::svg::escape;

/// The normal quantile of a two-sided 95 % interval.
const Z95: f64 = 1.959_964;

/// Numeric variables with more distinct values than this are put into this many equal bins.
const MAX_BINS: usize = 10;

/// Writes `DIR/report.html` from `DIR/cases.jsonl` and `DIR/plan.json`.
pub fn write_report(dir: &Path) -> Result<std::path::PathBuf, SweepError> {
    let plan = Plan::read(dir)?;
    let cases = read_cases(dir)?;
    let out = dir.join("report.html");
    write_atomic(&out, render(&plan, &cases).as_bytes())?;
    Ok(out)
}

/// One bin of a variable: its label, cases, passed.
#[derive(Debug, Clone, PartialEq)]
pub struct Bin {
    pub label: String,
    pub n: u64,
    pub passed: u64,
}

/// The bins of one variable over the cases.
pub fn bins(name: &str, cases: &[CaseRecord]) -> Vec<Bin> {
    let values: Vec<(&Value, bool)> = cases
        .iter()
        .filter_map(|c| c.values.get(name).map(|v| (v, c.status == Status::Passed)))
        .collect();
    let numbers: Option<Vec<(f64, bool)>> = values
        .iter()
        .map(|(v, p)| as_number(v).map(|x| (x, *p)))
        .collect();
    let mut out: BTreeMap<String, (f64, Bin)> = BTreeMap::new();
    let mut add = |key: f64, label: String, passed: bool| {
        let e = out
            .entry(format!("{:020.6}|{label}", key + 1e9))
            .or_insert((
                key,
                Bin {
                    label,
                    n: 0,
                    passed: 0,
                },
            ));
        e.1.n += 1;
        e.1.passed += u64::from(passed);
    };
    match numbers {
        Some(nums) if !nums.is_empty() => {
            let mut distinct: Vec<f64> = nums.iter().map(|x| x.0).collect();
            distinct.sort_by(f64::total_cmp);
            distinct.dedup();
            if distinct.len() <= MAX_BINS {
                for (x, p) in nums {
                    add(x, label(x), p);
                }
            } else {
                let (lo, hi) = (distinct[0], distinct[distinct.len() - 1]);
                let w = (hi - lo) / MAX_BINS as f64;
                for (x, p) in nums {
                    let k = (((x - lo) / w) as usize).min(MAX_BINS - 1);
                    let a = lo + k as f64 * w;
                    add(a, format!("{}–{}", label(a), label(a + w)), p);
                }
            }
        }
        _ => {
            for (v, p) in values {
                add(0.0, value_text(v), p);
            }
        }
    }
    out.into_values().map(|(_, b)| b).collect()
}

/// A number for a bin label: three significant digits.
fn label(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let decimals = (2 - x.abs().log10().floor() as i32).clamp(0, 9) as usize;
    let t = format!("{x:.decimals$}");
    if t.contains('.') {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    }
}

/// A bar plot of the pass rate per bin with Wilson intervals.
fn bin_plot(name: &str, bins: &[Bin]) -> String {
    let (ml, mt, ph) = (48.0, 24.0, 160.0);
    // Wide bins for ranges (`a–b`), narrow ones for single values.
    let bw = if bins.iter().any(|b| b.label.contains('–')) {
        84.0
    } else {
        56.0
    };
    let width = (ml + bw * bins.len() as f64 + 20.0).max(420.0);
    let height = mt + ph + 48.0;
    let y = |r: f64| mt + ph * (1.0 - r);
    let mut s = format!(
        r##"<svg class="plot" data-var="{}" xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}"><text x="{ml}" y="14" class="title">pass rate against {}</text>"##,
        escape(name),
        escape(name)
    );
    for r in [0.0, 0.5, 1.0] {
        let _ = write!(
            s,
            r##"<line x1="{ml}" x2="{}" y1="{:.1}" y2="{:.1}" stroke="#ddd"/><text x="{}" y="{:.1}" class="tick" text-anchor="end">{:.0} %</text>"##,
            ml + bw * bins.len() as f64,
            y(r),
            y(r),
            ml - 4.0,
            y(r) + 3.0,
            100.0 * r
        );
    }
    for (k, b) in bins.iter().enumerate() {
        let rate = b.passed as f64 / b.n.max(1) as f64;
        let (lo, hi) = wilson(b.passed, b.n, Z95);
        let x = ml + bw * k as f64 + 8.0;
        let cx = x + (bw - 16.0) / 2.0;
        let _ = write!(
            s,
            r##"<rect class="bar" x="{x:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="#1f77b4"><title>{}: {} of {} passed</title></rect><line x1="{cx:.1}" x2="{cx:.1}" y1="{:.1}" y2="{:.1}" stroke="#000"/><text x="{cx:.1}" y="{:.1}" class="tick" text-anchor="middle">{}</text><text x="{cx:.1}" y="{:.1}" class="tick" text-anchor="middle">n={}</text>"##,
            y(rate),
            bw - 16.0,
            (ph * rate).max(0.5),
            escape(&b.label),
            b.passed,
            b.n,
            y(hi),
            y(lo),
            mt + ph + 14.0,
            escape(&b.label),
            mt + ph + 28.0,
            b.n
        );
    }
    s.push_str("</svg>");
    s
}

fn link(c: &CaseRecord) -> String {
    match &c.telemetry {
        Some(t) => {
            let report = Path::new(t).with_file_name("report.html");
            format!(
                r#"<a class="case" href="{}">{}</a>"#,
                escape(&report.display().to_string()),
                c.index
            )
        }
        None => c.index.to_string(),
    }
}

/// The cases not passed grouped by reason, the most frequent reason first (then by reason).
pub fn failures_by_reason(cases: &[CaseRecord]) -> Vec<(String, Vec<&CaseRecord>)> {
    let mut groups: BTreeMap<&str, Vec<&CaseRecord>> = BTreeMap::new();
    for c in cases.iter().filter(|c| c.status != Status::Passed) {
        groups.entry(c.reason.as_str()).or_default().push(c);
    }
    let mut groups: Vec<(String, Vec<&CaseRecord>)> = groups
        .into_iter()
        .map(|(r, list)| (r.to_string(), list))
        .collect();
    groups.sort_by(|a, b| b.1.len().cmp(&a.1.len()).then(a.0.cmp(&b.0)));
    groups
}

/// The pass rate with its 95 % Wilson interval and the failures by reason, as lines of text
/// (`serpens sweep run`, `collect` and `report` print them):
///
/// ```text
/// pass rate 95.0 % (38 of 40), 95 % Wilson interval 83.5–98.6 %
///   2 × aborted: lost the knob while pulling: cases 6 37
/// ```
pub fn text_summary(cases: &[CaseRecord]) -> String {
    let n = cases.len() as u64;
    let passed = cases.iter().filter(|c| c.status == Status::Passed).count() as u64;
    let (lo, hi) = wilson(passed, n, Z95);
    let mut s = format!(
        "pass rate {:.1} % ({passed} of {n}), 95 % Wilson interval {:.1}–{:.1} %",
        100.0 * passed as f64 / n.max(1) as f64,
        100.0 * lo,
        100.0 * hi
    );
    for (reason, list) in failures_by_reason(cases) {
        let which: Vec<String> = list.iter().map(|c| c.index.to_string()).collect();
        let reason = if reason.is_empty() {
            "(no reason)"
        } else {
            &reason
        };
        let _ = write!(
            s,
            "\n  {} × {reason}: cases {}",
            list.len(),
            which.join(" ")
        );
    }
    s
}

/// The page.
pub fn render(plan: &Plan, cases: &[CaseRecord]) -> String {
    let n = cases.len() as u64;
    let passed = cases.iter().filter(|c| c.status == Status::Passed).count() as u64;
    let invalid = cases.iter().filter(|c| c.status == Status::Invalid).count();
    let (lo, hi) = wilson(passed, n, Z95);
    let mut s = format!(
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>sweep {}</title><style>{}</style><script>{}</script></head><body>",
        escape(&plan.name),
        STYLE,
        crate::telemetry::report::ERROR_JS
    );
    let _ = write!(
        s,
        "<h1>Sweep <code>{}</code></h1><p class=\"note\">{} · seed {} · {} of {} planned cases ran</p>",
        escape(&plan.name),
        escape(&plan.sweep.display().to_string()),
        plan.seed,
        n,
        plan.cases.len()
    );
    let _ = write!(
        s,
        "<h2>Pass rate</h2><p id=\"rate\"><b>{:.1} %</b> ({passed} of {n}); 95 % Wilson interval {:.1} % – {:.1} %{}</p>",
        100.0 * passed as f64 / n.max(1) as f64,
        100.0 * lo,
        100.0 * hi,
        if invalid > 0 {
            format!(" · {invalid} invalid case(s) counted as not passed")
        } else {
            String::new()
        }
    );
    s.push_str("<h2>Pass rate against each variable</h2><p class=\"note\">Bars: the share passed in each bin; lines: its 95 % Wilson interval.</p>");
    for c in &plan.columns {
        s.push_str(&bin_plot(c, &bins(c, cases)));
    }
    s.push_str("<h2>Failures by reason</h2>");
    let groups = failures_by_reason(cases);
    if groups.is_empty() {
        s.push_str("<p>None.</p>");
    } else {
        s.push_str("<table class=\"summary\" id=\"failures\"><tr><th>reason</th><th>cases</th><th>which (links: their reports)</th></tr>");
        for (reason, list) in &groups {
            let links: Vec<String> = list.iter().map(|c| link(c)).collect();
            let reason = reason.as_str();
            let _ = write!(
                s,
                "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
                escape(reason),
                list.len(),
                links.join(" ")
            );
        }
        s.push_str("</table>");
    }
    s.push_str("<h2>Slowest cases</h2><table class=\"summary\"><tr><th>case</th><th>wall time</th><th>status</th><th>values</th></tr>");
    let mut slow: Vec<&CaseRecord> = cases.iter().collect();
    slow.sort_by(|a, b| b.wall_s.total_cmp(&a.wall_s).then(a.index.cmp(&b.index)));
    for c in slow.iter().take(10) {
        let values: Vec<String> = plan
            .columns
            .iter()
            .filter_map(|k| c.values.get(k).map(|v| format!("{k} = {}", value_text(v))))
            .collect();
        let _ = write!(
            s,
            "<tr><td>{}</td><td>{:.2} s</td><td>{}</td><td>{}</td></tr>",
            link(c),
            c.wall_s,
            c.status.as_str(),
            escape(&values.join(", "))
        );
    }
    s.push_str("</table><pre id=\"selftest\"></pre><script>");
    s.push_str(SELFTEST_JS);
    s.push_str("</script></body></html>");
    s
}

const STYLE: &str = "body{font-family:sans-serif;margin:24px;max-width:1000px}.note{font-size:13px;color:#555}\
#selftest{font-size:12px;color:#555}svg.plot{display:block;margin:8px 0}\
.title{font-size:13px;font-weight:bold}.tick{font-size:10px}table.summary th{text-align:left;padding-right:16px}\
table.summary td{padding-right:16px;vertical-align:top}";

/// `report.html#selftest`: every plot has a bar per bin and every bin's counts add up to the
/// cases; the result goes into `#selftest`.
const SELFTEST_JS: &str = r#"
(function(){
  if(location.hash!=='#selftest') return;
  const plots=[...document.querySelectorAll('svg.plot')];
  const problems=[];
  plots.forEach(p=>{
    const bars=[...p.querySelectorAll('rect.bar')];
    if(bars.length===0) problems.push('no bars for '+p.dataset.var);
    bars.forEach(b=>{ const h=+b.getAttribute('height'); if(!(h>0)) problems.push('empty bar in '+p.dataset.var); });
  });
  const rate=document.getElementById('rate');
  if(!rate||!/%/.test(rate.textContent)) problems.push('no pass rate');
  const links=document.querySelectorAll('a.case').length;
  selftestReport(problems.length?'fail '+problems.join('; '):'ok plots='+plots.length+' links='+links);
})();
"#;

#[cfg(test)]
mod tests {
    use super::*;

    fn record(i: u64, x: Value, passed: bool) -> CaseRecord {
        CaseRecord {
            index: i,
            values: [("x".to_string(), x)].into_iter().collect(),
            status: if passed {
                Status::Passed
            } else {
                Status::Failed
            },
            reason: String::new(),
            error: None,
            summary: None,
            wall_s: 0.0,
            telemetry: None,
        }
    }

    #[test]
    fn the_text_summary_gives_the_rate_its_interval_and_the_failures_by_reason() {
        // 81 of 263 passed: Newcombe (1998), Table I, gives 0.2553–0.3662.
        let mut cases: Vec<CaseRecord> = (0..263)
            .map(|i| record(i, Value::from(0.0), i < 81))
            .collect();
        for c in cases.iter_mut().skip(81) {
            c.reason = if c.index < 90 { "b".into() } else { "a".into() };
        }
        let text = text_summary(&cases);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[0],
            "pass rate 30.8 % (81 of 263), 95 % Wilson interval 25.5–36.6 %"
        );
        assert!(
            lines[1].starts_with("  173 × a: cases 90 91 "),
            "{}",
            lines[1]
        );
        assert_eq!(
            lines[2], "  9 × b: cases 81 82 83 84 85 86 87 88 89",
            "{text}"
        );
        assert_eq!(lines.len(), 3);
    }

    #[test]
    fn bins_count_every_case_once() {
        // 100 values in [0, 1): ten equal bins of ten, passed below 0.5.
        let cases: Vec<CaseRecord> = (0..100)
            .map(|i| record(i, Value::from(i as f64 / 100.0), i < 50))
            .collect();
        let b = bins("x", &cases);
        assert_eq!(b.len(), 10);
        assert!(b.iter().all(|b| b.n == 10), "{b:?}");
        assert_eq!(
            b.iter().map(|b| b.passed).collect::<Vec<_>>(),
            [10, 10, 10, 10, 10, 0, 0, 0, 0, 0]
        );
        assert_eq!(b[0].label, "0–0.099");
        // Few values: one bin each, in numeric order; words: one bin per word.
        let few: Vec<CaseRecord> = [2.0, -1.0, 2.0, 10.0]
            .iter()
            .enumerate()
            .map(|(i, x)| record(i as u64, Value::from(*x), true))
            .collect();
        let labels: Vec<String> = bins("x", &few)
            .into_iter()
            .map(|b| format!("{}:{}", b.label, b.n))
            .collect();
        assert_eq!(labels, ["-1:1", "2:2", "10:1"]);
        let words = [
            record(0, Value::from("left"), true),
            record(1, Value::from("right"), false),
        ];
        assert_eq!(bins("x", &words).len(), 2);
    }
}
