//! `serpens report --figures DIR`: Fig. 9(b) as an SVG and as a PNG. The PNG is decoded here
//! (the `png` crate) and checked against the SVG it was drawn from: its size is the SVG's times
//! the scale, each plotted curve's pixels sit where the SVG's polyline says and nowhere else,
//! the mode raster's grounded cells are red, and the title's text is drawn.

use crate::common;
use common::{root, text};

use std::path::Path;
use std::process::Command;

/// A run of `head_circle` cut at 3 s: the settle phase, then the model-based circle phase
/// whose evaluation functions Fig. 9(b) plots.
fn telemetry(out: &Path) -> std::path::PathBuf {
    let o = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .current_dir(root())
        .args([
            "run",
            "missions/head_circle.yaml",
            "--time-limit-s",
            "3",
            "--out",
        ])
        .arg(out)
        .output()
        .expect("serpens runs");
    let tel = out.join("telemetry.jsonl");
    assert!(tel.is_file(), "{}", text(&o));
    tel
}

/// The RGBA pixels of a PNG file, with its width and height.
fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::fs::File::open(path).expect("the PNG opens");
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size().expect("a size")];
    let info = reader.next_frame(&mut buf).expect("one frame");
    assert_eq!(info.color_type, png::ColorType::Rgba, "{info:?}");
    assert_eq!(info.bit_depth, png::BitDepth::Eight, "{info:?}");
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn attr(tag: &str, name: &str) -> Option<String> {
    let key = format!(" {name}=\"");
    let rest = &tag[tag.find(&key)? + key.len()..];
    Some(rest[..rest.find('"')?].to_string())
}

fn hex(c: &str) -> [u8; 3] {
    let v = |i: usize| u8::from_str_radix(&c[1 + 2 * i..3 + 2 * i], 16).expect("a colour");
    [v(0), v(1), v(2)]
}

/// One curve of the SVG: its colour and its points in the outer figure's units.
struct Curve {
    color: [u8; 3],
    points: Vec<(f64, f64)>,
}

/// The polylines of each panel (`<svg y="…">`) of the figure, moved by the panel's offset, and
/// the grounded cells of the mode raster (centres, outer units).
fn curves_and_cells(svg: &str) -> (Vec<Curve>, Vec<(f64, f64)>) {
    let mut curves = Vec::new();
    let mut cells = Vec::new();
    for panel in svg.split("<svg y=\"").skip(1) {
        let y0: f64 = panel[..panel.find('"').unwrap()].parse().unwrap();
        for tag in panel.split('<').filter(|t| t.starts_with("polyline ")) {
            let points = attr(tag, "points")
                .unwrap()
                .split_whitespace()
                .map(|p| {
                    let (x, y) = p.split_once(',').unwrap();
                    (x.parse::<f64>().unwrap(), y0 + y.parse::<f64>().unwrap())
                })
                .collect();
            curves.push(Curve {
                color: hex(&attr(tag, "stroke").unwrap()),
                points,
            });
        }
        for tag in panel
            .split('<')
            .filter(|t| t.starts_with("rect ") && t.contains("fill=\"#d62728\""))
        {
            let f = |n: &str| attr(tag, n).unwrap().parse::<f64>().unwrap();
            if f("width") >= 2.0 && f("height") >= 2.0 && f("x") > 64.0 {
                cells.push((f("x") + f("width") / 2.0, y0 + f("y") + f("height") / 2.0));
            }
        }
    }
    (curves, cells)
}

struct Image {
    width: u32,
    height: u32,
    rgba: Vec<u8>,
}

impl Image {
    fn at(&self, x: i64, y: i64) -> [u8; 3] {
        let (x, y) = (
            x.clamp(0, self.width as i64 - 1) as usize,
            y.clamp(0, self.height as i64 - 1) as usize,
        );
        let i = 4 * (y * self.width as usize + x);
        [self.rgba[i], self.rgba[i + 1], self.rgba[i + 2]]
    }
}

fn close(a: [u8; 3], b: [u8; 3], tolerance: i32) -> bool {
    (0..3).all(|i| (a[i] as i32 - b[i] as i32).abs() <= tolerance)
}

#[test]
fn the_figures_are_an_svg_and_a_png_drawn_from_it() {
    let out = common::out_dir("cli-figures", "run");
    let tel = telemetry(&out);
    let figs = out.join("figs");
    let scale = 2.0;
    let o = Command::new(env!("CARGO_BIN_EXE_serpens"))
        .arg("report")
        .arg(&tel)
        .arg("--figures")
        .arg(&figs)
        .args(["--png-scale", "2"])
        .output()
        .expect("serpens runs");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains(&format!("png: {}", figs.join("fig9b.png").display())),
        "{}",
        text(&o)
    );
    let svg = std::fs::read_to_string(figs.join("fig9b.svg")).expect("the SVG");
    let outer = &svg[..svg.find('>').unwrap()];
    let w: f64 = attr(outer, "width").unwrap().parse().unwrap();
    let h: f64 = attr(outer, "height").unwrap().parse().unwrap();
    let (width, height, rgba) = decode(&figs.join("fig9b.png"));
    assert_eq!(
        (width, height),
        ((w * scale).ceil() as u32, (h * scale).ceil() as u32)
    );
    let img = Image {
        width,
        height,
        rgba,
    };

    let (curves, cells) = curves_and_cells(&svg);
    assert_eq!(curves.len(), 3, "V'1, V'2, V'3");
    for c in &curves {
        assert!(c.points.len() > 20, "{} points", c.points.len());
        // Every vertex of the polyline has the curve's colour within a pixel of it.
        let missed: Vec<&(f64, f64)> = c
            .points
            .iter()
            .filter(|(x, y)| {
                let (px, py) = ((x * scale).round() as i64, (y * scale).round() as i64);
                !(-1..=1).any(|dx| (-1..=1).any(|dy| close(img.at(px + dx, py + dy), c.color, 40)))
            })
            .collect();
        assert!(
            missed.len() * 50 < c.points.len(),
            "{} of {} vertices of the {:?} curve are not drawn where the SVG puts them, e.g. {:?}",
            missed.len(),
            c.points.len(),
            c.color,
            &missed[..missed.len().min(5)]
        );
        // And the colour is nowhere but near the curve (its bounding box, a few pixels out).
        let (x0, x1, y0, y1) = c.points.iter().fold(
            (f64::MAX, f64::MIN, f64::MAX, f64::MIN),
            |(a, b, d, e), &(x, y)| (a.min(x), b.max(x), d.min(y), e.max(y)),
        );
        let legend_x = 900.0 - 130.0;
        for py in 0..img.height as i64 {
            for px in 0..(legend_x * scale) as i64 {
                if close(img.at(px, py), c.color, 12) {
                    let (x, y) = (px as f64 / scale, py as f64 / scale);
                    assert!(
                        x > x0 - 3.0 && x < x1 + 3.0 && y > y0 - 3.0 && y < y1 + 3.0,
                        "a {:?} pixel at ({px}, {py}) lies off its curve's box",
                        c.color
                    );
                }
            }
        }
    }
    assert!(!cells.is_empty(), "the mode raster has grounded cells");
    for (x, y) in &cells {
        let p = img.at((x * scale) as i64, (y * scale) as i64);
        assert!(close(p, hex("#d62728"), 8), "cell at ({x}, {y}): {p:?}");
    }
    // The title (15 px bold at x 64, baseline 20) is drawn: dark pixels there, none above it.
    let dark = |x0: f64, x1: f64, y0: f64, y1: f64| {
        let mut n = 0;
        for py in (y0 * scale) as i64..(y1 * scale) as i64 {
            for px in (x0 * scale) as i64..(x1 * scale) as i64 {
                if img.at(px, py).iter().all(|&v| v < 100) {
                    n += 1;
                }
            }
        }
        n
    };
    assert!(
        dark(64.0, 400.0, 6.0, 22.0) > 100,
        "no title text in the PNG: is a font installed (Debian: fonts-dejavu-core)?"
    );
    assert_eq!(dark(0.0, 900.0, 0.0, 3.0), 0);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_png_scale_out_of_range_is_refused_before_anything_is_written() {
    let out = common::out_dir("cli-figures", "scale");
    for bad in ["0", "9", "NaN", "x"] {
        let o = Command::new(env!("CARGO_BIN_EXE_serpens"))
            .current_dir(root())
            .args(["report", "tests/no-such-telemetry.jsonl", "--figures"])
            .arg(&out)
            .args(["--png-scale", bad])
            .output()
            .expect("serpens runs");
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", text(&o));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("--png-scale"), "{bad}: {}", text(&o));
        assert!(!out.exists(), "{bad}: nothing is written");
    }
}
