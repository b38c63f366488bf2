//! A PNG of one of our SVG figures (Fig. 9(b) for slides: `serpens report --figures DIR`).
//!
//! The SVG is rasterised as written, by `resvg` (pure Rust: `usvg` parses, `tiny-skia` draws,
//! `rustybuzz` shapes the text), so the PNG cannot differ from the SVG in what it shows. Text
//! uses the system's fonts (found by `fontdb` in the usual folders and through fontconfig);
//! the generic `sans-serif` of our SVG is mapped to DejaVu Sans when it is installed (Debian's
//! `fonts-dejavu-core`), else to the first family found. With no font at all the plots are
//! drawn and the text is left out.

use std::path::{Path, PathBuf};

use resvg::tiny_skia::{Pixmap, Transform};
use resvg::usvg::{self, fontdb};

/// Pixels per SVG unit of the PNG unless asked otherwise: the 900-unit-wide figure becomes
/// 1800 px wide, sharp on a slide projected at full HD.
pub const DEFAULT_SCALE: f64 = 2.0;
/// The range [`write_png`] accepts for the scale (pixels per SVG unit).
pub const SCALE_RANGE: std::ops::RangeInclusive<f64> = 0.25..=8.0;
/// The font family the generic `sans-serif` is mapped to when it is installed.
const PREFERRED_SANS: &str = "DejaVu Sans";

/// Why a PNG could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RasterError {
    #[error("PNG scale {0} is not a finite number in {lo}..={hi} (pixels per SVG unit)", lo = SCALE_RANGE.start(), hi = SCALE_RANGE.end())]
    Scale(f64),
    #[error("the figure's SVG does not parse: {0}")]
    Svg(String),
    #[error("a {width_px}×{height_px} px image cannot be allocated")]
    Size { width_px: u32, height_px: u32 },
    #[error("PNG encoding: {0}")]
    Encode(String),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// `scale` if it is finite and in [`SCALE_RANGE`].
pub fn check_scale(scale: f64) -> Result<f64, RasterError> {
    if scale.is_finite() && SCALE_RANGE.contains(&scale) {
        Ok(scale)
    } else {
        Err(RasterError::Scale(scale))
    }
}

/// The system's fonts, with `sans-serif` mapped to a family that is there (see the module doc).
/// Empty when the machine has no fonts; that is not an error.
pub fn system_fonts() -> fontdb::Database {
    let mut db = fontdb::Database::new();
    db.load_system_fonts();
    let has = |name: &str| {
        db.faces()
            .any(|f| f.families.iter().any(|(family, _)| family == name))
    };
    let sans = if has(PREFERRED_SANS) {
        Some(PREFERRED_SANS.to_string())
    } else {
        db.faces()
            .next()
            .and_then(|f| f.families.first().map(|(family, _)| family.clone()))
    };
    if let Some(sans) = sans {
        db.set_sans_serif_family(sans);
    }
    db
}

/// The PNG bytes of `svg` at `scale` pixels per SVG unit, its text set in `fonts`.
pub fn png_of_svg(svg: &str, scale: f64, fonts: fontdb::Database) -> Result<Vec<u8>, RasterError> {
    check_scale(scale)?;
    let mut opt = usvg::Options::default();
    *opt.fontdb_mut() = fonts;
    let tree = usvg::Tree::from_str(svg, &opt).map_err(|e| RasterError::Svg(e.to_string()))?;
    let size = tree.size();
    // The scale is in range and an SVG size is finite and positive, so these are small.
    let width_px = (f64::from(size.width()) * scale).ceil() as u32;
    let height_px = (f64::from(size.height()) * scale).ceil() as u32;
    let mut pixmap = Pixmap::new(width_px, height_px).ok_or(RasterError::Size {
        width_px,
        height_px,
    })?;
    let s = scale as f32;
    resvg::render(&tree, Transform::from_scale(s, s), &mut pixmap.as_mut());
    pixmap
        .encode_png()
        .map_err(|e| RasterError::Encode(e.to_string()))
}

/// Writes the PNG of `svg` to `out` with the system's fonts ([`system_fonts`]).
pub fn write_png(svg: &str, scale: f64, out: &Path) -> Result<(), RasterError> {
    let bytes = png_of_svg(svg, scale, system_fonts())?;
    std::fs::write(out, bytes).map_err(|source| RasterError::Io {
        path: out.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SVG: &str = r##"<svg xmlns="http://www.w3.org/2000/svg" width="100" height="40" viewBox="0 0 100 40"><rect width="100" height="40" fill="#fff"/><rect x="10" y="30" width="20" height="5" fill="#d62728"/><text x="40" y="20" font-family="sans-serif" font-size="16">Ab</text></svg>"##;

    /// Decodes with tiny-skia's own reader (the integration test uses the `png` crate).
    fn pixmap(bytes: &[u8]) -> Pixmap {
        Pixmap::decode_png(bytes).expect("a PNG")
    }

    fn dark_pixels(p: &Pixmap) -> usize {
        p.pixels()
            .iter()
            .filter(|c| c.alpha() == 255 && c.red() < 100 && c.green() < 100 && c.blue() < 100)
            .count()
    }

    #[test]
    fn the_png_is_the_svg_at_scale() {
        let p = pixmap(&png_of_svg(SVG, 2.0, fontdb::Database::new()).unwrap());
        assert_eq!((p.width(), p.height()), (200, 80));
        let c = p.pixel(40, 64).unwrap();
        assert_eq!((c.red(), c.green(), c.blue()), (0xd6, 0x27, 0x28));
        let c = p.pixel(100, 64).unwrap();
        assert_eq!((c.red(), c.green(), c.blue()), (255, 255, 255));
    }

    #[test]
    fn without_fonts_the_text_is_left_out_and_with_them_it_is_drawn() {
        let p = pixmap(&png_of_svg(SVG, 1.0, fontdb::Database::new()).unwrap());
        assert_eq!(dark_pixels(&p), 0, "no font: no text, no panic");
        let fonts = system_fonts();
        assert!(
            !fonts.is_empty(),
            "no system font found (Debian: apt-get install fonts-dejavu-core)"
        );
        let p = pixmap(&png_of_svg(SVG, 1.0, fonts).unwrap());
        assert!(dark_pixels(&p) > 10, "the text is drawn with a system font");
    }

    #[test]
    fn a_scale_out_of_range_or_a_broken_svg_is_an_error() {
        for bad in [0.0, 0.1, 9.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                png_of_svg(SVG, bad, fontdb::Database::new()),
                Err(RasterError::Scale(_))
            ));
        }
        assert!(matches!(
            png_of_svg("<svg", 1.0, fontdb::Database::new()),
            Err(RasterError::Svg(_))
        ));
    }
}
