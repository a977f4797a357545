//! The report's figures, one module per kind. Each is a [`Draw`]: drawn
//! once into an SVG string (plotters' SVG backend, text as `<text>`
//! elements the viewer lays out, heatmaps as embedded PNG rasters) and once
//! into a PNG (plotters' bitmap backend, text from a system TrueType font
//! through ab_glyph), so they can be tested without touching the disk.

pub mod raster;

pub mod field;
pub mod lines;
pub mod pdf;
pub mod topology;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Why a figure could not be drawn (plotters' error, as text: its type is
/// generic over the backend).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct PlotError(pub String);

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for PlotError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        PlotError(e.to_string())
    }
}

pub type SvgArea<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// How a figure's heatmaps are drawn: placeholders the SVG writer swaps
/// for embedded PNG images, or cell by cell (a bitmap's pixels).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    Svg,
    Png,
}

/// A figure that can be drawn on any plotters backend.
pub trait Draw {
    /// Width and height in pixels.
    fn size(&self) -> (u32, u32);
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, output: Output) -> Result<(), PlotError>;
    /// Embedded rasters of an SVG (placeholder colour, PNG bytes).
    fn rasters(&self) -> Vec<raster::Raster> {
        Vec::new()
    }
}

/// The SVG text of `figure`, its heatmaps as embedded PNG images.
pub fn to_svg(figure: &impl Draw) -> Result<String, PlotError> {
    fonts()?;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, figure.size()).into_drawing_area();
        root.fill(&WHITE)?;
        figure.draw_on(&root, Output::Svg)?;
        root.present()?;
    }
    raster::embed(&out, &figure.rasters())
}

/// The PNG bytes of `figure` (8-bit RGB).
pub fn to_png(figure: &impl Draw) -> Result<Vec<u8>, PlotError> {
    fonts()?;
    let (w, h) = figure.size();
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        figure.draw_on(&root, Output::Png)?;
        root.present()?;
    }
    raster::png_rgb(w, h, &buf)
}

/// Where a sans-serif TrueType font is looked for (`SWARM_FONT` first).
const FONT_FILES: [&str; 6] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation-sans/LiberationSans-Regular.ttf",
    "/Library/Fonts/Arial Unicode.ttf",
];

/// Registers the figures' font once: text needs its metrics in both
/// backends and its glyphs in the bitmap one.
pub fn fonts() -> Result<(), PlotError> {
    static DONE: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    DONE.get_or_init(|| {
        let wanted = std::env::var("SWARM_FONT").ok();
        let candidates = wanted.iter().map(String::as_str).chain(FONT_FILES);
        for path in candidates {
            let Ok(bytes) = std::fs::read(path) else { continue };
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            let mut ok = true;
            for style in [FontStyle::Normal, FontStyle::Bold, FontStyle::Italic, FontStyle::Oblique] {
                ok &= plotters::style::register_font(FONT, style, bytes).is_ok();
            }
            if ok {
                return Ok(());
            }
        }
        Err(format!(
            "no TrueType font for the figures: install one (Debian: fonts-dejavu-core) or set SWARM_FONT to a .ttf file (looked in {})",
            FONT_FILES.join(", ")
        ))
    })
    .clone()
    .map_err(PlotError)
}

pub const FONT: &str = "sans-serif";
pub const TITLE_SIZE: u32 = 22;
pub const LABEL_SIZE: u32 = 16;
pub const TICK_SIZE: u32 = 13;

/// One hue per estimator, in the scenario's order (the tab10 palette
/// without black and grey, which CF and the bound use).
const HUES: [RGBColor; 7] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(214, 39, 40),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

pub const CF_COLOUR: RGBColor = RGBColor(0, 0, 0);
pub const BOUND_COLOUR: RGBColor = RGBColor(200, 0, 0);

pub fn estimator_colour(index: usize) -> RGBColor {
    HUES[index % HUES.len()]
}

/// Agent `j` of `n` in its estimator's hue: darker to lighter, so the
/// estimator reads at a glance and the agents can still be told apart.
pub fn agent_colour(estimator_index: usize, j: usize, n: usize) -> RGBColor {
    let RGBColor(r, g, b) = estimator_colour(estimator_index);
    let t = if n > 1 { j as f64 / (n - 1) as f64 } else { 0.5 };
    // t = 0: 40 % towards black; t = 1: 45 % towards white.
    let shade = |c: u8| {
        let c = f64::from(c);
        let v = if t < 0.5 { c * (1.0 - 0.8 * (0.5 - t)) } else { c + (255.0 - c) * 0.9 * (t - 0.5) };
        v.round().clamp(0.0, 255.0) as u8
    };
    RGBColor(shade(r), shade(g), shade(b))
}

/// How a legend entry is drawn beside its text.
#[derive(Debug, Clone, Copy)]
pub enum Swatch {
    Line { colour: RGBColor, width: u32, dashed: bool },
    Band { colour: RGBColor },
    Cross { colour: RGBColor },
    Circle { colour: RGBColor },
    /// Hollow markers, as the planned positions are drawn.
    Ring { colour: RGBColor },
}

/// A legend entry: one per series drawn.
#[derive(Debug, Clone)]
pub struct LegendEntry {
    pub label: String,
    pub swatch: Swatch,
}

/// Draws `entries` top-down from `(x, y)` (pixels of `area`), `row` pixels
/// apart. Legends are drawn beside the plot, not inside it, so they never
/// hide a curve however many agents there are.
pub fn draw_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, entries: &[LegendEntry], (x, y): (i32, i32), row: i32) -> Result<(), PlotError> {
    let font = (FONT, TICK_SIZE).into_font().color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center));
    for (i, e) in entries.iter().enumerate() {
        let cy = y + row * i as i32;
        draw_swatch(area, e.swatch, (x, cy))?;
        area.draw(&Text::new(e.label.clone(), (x + 32, cy), font.clone()))?;
    }
    Ok(())
}

/// Draws one swatch centred vertically on `cy`, 26 pixels wide from `x`.
pub fn draw_swatch<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, swatch: Swatch, (x, cy): (i32, i32)) -> Result<(), PlotError> {
    match swatch {
        Swatch::Line { colour, width, dashed: false } => {
            area.draw(&PathElement::new(vec![(x, cy), (x + 26, cy)], colour.stroke_width(width)))?;
        }
        Swatch::Line { colour, width, dashed: true } => {
            for s in [0, 10, 20] {
                area.draw(&PathElement::new(vec![(x + s, cy), (x + s + 6, cy)], colour.stroke_width(width)))?;
            }
        }
        Swatch::Band { colour } => {
            area.draw(&Rectangle::new([(x, cy - 5), (x + 26, cy + 5)], colour.mix(0.25).filled()))?;
        }
        Swatch::Cross { colour } => {
            area.draw(&Cross::new((x + 13, cy), 5, colour.stroke_width(2)))?;
        }
        Swatch::Circle { colour } => {
            area.draw(&Circle::new((x + 13, cy), 6, colour.filled()))?;
            area.draw(&Circle::new((x + 13, cy), 6, BLACK.stroke_width(1)))?;
        }
        Swatch::Ring { colour } => {
            for dx in [5, 13, 21] {
                area.draw(&Circle::new((x + dx, cy), 3, colour.stroke_width(1)))?;
            }
        }
    }
    Ok(())
}

/// Tick labels for a step axis drawn in f64: integers only, so a short run
/// does not show step "2.5".
pub fn step_label(x: &f64) -> String {
    if (x - x.round()).abs() < 1e-9 {
        format!("{x:.0}")
    } else {
        String::new()
    }
}

/// Numbers for tick labels and captions: short, and readable whatever the
/// magnitude (PDF masses are often 1e-4).
pub fn number(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".to_owned()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.2e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else {
        // Three significant digits, trailing zeros dropped.
        let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_owned()
        } else {
            s
        }
    }
}

/// Runs `draw` on a fresh white SVG canvas of `size` pixels and returns
/// the SVG text.
pub fn svg(size: (u32, u32), draw: impl FnOnce(&SvgArea<'_>) -> Result<(), PlotError>) -> Result<String, PlotError> {
    fonts()?;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
    }
    Ok(out)
}

/// Every `<text>` of an SVG, trimmed (plotters puts the text on a line of
/// its own); panics if the SVG is not XML.
#[cfg(test)]
pub fn svg_texts(svg: &str) -> Vec<String> {
    let doc = roxmltree::Document::parse(svg).expect("the SVG is XML");
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or_default().trim().to_owned())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short() {
        assert_eq!(number(0.0), "0");
        assert_eq!(number(0.0123456), "0.0123");
        assert_eq!(number(1.5), "1.5");
        assert_eq!(number(2019.75), "2020");
        assert_eq!(number(0.00012), "1.20e-4");
        assert_eq!(number(12.0), "12");
    }

    #[test]
    fn step_labels_are_integers_only() {
        assert_eq!(step_label(&10.0), "10");
        assert_eq!(step_label(&2.5), "");
    }

    #[test]
    fn agent_shades_differ_and_keep_the_hue_order() {
        let a = agent_colour(0, 0, 6);
        let b = agent_colour(0, 5, 6);
        assert_ne!(a, b);
        // Blue stays the strongest channel for the first estimator.
        for RGBColor(r, g, bl) in [a, b] {
            assert!(bl >= r && bl >= g);
        }
    }
}
