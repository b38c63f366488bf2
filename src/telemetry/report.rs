//! The mission report: one self-contained HTML file (no network) with the summary, Fig. 9(b)
//! (weighted `V'_1..V'_3` with phase boundaries and the mode raster), joint angles against their
//! limits and thresholds, the door angle, head and tail (target, estimate, truth), and a replay of
//! Fig. 9(a) — top and side views with play/pause, a time slider and snapshots at the phase
//! transitions.

use std::fmt::Write;
use std::path::{Path, PathBuf};

use crate::telemetry::log::{Telemetry, TelemetryError};
use crate::telemetry::raster::{self, RasterError};
use crate::telemetry::record::{TickRecord, WorldInfo};
use crate::telemetry::svg::{escape, line_plot, mode_raster, Marker, Series};

const COLORS: [&str; 6] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#17becf",
];
const MAX_REPLAY_FRAMES: usize = 1500;

/// Writes `report.html` for a telemetry file.
pub fn write_report(telemetry_path: &Path, out: &Path) -> Result<(), TelemetryError> {
    let t = Telemetry::read(telemetry_path)?;
    let html = render(&t);
    std::fs::write(out, html).map_err(|source| TelemetryError::Io {
        path: out.to_path_buf(),
        source,
    })
}

pub(super) fn body_of(t: &TickRecord) -> &[[f64; 3]] {
    match &t.truth {
        Some(tr) if !tr.body.is_empty() => &tr.body,
        _ => &t.estimate_body,
    }
}

fn phase_markers(ticks: &[TickRecord]) -> Vec<(f64, String)> {
    let mut out: Vec<(f64, String)> = Vec::new();
    for t in ticks {
        if out.last().is_none_or(|(_, p)| *p != t.phase) {
            out.push((t.t, t.phase.clone()));
        }
    }
    out
}

/// Renders the whole report.
pub fn render(tel: &Telemetry) -> String {
    let ticks = &tel.ticks;
    let phases = phase_markers(ticks);
    let markers: Vec<Marker> = phases
        .iter()
        .map(|(x, l)| Marker { x: *x, label: l })
        .collect();
    let x_range = time_range(ticks);
    let mut html = String::new();
    let title = format!("Serpens report: {}", tel.header.mission);
    let _ = write!(
        html,
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title><style>{}</style><script>{}</script></head><body>",
        escape(&title),
        STYLE,
        ERROR_JS
    );
    let _ = write!(html, "<h1>{}</h1>", escape(&title));
    html.push_str(&summary_section(tel));
    html.push_str(&diagnosis_section(tel));
    html.push_str(&door_section(tel));

    // Fig. 9(b): weighted evaluation functions and the mode raster.
    html.push_str("<h2>Evaluation functions and modes (Fig. 9(b))</h2>");
    html.push_str("<p class=\"note\">Plotted while a model-based controller (head pose, two point) runs; the other controllers do not evaluate V.</p>");
    html.push_str(&fig9b(tel, &markers, x_range));

    // Joint angles against limits and thresholds, as fractions.
    html.push_str("<h2>Joint angles</h2>");
    let r = &tel.header.robot;
    let joints = r.joint_limits_rad.len();
    let mut series = Vec::new();
    for k in 0..joints {
        let lim = r.joint_limits_rad[k];
        let pts: Vec<(f64, f64)> = ticks
            .iter()
            .filter_map(|t| t.joints_measured.get(k).map(|p| (t.t, p.abs() / lim)))
            .collect();
        if pts.iter().any(|p| p.1 > 1e-6) {
            series.push((format!("joint {}", k + 1), pts));
        }
    }
    series.sort_by(|a, b| {
        let m = |s: &(String, Vec<(f64, f64)>)| s.1.iter().map(|p| p.1).fold(0.0, f64::max);
        m(b).total_cmp(&m(a))
    });
    let mut plot_series: Vec<Series> = series
        .iter()
        .take(6)
        .enumerate()
        .map(|(i, (n, p))| Series {
            name: n,
            color: COLORS[i],
            points: p.clone(),
            dashed: false,
        })
        .collect();
    let (t0, t1) = (
        ticks.first().map_or(0.0, |t| t.t),
        ticks.last().map_or(1.0, |t| t.t),
    );
    let yaw_thr = r.joint_thresholds_rad.first().copied().unwrap_or(0.0)
        / r.joint_limits_rad.first().copied().unwrap_or(1.0);
    plot_series.push(Series {
        name: "limit",
        color: "#000",
        points: vec![(t0, 1.0), (t1, 1.0)],
        dashed: true,
    });
    plot_series.push(Series {
        name: "yaw threshold",
        color: "#888",
        points: vec![(t0, yaw_thr), (t1, yaw_thr)],
        dashed: true,
    });
    html.push_str(&line_plot(
        "|ψ_k| / limit (the six largest joints)",
        "fraction of limit",
        &plot_series,
        &markers,
        x_range,
        900.0,
        240.0,
    ));

    if ticks
        .iter()
        .any(|t| t.truth.as_ref().and_then(|tr| tr.door_angle_rad).is_some())
    {
        html.push_str("<h2>Door</h2>");
        let pts = ticks
            .iter()
            .filter_map(|t| {
                t.truth
                    .as_ref()
                    .and_then(|tr| tr.door_angle_rad)
                    .map(|a| (t.t, a.to_degrees()))
            })
            .collect();
        html.push_str(&line_plot(
            "Door angle (truth)",
            "deg",
            &[Series {
                name: "door",
                color: COLORS[0],
                points: pts,
                dashed: false,
            }],
            &markers,
            x_range,
            900.0,
            200.0,
        ));
    }

    html.push_str(&forces_section(ticks, &markers, x_range));

    html.push_str("<h2>Head and tail</h2>");
    for (label, idx, is_head) in [
        ("head x", 0, true),
        ("head y", 1, true),
        ("head z", 2, true),
        ("tail x", 0, false),
        ("tail y", 1, false),
    ] {
        let get =
            |p: &crate::telemetry::record::Poses| if is_head { p.head[idx] } else { p.tail[idx] };
        let target: Vec<(f64, f64)> = ticks
            .iter()
            .filter_map(|t| {
                if is_head {
                    t.target.head.map(|h| (t.t, h[idx]))
                } else {
                    t.target.tail.map(|h| (t.t, h[idx]))
                }
            })
            .collect();
        let est: Vec<(f64, f64)> = ticks.iter().map(|t| (t.t, get(&t.estimate))).collect();
        let truth: Vec<(f64, f64)> = ticks
            .iter()
            .filter_map(|t| t.truth.as_ref().map(|tr| (t.t, get(&tr.poses))))
            .collect();
        let mut s = vec![Series {
            name: "estimate",
            color: COLORS[0],
            points: est,
            dashed: false,
        }];
        if !target.is_empty() {
            s.push(Series {
                name: "target",
                color: COLORS[1],
                points: target,
                dashed: true,
            });
        }
        if !truth.is_empty() {
            s.push(Series {
                name: "truth",
                color: COLORS[2],
                points: truth,
                dashed: false,
            });
        }
        html.push_str(&line_plot(label, "m", &s, &markers, x_range, 900.0, 180.0));
    }

    html.push_str(&replay_section(tel, &phases));
    html.push_str("</body></html>\n");
    html
}

/// The physics backend's forces (`docs/physics.md`), plotted against time: the hook's pull, the
/// door's push on the body and the floor's total push on the wheels; the largest servo torque
/// against the stall torque; the fastest side slip of a grounded wheel pair. Empty for runs
/// whose truth has no forces (the kinematic simulator, hardware).
fn forces_section(ticks: &[TickRecord], markers: &[Marker], x_range: Option<(f64, f64)>) -> String {
    let forces: Vec<(f64, &crate::telemetry::record::ForceRecord)> = ticks
        .iter()
        .filter_map(|t| t.truth.as_ref()?.forces.as_ref().map(|f| (t.t, f)))
        .collect();
    if forces.is_empty() {
        return String::new();
    }
    let series = |f: &dyn Fn(&crate::telemetry::record::ForceRecord) -> f64| {
        forces.iter().map(|(t, r)| (*t, f(r))).collect::<Vec<_>>()
    };
    let largest = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut html = String::from("<h2>Forces (physics backend)</h2>");
    html.push_str(&line_plot(
        "Hook pull on the knob, door push on the body, floor on the wheels (truth)",
        "N",
        &[
            Series {
                name: "hook pull",
                color: COLORS[0],
                points: series(&|r| r.hook_pull_n),
                dashed: false,
            },
            Series {
                name: "door push",
                color: COLORS[1],
                points: series(&|r| r.door_push_n),
                dashed: false,
            },
            Series {
                name: "wheels' normal force / 10",
                color: COLORS[2],
                points: series(&|r| r.wheel_normal_n.iter().sum::<f64>() / 10.0),
                dashed: true,
            },
        ],
        markers,
        x_range,
        900.0,
        220.0,
    ));
    html.push_str(&line_plot(
        "Largest servo torque (truth)",
        "N·m",
        &[Series {
            name: "largest |τ_k|",
            color: COLORS[3],
            points: series(&|r| largest(&r.joint_torque_n_m)),
            dashed: false,
        }],
        markers,
        x_range,
        900.0,
        180.0,
    ));
    html.push_str(&line_plot(
        "Fastest side slip of a grounded wheel pair (truth)",
        "m/s",
        &[Series {
            name: "slip",
            color: COLORS[4],
            points: series(&|r| largest(&r.wheel_slip_m_s)),
            dashed: false,
        }],
        markers,
        x_range,
        900.0,
        180.0,
    ));
    html
}

fn time_range(ticks: &[TickRecord]) -> Option<(f64, f64)> {
    match (ticks.first(), ticks.last()) {
        (Some(a), Some(b)) if b.t > a.t => Some((a.t, b.t)),
        _ => None,
    }
}

/// Fig. 9(b): the three weighted evaluation functions and the mode raster, as SVG elements.
fn fig9b(tel: &Telemetry, markers: &[Marker], x_range: Option<(f64, f64)>) -> String {
    let mut s = String::new();
    let w = tel.header.w_v;
    for (i, name) in ["V'1 = w1 V1", "V'2 = w2 V2", "V'3 = w3 V3"]
        .iter()
        .enumerate()
    {
        let pts = tel
            .ticks
            .iter()
            .filter(|t| t.controller_is_model())
            .map(|t| (t.t, t.v_weighted[i]))
            .collect();
        let title = format!(
            "{name} (w{} = {})",
            i + 1,
            crate::telemetry::svg::short_num(w[i])
        );
        s.push_str(&line_plot(
            &title,
            name,
            &[Series {
                name,
                color: COLORS[i],
                points: pts,
                dashed: false,
            }],
            markers,
            x_range,
            900.0,
            170.0,
        ));
    }
    let modes: Vec<(f64, String)> = tel.ticks.iter().map(|t| (t.t, t.mode.clone())).collect();
    s.push_str(&mode_raster(&modes, markers, x_range, 900.0, 260.0));
    s
}

/// Fig. 9(b) of a run as one standalone SVG (for the README: `serpens export … --svg-summary`).
pub fn summary_svg(tel: &Telemetry) -> String {
    let phases = phase_markers(&tel.ticks);
    let markers: Vec<Marker> = phases
        .iter()
        .map(|(x, l)| Marker { x: *x, label: l })
        .collect();
    let body = fig9b(tel, &markers, time_range(&tel.ticks));
    let mut out = String::new();
    let mut y = 30.0;
    for part in body.split_inclusive("</svg>") {
        let h = part
            .split("height=\"")
            .nth(1)
            .and_then(|r| r.split('"').next())
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(0.0);
        out.push_str(&part.replacen("<svg ", &format!("<svg y=\"{y}\" "), 1));
        y += h;
    }
    let title = match &tel.summary {
        Some(s) => format!(
            "{}: {} after {:.1} s, mode switches: {}",
            tel.header.mission, s.outcome, s.duration_s, s.mode_switches
        ),
        None => format!("{} (cut short)", tel.header.mission),
    };
    format!(
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="900" height="{y}" viewBox="0 0 900 {y}"><style>text{{font-family:sans-serif}}.title{{font-size:13px;font-weight:bold}}.tick{{font-size:10px}}</style><rect width="900" height="{y}" fill="#fff"/><text x="64" y="20" font-size="15" font-weight="bold">{}</text>{out}</svg>
"##,
        escape(&title)
    )
}

/// Writes [`summary_svg`] of a telemetry file.
pub fn write_summary_svg(telemetry_path: &Path, out: &Path) -> Result<(), TelemetryError> {
    let t = Telemetry::read(telemetry_path)?;
    std::fs::write(out, summary_svg(&t)).map_err(|source| TelemetryError::Io {
        path: out.to_path_buf(),
        source,
    })
}

/// What `serpens report --figures DIR` wrote.
#[derive(Debug)]
pub struct Figures {
    /// `DIR/fig9b.svg`: [`summary_svg`].
    pub svg: PathBuf,
    /// `DIR/fig9b.png`: the same SVG rasterised at `png_scale` pixels per SVG unit.
    pub png: PathBuf,
}

/// Why the figures could not be written.
#[derive(Debug, thiserror::Error)]
pub enum FiguresError {
    #[error(transparent)]
    Telemetry(#[from] TelemetryError),
    #[error(transparent)]
    Raster(#[from] RasterError),
}

/// Writes Fig. 9(b) of a telemetry file into `dir` (created if missing) as `fig9b.svg` and as
/// `fig9b.png` at `png_scale` pixels per SVG unit ([`raster::DEFAULT_SCALE`] for slides).
/// A scale out of [`raster::SCALE_RANGE`] is refused before anything is written.
pub fn write_figures(
    telemetry_path: &Path,
    dir: &Path,
    png_scale: f64,
) -> Result<Figures, FiguresError> {
    raster::check_scale(png_scale)?;
    let t = Telemetry::read(telemetry_path)?;
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| TelemetryError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let svg = summary_svg(&t);
    let figures = Figures {
        svg: dir.join("fig9b.svg"),
        png: dir.join("fig9b.png"),
    };
    std::fs::write(&figures.svg, &svg).map_err(io(&figures.svg))?;
    raster::write_png(&svg, png_scale, &figures.png)?;
    Ok(figures)
}

impl TickRecord {
    fn controller_is_model(&self) -> bool {
        self.controller == "head_pose" || self.controller == "two_point"
    }
}

fn summary_section(tel: &Telemetry) -> String {
    let mut s = String::from("<h2>Summary</h2><table class=\"summary\">");
    let row = |s: &mut String, k: &str, v: String| {
        let _ = write!(s, "<tr><th>{}</th><td>{}</td></tr>", escape(k), escape(&v));
    };
    row(&mut s, "backend", tel.header.backend.clone());
    row(
        &mut s,
        "robot",
        format!(
            "{} (n = {}, n_h = {})",
            tel.header.robot.name, tel.header.robot.n, tel.header.robot.n_h
        ),
    );
    match &tel.summary {
        Some(sum) => {
            row(&mut s, "outcome", format!("{} {}", sum.outcome, sum.reason));
            row(&mut s, "duration", format!("{:.1} s", sum.duration_s));
            for p in &sum.phases {
                row(
                    &mut s,
                    &format!("phase {}", p.name),
                    format!("{:.1} s … {:.1} s ({})", p.start_s, p.end_s, p.exit),
                );
            }
            row(&mut s, "collisions", sum.collisions.to_string());
            row(
                &mut s,
                "largest joint angle",
                format!("{:.1} % of its limit", 100.0 * sum.max_joint_ratio),
            );
            row(
                &mut s,
                "minimum V2 / V3",
                if sum.v_evaluated {
                    format!("{:.4e} / {:.4e}", sum.min_v2, sum.min_v3)
                } else {
                    "not evaluated (no head_pose or two_point phase ran)".into()
                },
            );
            row(&mut s, "mode switches", sum.mode_switches.to_string());
            row(&mut s, "input-limit trips", sum.limit_trips.to_string());
            if let Some(a) = sum.door_max_angle_rad {
                row(
                    &mut s,
                    "largest door angle",
                    format!("{:.1}°", a.to_degrees()),
                );
            }
            if let Some(e) = sum.max_estimate_error_m {
                row(&mut s, "largest head estimate error", format!("{:.3} m", e));
            }
            if let Some(p) = sum.sim_passed {
                let v = if p { "yes" } else { "no" };
                row(
                    &mut s,
                    "through the door, door closed (simulator truth)",
                    v.into(),
                );
            }
        }
        None => row(
            &mut s,
            "outcome",
            "no summary: the run was cut short (telemetry up to the last tick)".into(),
        ),
    }
    s.push_str("</table>");
    s
}

/// What explains the run (the summary's diagnosis: the simulator's truth, then the run's own);
/// empty if nothing.
fn diagnosis_section(tel: &Telemetry) -> String {
    let Some(sum) = tel.summary.as_ref().filter(|s| !s.diagnosis.is_empty()) else {
        return String::new();
    };
    let mut s = String::from("<h2>Diagnosis</h2><ul class=\"diagnosis\">");
    for d in &sum.diagnosis {
        let _ = write!(s, "<li>{}</li>", escape(d));
    }
    s.push_str("</ul>");
    s
}

/// The door description the run used (the door library's `door()`, from the world or the
/// measured door file) and the world's placement error; empty without a door.
fn door_section(tel: &Telemetry) -> String {
    let world = &tel.header.world;
    let Some(d) = &world.door else {
        return String::new();
    };
    let mut s = String::from("<h2>Door</h2><table class=\"summary door\">");
    let row = |s: &mut String, k: &str, v: String| {
        let _ = write!(s, "<tr><th>{}</th><td>{}</td></tr>", escape(k), escape(&v));
    };
    row(
        &mut s,
        "hinge",
        format!("({:.3}, {:.3}) m", d.hinge[0], d.hinge[1]),
    );
    if let Some(x) = &d.described {
        row(
            &mut s,
            "hinge side (seen from outside)",
            x.hinge_side.clone(),
        );
    }
    row(&mut s, "leaf width", format!("{:.3} m", d.width_m));
    row(&mut s, "leaf height", format!("{:.3} m", d.height_m));
    match &d.described {
        Some(x) => {
            row(&mut s, "leaf thickness", format!("{:.3} m", x.thickness_m));
            row(
                &mut s,
                "knob",
                format!(
                    "{:.3} m from the hinge ({:.3} m from the free edge), at {:.3} m, {:.3} m \
                     off the leaf",
                    x.knob_from_hinge_m,
                    d.width_m - x.knob_from_hinge_m,
                    d.knob_height_m,
                    x.knob_standoff_m
                ),
            );
            row(
                &mut s,
                "closing force at the knob",
                format!("{:.2} N", x.closing_force_n),
            );
        }
        None => row(&mut s, "knob height", format!("{:.3} m", d.knob_height_m)),
    }
    if let Some([dx, dy, yaw]) = world.placement_error {
        row(
            &mut s,
            "placement error (simulator truth only)",
            format!("{:+.3} m, {:+.3} m, {:+.2}°", dx, dy, yaw.to_degrees()),
        );
    }
    s.push_str("</table>");
    s
}

/// The world's segments and the door at `angle`, as SVG in top view (x right, y up).
pub(super) fn world_svg(world: &WorldInfo, door_angle: Option<f64>) -> String {
    let mut s = String::new();
    for seg in &world.segments {
        let _ = write!(
            s,
            r##"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="#444" stroke-width="0.02"/>"##,
            seg.a[0], -seg.a[1], seg.b[0], -seg.b[1]
        );
    }
    if let Some(d) = &world.door {
        let a = door_angle.unwrap_or(0.0) * d.opening_sign;
        let (c, sn) = (a.cos(), a.sin());
        let dir = [
            d.closed_direction[0] * c - d.closed_direction[1] * sn,
            d.closed_direction[0] * sn + d.closed_direction[1] * c,
        ];
        let end = [
            d.hinge[0] + d.width_m * dir[0],
            d.hinge[1] + d.width_m * dir[1],
        ];
        let _ = write!(
            s,
            r##"<line class="door" x1="{}" y1="{}" x2="{}" y2="{}" stroke="#8c564b" stroke-width="0.025"/>"##,
            d.hinge[0], -d.hinge[1], end[0], -end[1]
        );
    }
    s
}

pub(super) fn points_attr(body: &[[f64; 3]], side: bool) -> String {
    body.iter()
        .map(|p| {
            if side {
                format!("{:.4},{:.4}", p[0], -p[2])
            } else {
                format!("{:.4},{:.4}", p[0], -p[1])
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

fn extent(tel: &Telemetry) -> (f64, f64, f64, f64) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    let mut add = |x: f64, y: f64| {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    };
    for t in &tel.ticks {
        for p in body_of(t) {
            add(p[0], p[1]);
        }
    }
    for seg in &tel.header.world.segments {
        add(seg.a[0], seg.a[1]);
        add(seg.b[0], seg.b[1]);
    }
    if !x0.is_finite() {
        return (-1.0, 1.0, -1.0, 1.0);
    }
    (x0 - 0.2, x1 + 0.2, y0 - 0.2, y1 + 0.2)
}

/// A metre grid over the view box `[x0, x0 + w] × [y0, y0 + h]` (SVG units, y down), with
/// labels `x` and `axis` (the vertical axis' name, its values are −SVG y).
pub(super) fn grid_svg(x0: f64, y0: f64, w: f64, h: f64, px_per_m: f64, axis: &str) -> String {
    let mut s = String::new();
    let font = 10.0 / px_per_m;
    let (xs, dx) = crate::telemetry::svg::nice_ticks(x0, x0 + w, 6);
    let (ys, dy) = crate::telemetry::svg::nice_ticks(-(y0 + h), -y0, 6);
    let dec = dx.max(dy);
    for x in xs {
        let _ = write!(
            s,
            r##"<line x1="{x:.3}" x2="{x:.3}" y1="{y0:.3}" y2="{:.3}" stroke="#eee" stroke-width="{:.4}"/><text x="{:.3}" y="{:.3}" font-size="{font:.4}" fill="#888">{x:.dec$}</text>"##,
            y0 + h,
            1.0 / px_per_m,
            x + 2.0 / px_per_m,
            y0 + h - 3.0 / px_per_m
        );
    }
    for y in ys {
        let _ = write!(
            s,
            r##"<line x1="{x0:.3}" x2="{:.3}" y1="{:.3}" y2="{:.3}" stroke="#eee" stroke-width="{:.4}"/><text x="{:.3}" y="{:.3}" font-size="{font:.4}" fill="#888">{y:.dec$}</text>"##,
            x0 + w,
            -y,
            -y,
            1.0 / px_per_m,
            x0 + 2.0 / px_per_m,
            -y - 2.0 / px_per_m
        );
    }
    let _ = write!(
        s,
        r##"<text x="{:.3}" y="{:.3}" font-size="{font:.4}" fill="#555" text-anchor="end">x (m) →</text><text x="{:.3}" y="{:.3}" font-size="{font:.4}" fill="#555">↑ {axis} (m)</text>"##,
        x0 + w - 4.0 / px_per_m,
        y0 + h - 14.0 / px_per_m,
        x0 + 4.0 / px_per_m,
        y0 + 12.0 / px_per_m
    );
    s
}

/// `G`/`L` per wheel: on the ground in the truth (simulation), otherwise the commanded mode.
fn wheel_states(t: &TickRecord) -> String {
    match &t.truth {
        Some(tr) if !tr.grounded.is_empty() => tr
            .grounded
            .iter()
            .map(|g| if *g { 'G' } else { 'L' })
            .collect(),
        _ => t.mode.clone(),
    }
}

fn replay_section(tel: &Telemetry, phases: &[(f64, String)]) -> String {
    let (x0, x1, y0, y1) = extent(tel);
    let (w, h) = (x1 - x0, y1 - y0);
    // One scale for both views (equal aspect, x aligned), the larger side 600 px.
    let px_per_m = 600.0 / w.max(h);
    let top_box = format!("{x0:.3} {:.3} {w:.3} {h:.3}", -y1);
    let side_box = format!("{x0:.3} -0.7 {w:.3} 0.8");
    let mut s = String::from("<h2>Replay (Fig. 9(a))</h2>");
    s.push_str("<p class=\"note\">Top view (x, y) and side view (x, z), equal scale; blue: the body (truth in simulation, otherwise the estimate), dark dot: the head tip, circles: the wheels (red on the ground, white lifted; truth in simulation, else the commanded mode), dashed orange: the head target.</p>");
    let stride = tel.ticks.len().div_ceil(MAX_REPLAY_FRAMES).max(1);
    let frames: Vec<serde_json::Value> = tel
        .ticks
        .iter()
        .step_by(stride)
        .map(|t| {
            serde_json::json!({
                "t": t.t,
                "phase": t.phase,
                "mode": t.mode,
                "top": points_attr(body_of(t), false),
                "side": points_attr(body_of(t), true),
                "door": t.truth.as_ref().and_then(|tr| tr.door_angle_rad),
                "wheels": wheel_states(t),
            })
        })
        .collect();
    let target_path: Vec<[f64; 3]> = tel
        .ticks
        .iter()
        .filter_map(|t| t.target.head.map(|p| [p[0], p[1], p[2]]))
        .collect();
    let door = serde_json::to_string(&tel.header.world.door).unwrap_or_else(|_| "null".into());
    let data = serde_json::to_string(&frames).unwrap_or_else(|_| "[]".into());
    let first = tel.ticks.first();
    let head = first
        .and_then(|t| body_of(t).first().copied())
        .unwrap_or_default();
    let _ = write!(
        s,
        r##"<div id="replay"><div><button id="play">play</button> <input id="slider" type="range" min="0" max="{}" value="0" step="1" style="width:600px"> <span id="clock"></span></div>
<svg id="top" xmlns="http://www.w3.org/2000/svg" width="{:.0}" height="{:.0}" viewBox="{top_box}">{}{}<polyline fill="none" stroke="#ff7f0e" stroke-width="{:.4}" stroke-dasharray="{:.4}" points="{}"/><polyline id="body-top" fill="none" stroke="#1f77b4" stroke-width="0.05" stroke-linejoin="round" points="{}"/><circle id="head-top" r="0.035" fill="#1f3f77" cx="{:.4}" cy="{:.4}"/></svg>
<svg id="side" xmlns="http://www.w3.org/2000/svg" width="{:.0}" height="{:.0}" viewBox="{side_box}">{}<line x1="{x0}" x2="{x1}" y1="0" y2="0" stroke="#444" stroke-width="0.01"/><polyline id="body-side" fill="none" stroke="#1f77b4" stroke-width="0.03" points="{}"/></svg></div>"##,
        frames.len().saturating_sub(1),
        w * px_per_m,
        h * px_per_m,
        grid_svg(x0, -y1, w, h, px_per_m, "y"),
        world_svg(
            &tel.header.world,
            first.and_then(|t| t.truth.as_ref().and_then(|tr| tr.door_angle_rad))
        ),
        1.5 / px_per_m,
        4.0 / px_per_m,
        points_attr(&target_path, false),
        first
            .map(|t| points_attr(body_of(t), false))
            .unwrap_or_default(),
        head[0],
        -head[1],
        w * px_per_m,
        0.8 * px_per_m,
        grid_svg(x0, -0.7, w, 0.8, px_per_m, "z"),
        first
            .map(|t| points_attr(body_of(t), true))
            .unwrap_or_default(),
    );
    let _ = write!(
        s,
        "<script>const FRAMES={data};const DOOR={door};{REPLAY_JS}</script>"
    );
    s.push_str(&super::snapshots::snapshots_section(tel, phases));
    s
}

const STYLE: &str = "body{font-family:sans-serif;margin:24px;max-width:1000px}.note{font-size:13px;color:#555}\
#selftest{font-size:12px;color:#555}svg.plot{display:block;margin:8px 0}\
.title{font-size:13px;font-weight:bold}.tick{font-size:10px}table.summary th{text-align:left;padding-right:16px}\
.snaps{display:flex;flex-wrap:wrap;gap:8px}#replay svg{border:1px solid #ccc;margin:4px 0;display:block}";

const REPLAY_JS: &str = r#"
(function(){
  const slider=document.getElementById('slider'), clock=document.getElementById('clock'),
        top=document.getElementById('body-top'), side=document.getElementById('body-side'),
        door=document.querySelector('#top .door'), play=document.getElementById('play'),
        head=document.getElementById('head-top'), topSvg=document.getElementById('top');
  // Wheel pair i sits at body point 2i (docs/model.md); red on the ground, white lifted.
  const wheels=[];
  for(let i=0;i<(FRAMES.length?FRAMES[0].wheels.length:0);i++){
    const c=document.createElementNS('http://www.w3.org/2000/svg','circle');
    c.setAttribute('r','0.03'); c.setAttribute('stroke','#d62728'); c.setAttribute('stroke-width','0.012');
    topSvg.appendChild(c); wheels.push(c);
  }
  function draw(i){
    const f=FRAMES[i]; if(!f) return;
    top.setAttribute('points', f.top); side.setAttribute('points', f.side);
    const pts=f.top.split(' '), hp=pts[0].split(','); head.setAttribute('cx', hp[0]); head.setAttribute('cy', hp[1]);
    wheels.forEach((c,i)=>{ const p=(pts[2*(i+1)]||'').split(',');
      c.setAttribute('cx', p[0]); c.setAttribute('cy', p[1]); c.setAttribute('fill', f.wheels[i]==='G'?'#d62728':'#fff'); });
    clock.textContent = f.t.toFixed(1)+' s · '+f.phase+' · '+f.mode;
    if(door && DOOR && f.door!==null){
      const a=f.door*DOOR.opening_sign, c=Math.cos(a), s=Math.sin(a);
      const dx=DOOR.closed_direction[0]*c-DOOR.closed_direction[1]*s, dy=DOOR.closed_direction[0]*s+DOOR.closed_direction[1]*c;
      door.setAttribute('x2', DOOR.hinge[0]+DOOR.width_m*dx); door.setAttribute('y2', -(DOOR.hinge[1]+DOOR.width_m*dy));
    }
  }
  let timer=null;
  slider.addEventListener('input', ()=>draw(+slider.value));
  play.addEventListener('click', ()=>{
    if(timer){clearInterval(timer); timer=null; play.textContent='play'; return;}
    play.textContent='pause';
    timer=setInterval(()=>{ let i=+slider.value+1; if(i>=FRAMES.length){i=0;} slider.value=i; draw(i); }, 50);
  });
  draw(0);
  // Self-test (`report.html#selftest`, used by tests/report_browser.rs): move the slider to the
  // end and check that the plots are drawn and the robot moved; the result goes into #selftest.
  if(location.hash==='#selftest'){
    const plots=[...document.querySelectorAll('svg.plot')];
    const drawn=plots.filter(p=>[...p.querySelectorAll('polyline,rect')].some(e=>(e.getAttribute('points')||'').length>0||e.getAttribute('fill')==='#d62728')).length;
    const before=top.getAttribute('points'), beforeSide=side.getAttribute('points');
    slider.value=String(FRAMES.length-1); slider.dispatchEvent(new Event('input'));
    const after=top.getAttribute('points'), afterSide=side.getAttribute('points');
    const moved=before!==after && beforeSide!==afterSide && after.length>0;
    const problems=[];
    if(plots.length===0||drawn!==plots.length) problems.push('plots drawn '+drawn+' of '+plots.length);
    if(!before) problems.push('replay not drawn');
    if(!moved) problems.push('slider did not move the robot');
    if(!clock.textContent) problems.push('clock empty');
    selftestReport(problems.length?'fail '+problems.join('; '):'ok plots='+plots.length+' frames='+FRAMES.length+' clock='+clock.textContent);
  }
})();
"#;

/// Runs first: records uncaught script errors into `#selftest`, so a headless browser's dumped
/// DOM shows them.
pub(crate) const ERROR_JS: &str = r#"
window.selftestReport=function(text){
  let pre=document.getElementById('selftest');
  if(!pre){pre=document.createElement('pre'); pre.id='selftest'; (document.body||document.documentElement).appendChild(pre);}
  if(pre.textContent.startsWith('error')) return;
  pre.textContent=text;
};
window.onerror=function(msg,src,line,col){ window.selftestReport('error '+msg+' (line '+line+':'+col+')'); };
"#;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::telemetry::record::{ForceRecord, TruthRecord};

    /// The `points` of every polyline in `svg`, in order, as pixel pairs.
    fn polylines(svg: &str) -> Vec<Vec<(f64, f64)>> {
        svg.split("<polyline")
            .skip(1)
            .map(|p| {
                let start = p.find("points=\"").expect("points") + 8;
                let end = start + p[start..].find('"').expect("closing quote");
                p[start..end]
                    .split(' ')
                    .map(|xy| {
                        let (x, y) = xy.split_once(',').expect("x,y");
                        (x.parse().expect("x"), y.parse().expect("y"))
                    })
                    .collect()
            })
            .collect()
    }

    /// `values` drawn as `pixels` on one linear axis: the pixel heights are `a − b·v` with
    /// `b > 0`, and time runs left to right. Returns `(a, b)`, fitted through the smallest and
    /// the largest value. The plot rounds every pixel to 0.1, so each is within 0.05 of its
    /// exact place and the line through two of them predicts the others within 0.15.
    fn on_a_linear_axis(values: &[f64], pixels: &[(f64, f64)]) -> (f64, f64) {
        assert_eq!(values.len(), pixels.len());
        assert!(pixels.windows(2).all(|w| w[1].0 > w[0].0), "{pixels:?}");
        let by_value = |a: &usize, b: &usize| values[*a].total_cmp(&values[*b]);
        let lo = (0..values.len()).min_by(by_value).expect("values");
        let hi = (0..values.len()).max_by(by_value).expect("values");
        let b = (pixels[lo].1 - pixels[hi].1) / (values[hi] - values[lo]);
        let a = pixels[lo].1 + b * values[lo];
        assert!(b > 0.0, "larger values are drawn higher: {b}");
        on_the_axis(values, pixels, (a, b));
        (a, b)
    }

    /// Every pixel within 0.15 of `a − b·v` (values inside the range the axis was fitted on).
    fn on_the_axis(values: &[f64], pixels: &[(f64, f64)], (a, b): (f64, f64)) {
        for (v, (_, py)) in values.iter().zip(pixels) {
            assert!(
                (a - b * v - py).abs() <= 0.15 + 1e-9,
                "{v} at {py}, expected {}",
                a - b * v
            );
        }
    }

    #[test]
    fn the_force_plots_draw_the_forces_of_the_truth() {
        let hook = [1.0, 3.0, 2.0, 5.0, 4.0, 0.5];
        let door = [0.0, 0.5, 2.5, 1.0, 3.5, 2.0];
        let ticks: Vec<TickRecord> = (0..hook.len())
            .map(|i| {
                let f = i as f64;
                TickRecord {
                    t: 0.1 * f,
                    truth: Some(TruthRecord {
                        forces: Some(ForceRecord {
                            hook_pull_n: hook[i],
                            door_push_n: door[i],
                            wheel_normal_n: vec![10.0 + f, 10.0, 10.0 - 2.0 * f],
                            wheel_slip_m_s: vec![0.01 * f, -0.02 * (5.0 - f), 0.0],
                            joint_torque_n_m: vec![1.0, -(2.0 + f), 0.5 * f],
                        }),
                        ..TruthRecord::default()
                    }),
                    ..TickRecord::default()
                }
            })
            .collect();
        let html = forces_section(&ticks, &[], None);
        for name in [
            "hook pull",
            "door push",
            "wheels' normal force / 10",
            "largest |τ_k|",
            "slip",
        ] {
            assert!(html.contains(&format!(">{}<", escape(name))), "{name}");
        }
        let lines = polylines(&html);
        assert_eq!(
            lines.len(),
            5,
            "three series in the force plot, one each in the others"
        );
        let floor: Vec<f64> = (0..6).map(|i| (30.0 - i as f64) / 10.0).collect();
        let torque: Vec<f64> = (0..6).map(|i| 2.0 + i as f64).collect();
        let slip: Vec<f64> = (0..6)
            .map(|i| f64::max(0.01 * i as f64, 0.02 * (5.0 - i as f64)))
            .collect();
        // The three forces share one axis (the door's and the floor's values lie within the
        // hook's range, 0.5–5 N).
        let axis = on_a_linear_axis(&hook, &lines[0]);
        on_the_axis(&door[1..], &lines[1][1..], axis);
        on_the_axis(&floor, &lines[2], axis);
        on_a_linear_axis(&door, &lines[1]);
        on_a_linear_axis(&torque, &lines[3]);
        on_a_linear_axis(&slip, &lines[4]);
        // Without forces in the truth there is no section.
        let mut kinematic = ticks.clone();
        for t in &mut kinematic {
            t.truth = Some(TruthRecord::default());
        }
        assert_eq!(forces_section(&kinematic, &[], None), "");
    }
}
