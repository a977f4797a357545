//! Which directed links were up when: a raster, step against link, a bar
//! wherever the link was up (consecutive steps merged into one bar).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{step_label, Draw, Output, PlotError, FONT, LABEL_SIZE, TICK_SIZE, TITLE_SIZE};
use record::topology::Row as LinkRow;

const ROW_H: u32 = 16;

/// Per directed link (from, to), its runs of consecutive steps up, each
/// (first step, last step).
pub type LinkRuns = Vec<((u16, u16), Vec<(u32, u32)>)>;

/// The directed links that were ever up, sorted, each with its runs.
pub fn link_runs(links: &[LinkRow]) -> LinkRuns {
    let mut by_link: std::collections::BTreeMap<(u16, u16), Vec<u32>> = Default::default();
    for l in links {
        by_link.entry((l.from, l.to)).or_default().push(l.step);
    }
    by_link
        .into_iter()
        .map(|(link, mut steps)| {
            steps.sort_unstable();
            steps.dedup();
            let mut runs: Vec<(u32, u32)> = Vec::new();
            for s in steps {
                match runs.last_mut() {
                    Some(r) if r.1 + 1 == s => r.1 = s,
                    _ => runs.push((s, s)),
                }
            }
            (link, runs)
        })
        .collect()
}

/// The raster of links up: `steps` is the run's length, so steps with no
/// link at all still show as empty columns.
pub struct TopologyFigure<'a> {
    pub title: &'a str,
    pub links: &'a [LinkRow],
    pub steps: u32,
}

/// The SVG text.
pub fn draw(title: &str, links: &[LinkRow], steps: u32) -> Result<String, PlotError> {
    super::to_svg(&TopologyFigure { title, links, steps })
}

impl Draw for TopologyFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 150 + ROW_H * link_runs(self.links).len().max(1) as u32)
    }

    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, _output: Output) -> Result<(), PlotError> {
        let (title, links, steps) = (self.title, self.links, self.steps);
        let runs = link_runs(links);
        let n = runs.len().max(1);
        let last = steps.max(links.iter().map(|l| l.step).max().unwrap_or(1)).max(1);
        let body = root.titled(title, (FONT, TITLE_SIZE))?;
        let names: Vec<String> = runs.iter().map(|((a, b), _)| format!("{a}->{b}")).collect();
        // Row i from the top is link i: the first link is drawn highest.
        let row_of = |i: usize| (n - 1 - i) as i32;
        let mut chart = ChartBuilder::on(&body)
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(0.5..f64::from(last) + 0.5, (0..n as i32 - 1).into_segmented())?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .x_desc("step")
            .y_desc("directed link (from->to)")
            .axis_desc_style((FONT, LABEL_SIZE))
            .label_style((FONT, TICK_SIZE))
            .x_labels(10)
            .x_label_formatter(&step_label)
            .y_labels(n + 1)
            .y_label_formatter(&|v| match v {
                SegmentValue::CenterOf(r) | SegmentValue::Exact(r) => {
                    let i = n as i32 - 1 - r;
                    usize::try_from(i).ok().and_then(|i| names.get(i)).cloned().unwrap_or_default()
                }
                SegmentValue::Last => String::new(),
            })
            .light_line_style(WHITE.mix(0.0))
            .bold_line_style(BLACK.mix(0.08))
            .draw()?;
        let colour = RGBColor(31, 119, 180);
        chart.draw_series(runs.iter().enumerate().flat_map(|(i, (_, rs))| {
            let r = row_of(i);
            rs.iter().map(move |&(a, b)| {
                Rectangle::new(
                    [(f64::from(a) - 0.45, SegmentValue::Exact(r)), (f64::from(b) + 0.45, SegmentValue::Exact(r + 1))],
                    colour.filled(),
                )
            })
        }))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn l(step: u32, from: u16, to: u16) -> LinkRow {
        LinkRow { step, from, to }
    }

    #[test]
    fn consecutive_steps_merge() {
        let r = link_runs(&[l(1, 0, 1), l(2, 0, 1), l(4, 0, 1), l(2, 1, 0)]);
        assert_eq!(r, [((0, 1), vec![(1, 2), (4, 4)]), ((1, 0), vec![(2, 2)])]);
    }

    #[test]
    fn every_link_is_labelled() {
        let svg = draw("Links", &[l(1, 0, 1), l(2, 1, 0), l(3, 2, 3)], 3).unwrap();
        let texts = crate::report::plots::svg_texts(&svg);
        for t in ["Links", "step", "directed link (from->to)", "0->1", "1->0", "2->3"] {
            assert!(texts.iter().any(|s| s == t), "{t} in {texts:?}");
        }
    }
}
