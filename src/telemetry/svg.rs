//! Small SVG plots written directly (no fonts or system libraries needed).

use std::fmt::Write;

/// One line of a plot.
pub struct Series<'a> {
    pub name: &'a str,
    pub color: &'a str,
    pub points: Vec<(f64, f64)>,
    pub dashed: bool,
}

/// A vertical marker (phase boundary) with a label.
pub struct Marker<'a> {
    pub x: f64,
    pub label: &'a str,
}

/// Escapes text for SVG/HTML.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn nice_range(lo: f64, hi: f64) -> (f64, f64) {
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    if (hi - lo).abs() < 1e-12 {
        let pad = if lo.abs() > 0.0 { lo.abs() * 0.1 } else { 1.0 };
        return (lo - pad, hi + pad);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// A line plot with axes, ticks, legend and markers.
pub fn line_plot(
    title: &str,
    y_label: &str,
    series: &[Series],
    markers: &[Marker],
    width: f64,
    height: f64,
) -> String {
    let (ml, mr, mt, mb) = (60.0, 120.0, 24.0, 32.0);
    let pw = width - ml - mr;
    let ph = height - mt - mb;
    let all = series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|(x, y)| x.is_finite() && y.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let (x0, x1) = if x0.is_finite() {
        (x0, x1.max(x0 + 1e-9))
    } else {
        (0.0, 1.0)
    };
    let (y0, y1) = nice_range(y0, y1);
    let sx = |x: f64| ml + (x - x0) / (x1 - x0) * pw;
    let sy = |y: f64| mt + (1.0 - (y - y0) / (y1 - y0)) * ph;
    let mut s = String::new();
    let _ = write!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" class="plot" width="{width}" height="{height}" viewBox="0 0 {width} {height}">"#
    );
    let _ = write!(
        s,
        r#"<text x="{ml}" y="16" class="title">{}</text>"#,
        escape(title)
    );
    let _ = write!(
        s,
        r##"<rect x="{ml}" y="{mt}" width="{pw}" height="{ph}" fill="none" stroke="#999"/>"##
    );
    for i in 0..=4 {
        let y = y0 + (y1 - y0) * i as f64 / 4.0;
        let py = sy(y);
        let _ = write!(
            s,
            r##"<line x1="{ml}" x2="{}" y1="{py:.1}" y2="{py:.1}" stroke="#eee"/>"##,
            ml + pw
        );
        let _ = write!(
            s,
            r#"<text x="{}" y="{:.1}" class="tick" text-anchor="end">{}</text>"#,
            ml - 4.0,
            py + 4.0,
            fmt_num(y)
        );
        let x = x0 + (x1 - x0) * i as f64 / 4.0;
        let _ = write!(
            s,
            r#"<text x="{:.1}" y="{}" class="tick" text-anchor="middle">{}</text>"#,
            sx(x),
            mt + ph + 14.0,
            fmt_num(x)
        );
    }
    let _ = write!(
        s,
        r#"<text x="{:.1}" y="{}" class="tick" text-anchor="middle">t (s)</text>"#,
        ml + pw / 2.0,
        height - 4.0
    );
    let _ = write!(
        s,
        r#"<text x="12" y="{:.1}" class="tick" transform="rotate(-90 12 {:.1})" text-anchor="middle">{}</text>"#,
        mt + ph / 2.0,
        mt + ph / 2.0,
        escape(y_label)
    );
    for m in markers {
        let px = sx(m.x);
        let _ = write!(
            s,
            r##"<line x1="{px:.1}" x2="{px:.1}" y1="{mt}" y2="{}" stroke="#aaa" stroke-dasharray="3,3"/>"##,
            mt + ph
        );
        let _ = write!(
            s,
            r#"<text x="{:.1}" y="{}" class="tick">{}</text>"#,
            px + 2.0,
            mt + 10.0,
            escape(m.label)
        );
    }
    for (i, se) in series.iter().enumerate() {
        let pts: Vec<String> = se
            .points
            .iter()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|&(x, y)| format!("{:.1},{:.1}", sx(x), sy(y)))
            .collect();
        let dash = if se.dashed {
            r#" stroke-dasharray="5,3""#
        } else {
            ""
        };
        let _ = write!(
            s,
            r#"<polyline fill="none" stroke="{}" stroke-width="1.5"{dash} points="{}"/>"#,
            se.color,
            pts.join(" ")
        );
        let ly = mt + 12.0 + 16.0 * i as f64;
        let _ = write!(
            s,
            r#"<line x1="{}" x2="{}" y1="{ly}" y2="{ly}" stroke="{}" stroke-width="2"{dash}/>"#,
            ml + pw + 8.0,
            ml + pw + 28.0,
            se.color
        );
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" class="tick">{}</text>"#,
            ml + pw + 32.0,
            ly + 4.0,
            escape(se.name)
        );
    }
    s.push_str("</svg>");
    s
}

/// Mode raster of Fig. 9(b): wheel number × time, grounded red, lifted white.
pub fn mode_raster(modes: &[(f64, String)], markers: &[Marker], width: f64, height: f64) -> String {
    let (ml, mr, mt, mb) = (60.0, 120.0, 24.0, 32.0);
    let pw = width - ml - mr;
    let ph = height - mt - mb;
    let n = modes.first().map_or(0, |(_, m)| m.len()).max(1);
    let t0 = modes.first().map_or(0.0, |m| m.0);
    let t1 = modes.last().map_or(1.0, |m| m.0).max(t0 + 1e-9);
    let sx = |t: f64| ml + (t - t0) / (t1 - t0) * pw;
    let cell_h = ph / n as f64;
    let mut s = String::new();
    let _ = write!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" class="plot" width="{width}" height="{height}" viewBox="0 0 {width} {height}">"#
    );
    let _ = write!(
        s,
        r#"<text x="{ml}" y="16" class="title">Wheel state (red: grounded, white: lifted)</text>"#
    );
    for (i, (t, mode)) in modes.iter().enumerate() {
        let next = modes
            .get(i + 1)
            .map_or(*t + (t1 - t0) / modes.len().max(1) as f64, |m| m.0);
        let (x, w) = (sx(*t), (sx(next) - sx(*t)).max(0.5));
        for (k, c) in mode.chars().enumerate() {
            if c == 'G' {
                let _ = write!(
                    s,
                    r##"<rect x="{x:.1}" y="{:.1}" width="{w:.2}" height="{:.2}" fill="#d62728"/>"##,
                    mt + k as f64 * cell_h,
                    cell_h
                );
            }
        }
    }
    for k in 0..n {
        let _ = write!(
            s,
            r#"<text x="{}" y="{:.1}" class="tick" text-anchor="end">{}</text>"#,
            ml - 4.0,
            mt + (k as f64 + 0.75) * cell_h,
            k + 1
        );
    }
    let _ = write!(
        s,
        r##"<rect x="{ml}" y="{mt}" width="{pw}" height="{ph}" fill="none" stroke="#999"/>"##
    );
    for m in markers {
        let px = sx(m.x);
        let _ = write!(
            s,
            r##"<line x1="{px:.1}" x2="{px:.1}" y1="{mt}" y2="{}" stroke="#333" stroke-dasharray="3,3"/>"##,
            mt + ph
        );
    }
    let _ = write!(
        s,
        r#"<text x="{:.1}" y="{}" class="tick" text-anchor="middle">t (s), {:.1} … {:.1}</text>"#,
        ml + pw / 2.0,
        height - 8.0,
        t0,
        t1
    );
    s.push_str("</svg>");
    s
}

fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-2..1e4).contains(&a) {
        format!("{v:.2e}")
    } else {
        format!("{v:.3}")
    }
}
