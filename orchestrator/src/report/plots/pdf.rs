//! One agent's PDF at one step as a heatmap (Figs. 3.4a-d, 3.13): a panel
//! per estimator (and CF beside them), the truth as crosses, the robots as
//! circles labelled with their ids, and the links up at that step.

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::raster::{self, Raster};
use super::{draw_swatch, number, Draw, Output, PlotError, Swatch, FONT, LABEL_SIZE, TICK_SIZE, TITLE_SIZE};
use record::run_info::Grid;

/// One heatmap: `mass[iy * nx + ix]` (summed over targets when there are
/// several, as Fig. 3.13 does).
#[derive(Debug, Clone)]
pub struct Panel {
    pub caption: String,
    pub mass: Vec<f64>,
}

type MapChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// What one figure shows.
#[derive(Debug, Clone)]
pub struct PdfFigure {
    pub title: String,
    pub grid: Grid,
    pub panels: Vec<Panel>,
    pub truth: Vec<(f64, f64)>,
    /// (id, x, y).
    pub robots: Vec<(u16, f64, f64)>,
    /// Directed links up at the step: (from, to).
    pub links: Vec<(u16, u16)>,
    /// Whose PDF it is: that robot is drawn in red.
    pub agent: u16,
    pub step: u32,
}

/// Colour levels of the heatmap. In an SVG the heatmap is one embedded
/// PNG, a pixel per cell; in a PNG cells are drawn one rectangle per run
/// of equal level along a row, and not at all at level 0 (the background).
const LEVELS: usize = 64;
const PLOT_W: u32 = 420;
const BAR_W: u32 = 110;
const LEGEND_H: u32 = 40;

/// Viridis at nine evenly spaced points, interpolated linearly between.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 82, 139),
    (44, 114, 142),
    (33, 145, 140),
    (40, 174, 128),
    (94, 201, 98),
    (170, 220, 50),
    (253, 231, 37),
];

/// The colour of `t` in [0, 1].
pub fn colour_map(t: f64) -> RGBColor {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * f).round() as u8;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The level of mass `v` on a scale to `max`: 0..LEVELS.
fn level(v: f64, max: f64) -> usize {
    if max.is_nan() || max <= 0.0 || !v.is_finite() || v <= 0.0 {
        0
    } else {
        ((v / max * LEVELS as f64) as usize).min(LEVELS - 1)
    }
}

fn level_colour(l: usize) -> RGBColor {
    colour_map(l as f64 / (LEVELS - 1) as f64)
}

/// Runs of equal level along each row: (iy, ix_start, ix_end_exclusive,
/// level), level-0 runs left out.
pub fn runs(mass: &[f64], nx: usize, ny: usize) -> Vec<(usize, usize, usize, usize)> {
    let max = mass.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max);
    let mut out = Vec::new();
    for iy in 0..ny {
        let row = &mass[iy * nx..(iy + 1) * nx];
        let mut ix = 0;
        while ix < nx {
            let l = level(row[ix], max);
            let start = ix;
            while ix < nx && level(row[ix], max) == l {
                ix += 1;
            }
            if l > 0 {
                out.push((iy, start, ix, l));
            }
        }
    }
    out
}

impl PdfFigure {
    fn panel_height(&self) -> u32 {
        let g = &self.grid;
        let aspect = (g.y_max - g.y_min) / (g.x_max - g.x_min);
        let plot_h = (f64::from(PLOT_W) * aspect).clamp(200.0, 800.0) as u32;
        // Caption, x tick labels and axis text, margins.
        plot_h + 32 + 50 + 20
    }

    /// The SVG text.
    pub fn draw(&self) -> Result<String, PlotError> {
        super::to_svg(self)
    }

    fn draw_map<DB: DrawingBackend>(&self, i: usize, panel: &Panel, area: &DrawingArea<DB, Shift>, output: Output) -> Result<(), PlotError> {
        let g = self.grid;
        let max = panel.mass.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max);
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{} (max {})", panel.caption, number(max)), (FONT, LABEL_SIZE))
            .margin(10)
            .x_label_area_size(45)
            .y_label_area_size(55)
            .build_cartesian_2d(g.x_min..g.x_max, g.y_min..g.y_max)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .axis_desc_style((FONT, LABEL_SIZE))
            .label_style((FONT, TICK_SIZE))
            .x_label_formatter(&|v| number(*v))
            .y_label_formatter(&|v| number(*v))
            .draw()?;
        let (dx, dy) = (g.dx(), g.dy());
        // The SVG's placeholder for the embedded picture (see `rasters`).
        let background = if output == Output::Svg { raster::marker(i) } else { level_colour(0) };
        chart.draw_series(std::iter::once(Rectangle::new([(g.x_min, g.y_min), (g.x_max, g.y_max)], background.filled())))?;
        if output == Output::Png && panel.mass.len() == g.nx * g.ny {
            chart.draw_series(runs(&panel.mass, g.nx, g.ny).into_iter().map(|(iy, a, b, l)| {
                let y = g.y_min + iy as f64 * dy;
                Rectangle::new(
                    [(g.x_min + a as f64 * dx, y), (g.x_min + b as f64 * dx, y + dy)],
                    level_colour(l).filled(),
                )
            }))?;
        }
        self.draw_links(&mut chart)?;
        for &(id, x, y) in &self.robots {
            let fill = if id == self.agent { RGBColor(230, 30, 30) } else { WHITE };
            let label = (FONT, TICK_SIZE).into_font().color(&WHITE).pos(Pos::new(HPos::Left, VPos::Bottom));
            chart.draw_series(std::iter::once(
                EmptyElement::at((x, y))
                    + Circle::new((0, 0), 6, fill.filled())
                    + Circle::new((0, 0), 6, BLACK.stroke_width(1))
                    + Text::new(id.to_string(), (7, -5), label),
            ))?;
        }
        for &(x, y) in &self.truth {
            chart.draw_series(std::iter::once(Cross::new((x, y), 6, WHITE.stroke_width(4))))?;
            chart.draw_series(std::iter::once(Cross::new((x, y), 6, RED.stroke_width(2))))?;
        }
        Ok(())
    }

    /// Links as white lines; a link up one way only gets an arrowhead at
    /// its receiving end.
    fn draw_links<DB: DrawingBackend>(&self, chart: &mut MapChart<'_, DB>) -> Result<(), PlotError> {
        let g = self.grid;
        let scale = (g.x_max - g.x_min).max(g.y_max - g.y_min);
        let pos = |id: u16| self.robots.iter().find(|r| r.0 == id).map(|r| (r.1, r.2));
        let style = WHITE.mix(0.85).stroke_width(2);
        for &(a, b) in &self.links {
            let both = self.links.contains(&(b, a));
            if both && a > b {
                continue; // drawn once, from the lower id
            }
            let (Some(p), Some(q)) = (pos(a), pos(b)) else { continue };
            chart.draw_series(std::iter::once(PathElement::new(vec![p, q], style)))?;
            if !both {
                let (ux, uy, len) = {
                    let (vx, vy) = (q.0 - p.0, q.1 - p.1);
                    let len = vx.hypot(vy);
                    (vx / len, vy / len, len)
                };
                if len.is_nan() || len <= 0.0 {
                    continue;
                }
                // Tip at the robot circle's edge, head 3 % of the field.
                let tip = (q.0 - ux * 0.015 * scale, q.1 - uy * 0.015 * scale);
                let h = 0.03 * scale;
                let left = (tip.0 - h * ux - 0.5 * h * uy, tip.1 - h * uy + 0.5 * h * ux);
                let right = (tip.0 - h * ux + 0.5 * h * uy, tip.1 - h * uy - 0.5 * h * ux);
                chart.draw_series(std::iter::once(Polygon::new(vec![tip, left, right], WHITE.mix(0.85).filled())))?;
            }
        }
        Ok(())
    }

    fn draw_legend<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let font = (FONT, TICK_SIZE).into_font().color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center));
        let y = 14;
        let entries = [
            (Swatch::Cross { colour: RED }, "truth".to_owned()),
            (Swatch::Circle { colour: RGBColor(230, 30, 30) }, format!("robot {} (this PDF)", self.agent)),
            (Swatch::Circle { colour: WHITE }, "other robots".to_owned()),
            (
                Swatch::Line { colour: RGBColor(150, 150, 150), width: 2, dashed: false },
                format!("links up at step {} (arrow: one way)", self.step),
            ),
        ];
        let mut x = 60;
        for (swatch, text) in entries {
            draw_swatch(area, swatch, (x, y))?;
            area.draw(&Text::new(text.clone(), (x + 32, y), font.clone()))?;
            x += 56 + 7 * text.len() as i32;
        }
        Ok(())
    }
}

impl Draw for PdfFigure {
    fn size(&self) -> (u32, u32) {
        let panel_w = PLOT_W + 80 + BAR_W;
        (panel_w * self.panels.len().max(1) as u32, 40 + self.panel_height() + LEGEND_H)
    }

    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, output: Output) -> Result<(), PlotError> {
        let body = root.titled(&self.title, (FONT, TITLE_SIZE))?;
        let (panels, legend) = body.split_vertically(self.panel_height());
        let cols = panels.split_evenly((1, self.panels.len().max(1)));
        for (i, (panel, area)) in self.panels.iter().zip(&cols).enumerate() {
            let (map, bar) = area.split_horizontally(PLOT_W + 80);
            self.draw_map(i, panel, &map, output)?;
            draw_bar(panel, &bar)?;
        }
        self.draw_legend(&legend)
    }

    /// Each panel's heatmap as a PNG, a pixel per cell, the top row the
    /// grid's last (`y_max`).
    fn rasters(&self) -> Vec<Raster> {
        let g = self.grid;
        self.panels
            .iter()
            .enumerate()
            .filter_map(|(i, panel)| {
                let max = panel.mass.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max);
                let full = panel.mass.len() == g.nx * g.ny;
                let mut rgb = Vec::with_capacity(g.nx * g.ny * 3);
                for row in 0..g.ny {
                    let iy = g.ny - 1 - row;
                    for ix in 0..g.nx {
                        let v = if full { panel.mass[iy * g.nx + ix] } else { 0.0 };
                        let RGBColor(r, gr, b) = level_colour(level(v, max));
                        rgb.extend([r, gr, b]);
                    }
                }
                let png = raster::png_rgb(g.nx as u32, g.ny as u32, &rgb).ok()?;
                Some(Raster { marker: raster::marker(i), png })
            })
            .collect()
    }
}

/// The colour bar: the colour scale from 0 to the panel's max mass.
fn draw_bar<DB: DrawingBackend>(panel: &Panel, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
    let max = panel.mass.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max);
    let top = if max > 0.0 { max } else { 1.0 };
    let mut chart = ChartBuilder::on(area)
        .margin_top(30)
        .margin_bottom(55)
        .margin_right(10)
        .y_label_area_size(0)
        .right_y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, 0.0..top)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc("mass")
        .axis_desc_style((FONT, TICK_SIZE))
        .label_style((FONT, TICK_SIZE))
        .y_label_formatter(&|v| number(*v))
        .draw()?;
    let step = top / LEVELS as f64;
    chart
        .draw_series((0..LEVELS).map(|l| {
            Rectangle::new([(0.0, l as f64 * step), (1.0, (l + 1) as f64 * step)], level_colour(l).filled())
        }))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_map_ends() {
        assert_eq!(colour_map(0.0), RGBColor(68, 1, 84));
        assert_eq!(colour_map(1.0), RGBColor(253, 231, 37));
        assert_eq!(colour_map(f64::NAN), RGBColor(68, 1, 84));
    }

    #[test]
    fn runs_merge_equal_cells_and_skip_the_background() {
        // Row 0: 0 0 1 1; row 1: 1 0 0 0.
        let mass = [0.0, 0.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0];
        let r = runs(&mass, 4, 2);
        assert_eq!(r, [(0, 2, 4, LEVELS - 1), (1, 0, 1, LEVELS - 1)]);
        assert!(runs(&[0.0; 4], 2, 2).is_empty());
    }

    #[test]
    fn draws_a_panel_per_estimator() {
        let grid = Grid { x_min: 0.0, x_max: 10.0, y_min: 0.0, y_max: 10.0, nx: 2, ny: 2 };
        let fig = PdfFigure {
            title: "Agent 0 PDF at step 3".into(),
            grid,
            panels: vec![
                Panel { caption: "fifo".into(), mass: vec![0.1, 0.2, 0.3, 0.4] },
                Panel { caption: "cf".into(), mass: vec![0.0; 4] },
            ],
            truth: vec![(5.0, 5.0)],
            robots: vec![(0, 1.0, 1.0), (1, 9.0, 9.0)],
            links: vec![(0, 1)],
            agent: 0,
            step: 3,
        };
        let svg = fig.draw().unwrap();
        let texts = crate::report::plots::svg_texts(&svg);
        for t in ["Agent 0 PDF at step 3", "fifo (max 0.4)", "cf (max 0)", "x [m]", "y [m]", "truth"] {
            assert!(texts.iter().any(|s| s == t), "{t} in {texts:?}");
        }
        assert!(svg.contains("<polygon"), "the one-way link has an arrowhead");
        // Heatmaps are pictures, not rectangles per cell.
        assert_eq!(svg.matches("<image").count(), 2);
        assert!(svg.contains("data:image/png;base64,"));
        let png = crate::report::plots::to_png(&fig).unwrap();
        assert!(png.starts_with(b"\x89PNG"));
    }
}
