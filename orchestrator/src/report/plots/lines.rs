//! Curves against the step: MAP error, entropy, bytes per link, CB size.
//! Each curve may be a mean over trials, drawn with a band of one standard
//! deviation either side when more than one trial is behind it.

use plotters::prelude::*;

use super::{draw_legend, step_label, svg, LegendEntry, PlotError, Swatch, FONT, LABEL_SIZE, TICK_SIZE, TITLE_SIZE};
use crate::report::metrics::Averaged;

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
}

const WIDTH: u32 = 1000;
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
        let legend = self.legend();
        // Tall enough for the legend, however many agents.
        let height = 560.max(90 + ROW as u32 * legend.len() as u32);
        svg((WIDTH, height), |root| {
            let body = root.titled(&self.title, (FONT, TITLE_SIZE))?;
            let (plot, side) = body.split_horizontally(WIDTH - LEGEND_WIDTH);
            self.draw_plot(&plot)?;
            if legend.len() > 1 {
                draw_legend(&side, &legend, (8, 30), ROW)?;
            }
            Ok(())
        })
    }

    fn draw_plot(&self, area: &super::SvgArea<'_>) -> Result<(), PlotError> {
        let (x0, x1, y1) = self.extent();
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, 0.0..y1)?;
        chart
            .configure_mesh()
            .x_desc(self.x_desc.as_str())
            .y_desc(self.y_desc.as_str())
            .axis_desc_style((FONT, LABEL_SIZE))
            .label_style((FONT, TICK_SIZE))
            .x_label_formatter(&step_label)
            .y_label_formatter(&|v| super::number(*v))
            .light_line_style(WHITE.mix(0.0))
            .bold_line_style(BLACK.mix(0.08))
            .draw()?;
        // Bands first, so every line stays on top of every band.
        for l in self.lines.iter().filter(|l| l.band && l.data.n > 1) {
            let pts: Vec<(f64, f64, f64)> = l
                .data
                .steps
                .iter()
                .zip(l.data.mean.iter().zip(&l.data.sd))
                .filter(|(_, (m, sd))| m.is_finite() && sd.is_finite())
                .map(|(s, (m, sd))| (f64::from(*s), (m - sd).max(0.0), m + sd))
                .collect();
            let polygon: Vec<(f64, f64)> =
                pts.iter().map(|p| (p.0, p.2)).chain(pts.iter().rev().map(|p| (p.0, p.1))).collect();
            chart.draw_series(std::iter::once(Polygon::new(polygon, l.colour.mix(0.12).filled())))?;
        }
        for l in &self.lines {
            let style = l.colour.stroke_width(l.width);
            let pts: Vec<(f64, f64)> = l.data.points().filter(|(_, y)| y.is_finite()).collect();
            if l.dashed {
                chart.draw_series(DashedLineSeries::new(pts, 6, 4, style))?;
            } else {
                chart.draw_series(LineSeries::new(pts, style))?;
            }
        }
        if let Some(h) = &self.hline {
            chart.draw_series(DashedLineSeries::new(
                [(x0, h.value), (x1, h.value)],
                8,
                5,
                super::BOUND_COLOUR.stroke_width(2),
            ))?;
        }
        Ok(())
    }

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
            LineChart { title: "t".into(), x_desc: "x".into(), y_desc: "y".into(), lines: vec![l], hline: None };
        assert_eq!(chart.extent(), (1.0, 2.0, 3.0 * 1.05));
        let empty = LineChart { lines: vec![], ..chart };
        assert_eq!(empty.extent(), (0.0, 1.0, 1.0));
    }
}
