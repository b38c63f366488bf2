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

/// Tick positions at 1, 2 or 5 × 10^k covering `[lo, hi]` with about `target` ticks, and the
/// number of decimals their labels need.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, usize) {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return (vec![lo], 3);
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    let ticks = (first..=last).map(|i| i as f64 * step).collect();
    let decimals = if step >= 1.0 {
        0
    } else {
        (-step.log10().floor()) as usize
    };
    (ticks, decimals)
}

/// A number for a label: plain in 1e-3..1e5, otherwise in exponent notation.
pub fn short_num(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else {
        format!("{v}")
    }
}

fn tick_label(v: f64, decimals: usize) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else {
        let v = if v == 0.0 { 0.0 } else { v }; // no "-0"
        format!("{v:.decimals$}")
    }
}

/// Width a marker label takes (px): the tick font's average character width, and a gap.
fn label_width_px(label: &str) -> f64 {
    6.5 * label.chars().count() as f64 + 6.0
}

/// The row of each label (0 = top) so that no two labels of one row overlap: a label drawn at
/// `x + 3` goes into the first row whose last label ends left of it, or a new row.
fn label_rows(xs: &[f64], widths: &[f64]) -> Vec<usize> {
    let mut row_ends: Vec<f64> = Vec::new();
    xs.iter()
        .zip(widths)
        .map(|(&x, &w)| {
            let left = x + 3.0;
            let row = match row_ends.iter().position(|&end| end <= left) {
                Some(r) => r,
                None => {
                    row_ends.push(f64::NEG_INFINITY);
                    row_ends.len() - 1
                }
            };
            row_ends[row] = left + w;
            row
        })
        .collect()
}

/// Phase markers: dashed lines with labels, in rows so that neighbours do not overlap.
fn markers_svg(s: &mut String, markers: &[Marker], sx: &dyn Fn(f64) -> f64, mt: f64, ph: f64) {
    let xs: Vec<f64> = markers.iter().map(|m| sx(m.x)).collect();
    let widths: Vec<f64> = markers.iter().map(|m| label_width_px(m.label)).collect();
    let rows = label_rows(&xs, &widths);
    for ((m, px), row) in markers.iter().zip(&xs).zip(rows) {
        let _ = write!(
            s,
            r##"<line x1="{px:.1}" x2="{px:.1}" y1="{mt}" y2="{}" stroke="#666" stroke-dasharray="3,3"/>"##,
            mt + ph
        );
        let _ = write!(
            s,
            r##"<text x="{:.1}" y="{}" class="tick" fill="#444">{}</text>"##,
            px + 3.0,
            mt + 10.0 + 11.0 * row as f64,
            escape(m.label)
        );
    }
}

/// The time axis: ticks, labels and the `t (s)` title.
fn time_axis(s: &mut String, x0: f64, x1: f64, sx: &dyn Fn(f64) -> f64, ml: f64, pw: f64, y: f64) {
    let (ticks, dec) = nice_ticks(x0, x1, 8);
    for x in ticks {
        let px = sx(x);
        let _ = write!(
            s,
            r##"<line x1="{px:.1}" x2="{px:.1}" y1="{y}" y2="{}" stroke="#999"/><text x="{px:.1}" y="{}" class="tick" text-anchor="middle">{}</text>"##,
            y + 4.0,
            y + 15.0,
            tick_label(x, dec)
        );
    }
    let _ = write!(
        s,
        r#"<text x="{:.1}" y="{}" class="tick" text-anchor="middle">t (s)</text>"#,
        ml + pw / 2.0,
        y + 28.0
    );
}

/// A line plot with axes, ticks, legend and markers; `x_range` fixes the time axis (so plots
/// of one run line up), otherwise it spans the data.
#[allow(clippy::too_many_arguments)]
pub fn line_plot(
    title: &str,
    y_label: &str,
    series: &[Series],
    markers: &[Marker],
    x_range: Option<(f64, f64)>,
    width: f64,
    height: f64,
) -> String {
    let (ml, mr, mt, mb) = (64.0, 130.0, 24.0, 40.0);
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
    let (x0, x1) = match x_range {
        Some((a, b)) if a.is_finite() && b > a => (a, b),
        _ if x0.is_finite() => (x0, x1.max(x0 + 1e-9)),
        _ => (0.0, 1.0),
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
    let (yticks, ydec) = nice_ticks(y0, y1, 5);
    for y in yticks {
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
            tick_label(y, ydec)
        );
    }
    time_axis(&mut s, x0, x1, &sx, ml, pw, mt + ph);
    let _ = write!(
        s,
        r#"<text x="12" y="{:.1}" class="tick" transform="rotate(-90 12 {:.1})" text-anchor="middle">{}</text>"#,
        mt + ph / 2.0,
        mt + ph / 2.0,
        escape(y_label)
    );
    markers_svg(&mut s, markers, &sx, mt, ph);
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

/// Mode raster of Fig. 9(b): wheel number (1 = head) × time, grounded red, lifted white.
/// Consecutive ticks with the same state are drawn as one rectangle.
pub fn mode_raster(
    modes: &[(f64, String)],
    markers: &[Marker],
    x_range: Option<(f64, f64)>,
    width: f64,
    height: f64,
) -> String {
    let (ml, mr, mt, mb) = (64.0, 130.0, 24.0, 40.0);
    let pw = width - ml - mr;
    let ph = height - mt - mb;
    let n = modes.first().map_or(0, |(_, m)| m.len()).max(1);
    let (t0, t1) = match x_range {
        Some((a, b)) if a.is_finite() && b > a => (a, b),
        _ => {
            let t0 = modes.first().map_or(0.0, |m| m.0);
            (t0, modes.last().map_or(1.0, |m| m.0).max(t0 + 1e-9))
        }
    };
    let sx = |t: f64| ml + (t - t0) / (t1 - t0) * pw;
    let cell_h = ph / n as f64;
    let end_of = |i: usize| {
        modes.get(i + 1).map_or_else(
            || modes[i].0 + (t1 - t0) / modes.len().max(1) as f64,
            |m| m.0,
        )
    };
    let mut s = String::new();
    let _ = write!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" class="plot" width="{width}" height="{height}" viewBox="0 0 {width} {height}">"#
    );
    let _ = write!(
        s,
        r#"<text x="{ml}" y="16" class="title">Mode σ: state of each wheel</text>"#
    );
    for k in 0..n {
        let grounded = |i: usize| modes[i].1.as_bytes().get(k) == Some(&b'G');
        let mut i = 0;
        while i < modes.len() {
            if !grounded(i) {
                i += 1;
                continue;
            }
            let start = i;
            while i + 1 < modes.len() && grounded(i + 1) {
                i += 1;
            }
            let (x, x_end) = (sx(modes[start].0), sx(end_of(i)).min(ml + pw));
            let _ = write!(
                s,
                r##"<rect x="{x:.1}" y="{:.1}" width="{:.1}" height="{:.2}" fill="#d62728"/>"##,
                mt + k as f64 * cell_h + 0.5,
                (x_end - x).max(0.5),
                (cell_h - 1.0).max(0.5)
            );
            i += 1;
        }
        if n <= 20 || (k + 1) % 5 == 0 || k == 0 {
            let _ = write!(
                s,
                r#"<text x="{}" y="{:.1}" class="tick" text-anchor="end">{}</text>"#,
                ml - 4.0,
                mt + (k as f64 + 0.75) * cell_h,
                k + 1
            );
        }
    }
    let _ = write!(
        s,
        r##"<rect x="{ml}" y="{mt}" width="{pw}" height="{ph}" fill="none" stroke="#999"/>"##
    );
    let _ = write!(
        s,
        r#"<text x="22" y="{:.1}" class="tick" transform="rotate(-90 22 {:.1})" text-anchor="middle">wheel (1 = head)</text>"#,
        mt + ph / 2.0,
        mt + ph / 2.0
    );
    markers_svg(&mut s, markers, &sx, mt, ph);
    time_axis(&mut s, t0, t1, &sx, ml, pw, mt + ph);
    let lx = ml + pw + 8.0;
    let _ = write!(
        s,
        r##"<rect x="{lx}" y="{}" width="20" height="10" fill="#d62728"/><text x="{}" y="{}" class="tick">grounded</text><rect x="{lx}" y="{}" width="20" height="10" fill="#fff" stroke="#999"/><text x="{}" y="{}" class="tick">lifted</text>"##,
        mt + 4.0,
        lx + 24.0,
        mt + 13.0,
        mt + 20.0,
        lx + 24.0,
        mt + 29.0
    );
    s.push_str("</svg>");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Phase labels close together (a short phase between long names) never share a row where
    /// their extents overlap, and a label far from the others goes back to the top row.
    #[test]
    fn phase_labels_do_not_overlap() {
        let labels = [
            "approach_the_door",
            "hook",
            "pull_open_the_door",
            "tail_in",
            "x",
        ];
        let xs = [100.0, 110.0, 125.0, 300.0, 900.0];
        let widths: Vec<f64> = labels.iter().map(|l| label_width_px(l)).collect();
        let rows = label_rows(&xs, &widths);
        for i in 0..labels.len() {
            for j in i + 1..labels.len() {
                let (a0, a1) = (xs[i] + 3.0, xs[i] + 3.0 + widths[i]);
                let (b0, b1) = (xs[j] + 3.0, xs[j] + 3.0 + widths[j]);
                let overlap = a0 < b1 && b0 < a1;
                assert!(
                    !(overlap && rows[i] == rows[j]),
                    "{} and {} overlap in row {}",
                    labels[i],
                    labels[j],
                    rows[i]
                );
            }
        }
        assert_eq!(rows[0], 0);
        assert_eq!(
            rows[3], 0,
            "a label past the others goes to the top row: {rows:?}"
        );
        assert_eq!(rows[4], 0, "{rows:?}");
    }

    #[test]
    fn nice_ticks_are_round() {
        assert_eq!(
            nice_ticks(0.5, 21.4, 8),
            ((1..=4).map(|i| 5.0 * i as f64).collect(), 0)
        );
        let (t, d) = nice_ticks(0.0523, 0.0551, 5);
        assert_eq!(d, 3);
        assert_eq!(t.len(), 3);
        approx::assert_relative_eq!(t[0], 0.053, epsilon = 1e-12);
        assert_eq!(tick_label(-0.0, 1), "0.0");
        assert_eq!(tick_label(3.0e8, 0), "3.0e8");
    }
}
