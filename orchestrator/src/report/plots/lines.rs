//! Curves against the step: MAP error, entropy, bytes per link, CB size.
//! Each curve may be a mean (over agents, over trials), drawn with a band
//! of one standard deviation either side when more than one sample is
//! behind it. The y axis is logarithmic when the positive values span
//! more than a factor [`LOG_SPAN`] (a step-1 spike of 50 m over errors of
//! 0.5 m, CbDF's bytes beside LIFO's); events (kills, partitions, ...) are vertical marks,
//! their labels staggered so that none overlaps another.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{draw_legend, step_label, Draw, LegendEntry, Output, PlotError, Swatch, FONT, LABEL_SIZE, TICK_SIZE, TITLE_SIZE};
use crate::report::metrics::Averaged;

/// A vertical mark at a step, with a short label.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    pub step: u32,
    pub label: String,
}

/// One curve and its legend entry.
#[derive(Debug, Clone)]
pub struct Line {
    pub label: String,
    pub colour: RGBColor,
    pub width: u32,
    pub dashed: bool,
    /// Draw the band of one standard deviation (when there are trials):
    /// worth it for a few lines, clutter for a dozen agents.
    pub band: bool,
    pub data: Averaged,
}

/// A horizontal reference line (a bound), with its legend text.
#[derive(Debug, Clone)]
pub struct HLine {
    pub label: String,
    pub value: f64,
}

/// A line chart: title, axis texts with units, curves, an optional bound.
#[derive(Debug, Clone)]
pub struct LineChart {
    pub title: String,
    pub x_desc: String,
    pub y_desc: String,
    pub lines: Vec<Line>,
    pub hline: Option<HLine>,
    /// Events at their steps.
    pub markers: Vec<Marker>,
}

const WIDTH: u32 = 1000;
/// Positive values spanning more than this factor (1.7 decades) get a
/// log axis.
const LOG_SPAN: f64 = 50.0;
/// Rows of marker labels, and the pixels a label's row keeps free.
const MARKER_ROWS: usize = 3;
const MARKER_ROW_H: i32 = 14;
const LEGEND_WIDTH: u32 = 170;
const ROW: i32 = 18;

impl LineChart {
    /// The legend, one entry per curve (and one for the bound), in drawing
    /// order.
    pub fn legend(&self) -> Vec<LegendEntry> {
        let mut out: Vec<LegendEntry> = self
            .lines
            .iter()
            .map(|l| LegendEntry {
                label: l.label.clone(),
                swatch: Swatch::Line { colour: l.colour, width: l.width, dashed: l.dashed },
            })
            .collect();
        if let Some(h) = &self.hline {
            out.push(LegendEntry {
                label: h.label.clone(),
                swatch: Swatch::Line { colour: super::BOUND_COLOUR, width: 2, dashed: true },
            });
        }
        out
    }

    /// The SVG text.
    pub fn draw(&self) -> Result<String, PlotError> {
        super::to_svg(self)
    }

    /// Whether any curve has a finite value to draw.
    pub fn has_data(&self) -> bool {
        self.lines.iter().any(|l| l.data.mean.iter().any(|v| v.is_finite()))
    }

    /// The positive finite values drawn (means, and band edges), for the
    /// choice of axis.
    fn values(&self) -> impl Iterator<Item = f64> + '_ {
        self.lines
            .iter()
            .flat_map(|l| {
                let band = l.band && l.data.n > 1;
                l.data.mean.iter().zip(&l.data.sd).flat_map(move |(m, sd)| [*m, if band { m + sd } else { *m }])
            })
            .chain(self.hline.as_ref().map(|h| h.value))
            .filter(|v| v.is_finite() && *v > 0.0)
    }

    /// A log axis when the positive values span more than [`LOG_SPAN`]:
    /// then (bottom, top) of it.
    pub fn log_range(&self) -> Option<(f64, f64)> {
        let negative = self.lines.iter().any(|l| l.data.mean.iter().any(|v| v.is_finite() && *v < 0.0));
        if negative {
            return None;
        }
        let (lo, hi) = self.values().fold((f64::INFINITY, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
        (hi > 0.0 && lo.is_finite() && hi / lo > LOG_SPAN).then(|| (lo / 1.2, hi * 1.2))
    }

    fn draw_plot<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let (x0, x1, y1) = self.extent();
        // Room above the plot for the markers' labels.
        let top = if self.markers.is_empty() { 12 } else { 12 + MARKER_ROW_H * MARKER_ROWS as i32 };
        let mut builder = ChartBuilder::on(area);
        builder.margin(12).margin_top(top).x_label_area_size(45).y_label_area_size(70);
        match self.log_range() {
            Some((lo, hi)) => {
                let mut chart = builder.build_cartesian_2d(x0..x1, (lo..hi).log_scale())?;
                chart
                    .configure_mesh()
                    .x_desc(self.x_desc.as_str())
                    .y_desc(format!("{} (log scale)", self.y_desc))
                    .axis_desc_style((FONT, LABEL_SIZE))
                    .label_style((FONT, TICK_SIZE))
                    .x_labels(10)
                    .x_label_formatter(&step_label)
                    .y_label_formatter(&|v| super::number(*v))
                    .light_line_style(WHITE.mix(0.0))
                    .bold_line_style(BLACK.mix(0.08))
                    .draw()?;
                self.draw_series(&mut chart, (x0, x1), lo)?;
                self.draw_markers(&mut chart, area, (x0, x1), (lo, hi))
            }
            None => {
                let mut chart = builder.build_cartesian_2d(x0..x1, 0.0..y1)?;
                chart
                    .configure_mesh()
                    .x_desc(self.x_desc.as_str())
                    .y_desc(self.y_desc.as_str())
                    .axis_desc_style((FONT, LABEL_SIZE))
                    .label_style((FONT, TICK_SIZE))
                    .x_labels(10)
                    .x_label_formatter(&step_label)
                    .y_label_formatter(&|v| super::number(*v))
                    .light_line_style(WHITE.mix(0.0))
                    .bold_line_style(BLACK.mix(0.08))
                    .draw()?;
                self.draw_series(&mut chart, (x0, x1), 0.0)?;
                self.draw_markers(&mut chart, area, (x0, x1), (0.0, y1))
            }
        }
    }

    /// Vertical dashed marks at the events' steps, labelled above the plot
    /// in [`MARKER_ROWS`] rows: each label goes into the first row where it
    /// does not overlap the one before it, or is left out (the mark stays).
    fn draw_markers<DB: DrawingBackend, Y: Ranged<ValueType = f64>>(
        &self,
        chart: &mut ChartContext<'_, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, Y>>,
        area: &DrawingArea<DB, Shift>,
        (x0, x1): (f64, f64),
        (lo, hi): (f64, f64),
    ) -> Result<(), PlotError> {
        let colour = RGBColor(120, 120, 120);
        let mut ends = [i32::MIN; MARKER_ROWS];
        let font = (FONT, 11).into_font().color(&colour).pos(Pos::new(HPos::Center, VPos::Bottom));
        let mut markers = self.markers.clone();
        markers.sort_by_key(|m| m.step);
        for m in markers.iter().filter(|m| (x0..=x1).contains(&f64::from(m.step))) {
            let x = f64::from(m.step);
            chart.draw_series(DashedLineSeries::new([(x, lo), (x, hi)], 4, 4, colour.stroke_width(1)))?;
            let (px, _) = chart.backend_coord(&(x, hi));
            let (ax, _) = area.get_base_pixel();
            let half = (7 * m.label.len() as i32) / 2 + 3;
            if let Some(row) = (0..MARKER_ROWS).find(|&r| ends[r] < px - half) {
                ends[row] = px + half;
                let y = 12 + MARKER_ROW_H * (row as i32 + 1);
                area.draw(&Text::new(m.label.clone(), (px - ax, y), font.clone()))?;
            }
        }
        Ok(())
    }

    fn draw_series<DB: DrawingBackend, Y: Ranged<ValueType = f64>>(
        &self,
        chart: &mut ChartContext<'_, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, Y>>,
        (x0, x1): (f64, f64),
        floor: f64,
    ) -> Result<(), PlotError> {
        // Bands first, so every line stays on top of every band.
        for l in self.lines.iter().filter(|l| l.band && l.data.n > 1) {
            let pts: Vec<(f64, f64, f64)> = l
                .data
                .steps
                .iter()
                .zip(l.data.mean.iter().zip(&l.data.sd))
                .filter(|(_, (m, sd))| m.is_finite() && sd.is_finite() && (floor <= 0.0 || **m > 0.0))
                .map(|(s, (m, sd))| (f64::from(*s), (m - sd).max(floor), m + sd))
                .collect();
            let polygon: Vec<(f64, f64)> =
                pts.iter().map(|p| (p.0, p.2)).chain(pts.iter().rev().map(|p| (p.0, p.1))).collect();
            chart.draw_series(std::iter::once(Polygon::new(polygon, l.colour.mix(0.12).filled())))?;
        }
        for l in &self.lines {
            let style = l.colour.stroke_width(l.width);
            let pts: Vec<(f64, f64)> = l.data.points().filter(|(_, y)| y.is_finite() && (floor <= 0.0 || *y > 0.0)).collect();
            if l.dashed {
                chart.draw_series(DashedLineSeries::new(pts, 8, 5, style))?;
            } else {
                chart.draw_series(LineSeries::new(pts, style))?;
            }
        }
        if let Some(h) = &self.hline {
            chart.draw_series(DashedLineSeries::new(
                [(x0, h.value.max(floor)), (x1, h.value.max(floor))],
                8,
                5,
                super::BOUND_COLOUR.stroke_width(2),
            ))?;
        }
        Ok(())
    }
}

impl Draw for LineChart {
    fn size(&self) -> (u32, u32) {
        // Tall enough for the legend, however many lines.
        (WIDTH, 560.max(90 + ROW as u32 * self.legend().len() as u32))
    }

    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, _output: Output) -> Result<(), PlotError> {
        let legend = self.legend();
        let body = root.titled(&self.title, (FONT, TITLE_SIZE))?;
        let (plot, side) = body.split_horizontally(WIDTH - LEGEND_WIDTH);
        self.draw_plot(&plot)?;
        if legend.len() > 1 {
            draw_legend(&side, &legend, (8, 30), ROW)?;
        }
        Ok(())
    }
}

impl LineChart {
    /// (first step, last step, top of the y axis): y from 0, since every
    /// quantity here is non-negative, to a little above the highest point,
    /// band or bound.
    fn extent(&self) -> (f64, f64, f64) {
        let steps = self.lines.iter().flat_map(|l| l.data.steps.iter().copied());
        let (lo, hi) = steps.fold((u32::MAX, 0), |(lo, hi), s| (lo.min(s), hi.max(s)));
        let (x0, x1) = if lo > hi {
            (0.0, 1.0)
        } else if lo == hi {
            (f64::from(lo) - 0.5, f64::from(hi) + 0.5)
        } else {
            (f64::from(lo), f64::from(hi))
        };
        let top = self
            .lines
            .iter()
            .flat_map(|l| {
                let band = l.band && l.data.n > 1;
                l.data.mean.iter().zip(&l.data.sd).map(move |(m, sd)| if band { m + sd } else { *m })
            })
            .chain(self.hline.as_ref().map(|h| h.value))
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        (x0, x1, if top > 0.0 { top * 1.05 } else { 1.0 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(label: &str, values: &[f64]) -> Line {
        Line {
            label: label.into(),
            colour: RGBColor(0, 0, 255),
            width: 1,
            dashed: false,
            band: true,
            data: Averaged {
                steps: (1..=values.len() as u32).collect(),
                mean: values.to_vec(),
                sd: vec![0.0; values.len()],
                n: 1,
            },
        }
    }

    #[test]
    fn draws_title_axes_and_one_legend_text_per_line() {
        let chart = LineChart {
            title: "MAP error".into(),
            x_desc: "step".into(),
            y_desc: "error [m]".into(),
            lines: vec![line("fifo 0", &[3.0, 2.0, 1.0]), line("CF", &[2.0, 1.0, f64::NAN])],
            hline: Some(HLine { label: "bound".into(), value: 4.0 }),
            markers: vec![],
        };
        let texts = crate::report::plots::svg_texts(&chart.draw().unwrap());
        for text in ["MAP error", "step", "error [m]", "fifo 0", "CF", "bound"] {
            assert_eq!(texts.iter().filter(|t| *t == text).count(), 1, "{text} in {texts:?}");
        }
    }

    #[test]
    fn extent_covers_bands_and_bound_and_survives_nothing() {
        let mut l = line("a", &[1.0, 2.0]);
        l.data.sd = vec![0.0, 1.0];
        l.data.n = 2;
        let chart =
            LineChart { title: "t".into(), x_desc: "x".into(), y_desc: "y".into(), lines: vec![l], hline: None, markers: vec![] };
        assert_eq!(chart.extent(), (1.0, 2.0, 3.0 * 1.05));
        let empty = LineChart { lines: vec![], ..chart };
        assert_eq!(empty.extent(), (0.0, 1.0, 1.0));
    }
}
