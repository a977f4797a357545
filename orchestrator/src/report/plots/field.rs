//! The field seen from above (Figs. 4.4, 4.8): obstacles, each robot's and
//! target's path, and at a few steps each robot's sensing domain, its pose
//! and the path it planned then.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{draw_legend, number, Draw, LegendEntry, Output, PlotError, Swatch, FONT, LABEL_SIZE, TICK_SIZE, TITLE_SIZE};
use record::run_info::{Domain, Outline};

/// A robot at one of the chosen steps.
#[derive(Debug, Clone)]
pub struct Snapshot {
    pub step: u32,
    pub pose: (f64, f64, f64),
    pub domain: Option<Domain>,
    /// The positions planned at this step for the next H steps.
    pub planned: Vec<(f64, f64)>,
}

#[derive(Debug, Clone)]
pub struct RobotTrack {
    pub label: String,
    pub colour: RGBColor,
    pub path: Vec<(f64, f64)>,
    pub snapshots: Vec<Snapshot>,
}

#[derive(Debug, Clone)]
pub struct TargetTrack {
    pub label: String,
    pub path: Vec<(f64, f64)>,
    /// Where it was at the chosen steps.
    pub at: Vec<(f64, f64)>,
}

#[derive(Debug, Clone)]
pub struct ObstacleTrack {
    pub outline: Outline,
    /// Centres to draw it at: once for a static obstacle, at each chosen
    /// step for a moving one.
    pub at: Vec<(f64, f64)>,
    /// Its centre at every step (drawn for a moving one).
    pub path: Vec<(f64, f64)>,
    pub moving: bool,
}

/// A circle of `radius` about `centre`, as the comfort and safe
/// distances around the person are drawn at the chosen steps (Figs. 5.4,
/// 5.10); one legend entry per `label`.
#[derive(Debug, Clone, PartialEq)]
pub struct Ring {
    pub label: String,
    pub centre: (f64, f64),
    pub radius: f64,
    pub colour: RGBColor,
}

#[derive(Debug, Clone)]
pub struct FieldFigure {
    pub title: String,
    /// The field: (x_min, x_max, y_min, y_max).
    pub field: (f64, f64, f64, f64),
    pub robots: Vec<RobotTrack>,
    pub targets: Vec<TargetTrack>,
    pub obstacles: Vec<ObstacleTrack>,
    pub rings: Vec<Ring>,
}

const PLOT_H: u32 = 620;
const LEGEND_W: u32 = 230;
const ROW: i32 = 20;
const OBSTACLE: RGBColor = RGBColor(110, 110, 110);
const TARGET: RGBColor = RGBColor(0, 0, 0);
/// Legend colour of the domains and planned paths, drawn in each robot's
/// own colour.
const NEUTRAL: RGBColor = RGBColor(90, 90, 90);

impl FieldFigure {
    /// One entry per kind of series drawn.
    pub fn legend(&self) -> Vec<LegendEntry> {
        let mut out: Vec<LegendEntry> = self
            .robots
            .iter()
            .map(|r| LegendEntry {
                label: r.label.clone(),
                swatch: Swatch::Line { colour: r.colour, width: 2, dashed: false },
            })
            .collect();
        out.extend(self.targets.iter().map(|t| LegendEntry {
            label: t.label.clone(),
            swatch: Swatch::Line { colour: TARGET, width: 2, dashed: true },
        }));
        if !self.obstacles.is_empty() {
            out.push(LegendEntry { label: "obstacle".into(), swatch: Swatch::Band { colour: OBSTACLE } });
        }
        if self.obstacles.iter().any(|o| o.moving) {
            out.push(LegendEntry {
                label: "obstacle path".into(),
                swatch: Swatch::Line { colour: OBSTACLE, width: 1, dashed: false },
            });
        }
        let mut seen: Vec<&str> = Vec::new();
        for r in &self.rings {
            if !seen.contains(&r.label.as_str()) {
                seen.push(&r.label);
                out.push(LegendEntry { label: r.label.clone(), swatch: Swatch::Line { colour: r.colour, width: 1, dashed: false } });
            }
        }
        let snaps = self.robots.iter().flat_map(|r| &r.snapshots);
        if snaps.clone().any(|s| s.domain.is_some()) {
            out.push(LegendEntry { label: "sensing domain".into(), swatch: Swatch::Band { colour: NEUTRAL } });
        }
        if snaps.clone().any(|s| !s.planned.is_empty()) {
            out.push(LegendEntry { label: "planned path".into(), swatch: Swatch::Ring { colour: NEUTRAL } });
        }
        out
    }

    /// (x_min, x_max, y_min, y_max): the field, grown to hold every point
    /// drawn.
    pub fn extent(&self) -> (f64, f64, f64, f64) {
        let (mut x0, mut x1, mut y0, mut y1) = self.field;
        let points = self
            .robots
            .iter()
            .flat_map(|r| r.path.iter().chain(r.snapshots.iter().flat_map(|s| &s.planned)))
            .chain(self.targets.iter().flat_map(|t| &t.path))
            .chain(self.obstacles.iter().flat_map(|o| &o.path));
        for &(x, y) in points.filter(|(x, y)| x.is_finite() && y.is_finite()) {
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
        if x1 <= x0 {
            x1 = x0 + 1.0;
        }
        if y1 <= y0 {
            y1 = y0 + 1.0;
        }
        (x0, x1, y0, y1)
    }

    /// The SVG text: the plot as near to the field's aspect as fits.
    pub fn draw(&self) -> Result<String, PlotError> {
        super::to_svg(self)
    }
}

impl Draw for FieldFigure {
    fn size(&self) -> (u32, u32) {
        let (x0, x1, y0, y1) = self.extent();
        let plot_w = ((f64::from(PLOT_H) * (x1 - x0) / (y1 - y0)).round() as u32).clamp(320, 1100);
        (plot_w + 90 + LEGEND_W, (PLOT_H + 110).max(90 + ROW as u32 * self.legend().len() as u32))
    }

    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, _output: Output) -> Result<(), PlotError> {
        let legend = self.legend();
        let (x0, x1, y0, y1) = self.extent();
        let (width, _) = self.size();
        {
            let body = root.titled(&self.title, (FONT, TITLE_SIZE))?;
            let (plot, side) = body.split_horizontally(width - LEGEND_W);
            let mut chart = ChartBuilder::on(&plot)
                .margin(12)
                .x_label_area_size(45)
                .y_label_area_size(60)
                .build_cartesian_2d(x0..x1, y0..y1)?;
            chart
                .configure_mesh()
                .x_desc("x [m]")
                .y_desc("y [m]")
                .axis_desc_style((FONT, LABEL_SIZE))
                .label_style((FONT, TICK_SIZE))
                .x_label_formatter(&|v| number(*v))
                .y_label_formatter(&|v| number(*v))
                .light_line_style(WHITE.mix(0.0))
                .bold_line_style(BLACK.mix(0.06))
                .draw()?;
            let (fx0, fx1, fy0, fy1) = self.field;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(fx0, fy0), (fx1, fy0), (fx1, fy1), (fx0, fy1), (fx0, fy0)],
                BLACK.stroke_width(1),
            )))?;
            for o in &self.obstacles {
                if o.moving {
                    chart.draw_series(LineSeries::new(o.path.clone(), OBSTACLE.mix(0.6).stroke_width(1)))?;
                }
                for &c in &o.at {
                    let shape = outline(o.outline, c);
                    chart.draw_series(std::iter::once(Polygon::new(shape.clone(), OBSTACLE.mix(0.35).filled())))?;
                    chart.draw_series(std::iter::once(PathElement::new(closed(shape), OBSTACLE.stroke_width(1))))?;
                }
            }
            for t in &self.targets {
                chart.draw_series(DashedLineSeries::new(t.path.clone(), 5, 4, TARGET.stroke_width(2)))?;
                chart.draw_series(t.at.iter().map(|&p| Cross::new(p, 5, TARGET.stroke_width(2))))?;
            }
            for r in &self.rings {
                chart.draw_series(std::iter::once(PathElement::new(closed(disc(r.centre, r.radius)), r.colour.stroke_width(1))))?;
            }
            for r in &self.robots {
                chart.draw_series(LineSeries::new(r.path.clone(), r.colour.stroke_width(2)))?;
            }
            let label = (FONT, TICK_SIZE).into_font().color(&BLACK).pos(Pos::new(HPos::Left, VPos::Bottom));
            for r in &self.robots {
                for s in &r.snapshots {
                    let (x, y, theta) = s.pose;
                    if let Some(d) = s.domain {
                        let shape = domain(d, (x, y, theta));
                        chart.draw_series(std::iter::once(Polygon::new(shape.clone(), r.colour.mix(0.15).filled())))?;
                        chart
                            .draw_series(std::iter::once(PathElement::new(closed(shape), r.colour.stroke_width(1))))?;
                    }
                    chart.draw_series(s.planned.iter().map(|&p| Circle::new(p, 3, r.colour.stroke_width(1))))?;
                    chart.draw_series(std::iter::once(Circle::new((x, y), 5, r.colour.filled())))?;
                    chart.draw_series(std::iter::once(Text::new(format!("k={}", s.step), (x, y), label.clone())))?;
                }
            }
            if !legend.is_empty() {
                draw_legend(&side, &legend, (8, 30), ROW)?;
            }
            Ok(())
        }
    }
}

fn closed(mut shape: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    if let Some(&first) = shape.first() {
        shape.push(first);
    }
    shape
}

fn disc((x, y): (f64, f64), r: f64) -> Vec<(f64, f64)> {
    (0..72).map(|i| f64::from(i) * std::f64::consts::TAU / 72.0).map(|a| (x + r * a.cos(), y + r * a.sin())).collect()
}

/// An obstacle's outline about its centre `c`.
pub fn outline(o: Outline, c: (f64, f64)) -> Vec<(f64, f64)> {
    match o {
        Outline::Circle(r) => disc(c, r),
        Outline::Rectangle(w, h) => {
            let (hw, hh) = (w / 2.0, h / 2.0);
            vec![(c.0 - hw, c.1 - hh), (c.0 + hw, c.1 - hh), (c.0 + hw, c.1 + hh), (c.0 - hw, c.1 + hh)]
        }
    }
}

/// A sensing domain at pose (x, y, theta): a sector's apex and arc, or a
/// disc.
pub fn domain(d: Domain, (x, y, theta): (f64, f64, f64)) -> Vec<(f64, f64)> {
    match d {
        Domain::Sector { range, fov } if fov < std::f64::consts::TAU => {
            const ARC: u32 = 24;
            let start = theta - fov / 2.0;
            std::iter::once((x, y))
                .chain((0..=ARC).map(|i| {
                    let a = start + fov * f64::from(i) / f64::from(ARC);
                    (x + range * a.cos(), y + range * a.sin())
                }))
                .collect()
        }
        Domain::Sector { range, .. } | Domain::Disc(range) => disc((x, y), range),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn figure() -> FieldFigure {
        FieldFigure {
            title: "Trajectories".into(),
            field: (0.0, 50.0, 0.0, 50.0),
            robots: vec![RobotTrack {
                label: "robot 0".into(),
                colour: RGBColor(31, 119, 180),
                path: vec![(5.0, 5.0), (6.0, 6.0), (60.0, 7.0)],
                snapshots: vec![Snapshot {
                    step: 1,
                    pose: (5.0, 5.0, 0.0),
                    domain: Some(Domain::Sector { range: 5.0, fov: 1.0 }),
                    planned: vec![(6.0, 6.0), (7.0, 7.0)],
                }],
            }],
            targets: vec![TargetTrack { label: "target 0".into(), path: vec![(40.0, 38.0), (39.0, 37.0)], at: vec![] }],
            obstacles: vec![ObstacleTrack {
                outline: Outline::Circle(1.0),
                at: vec![(28.0, 20.0)],
                path: vec![(28.0, 20.0), (29.0, 21.0)],
                moving: true,
            }],
            rings: vec![
                Ring { label: "comfort distance".into(), centre: (40.0, 38.0), radius: 2.8, colour: RGBColor(0, 128, 0) },
                Ring { label: "comfort distance".into(), centre: (39.0, 37.0), radius: 2.8, colour: RGBColor(0, 128, 0) },
            ],
        }
    }

    #[test]
    fn draws_title_axes_legend_and_step_labels() {
        let texts = crate::report::plots::svg_texts(&figure().draw().unwrap());
        let want = [
            "Trajectories",
            "x [m]",
            "y [m]",
            "robot 0",
            "target 0",
            "obstacle",
            "obstacle path",
            "sensing domain",
            "planned path",
            "k=1",
            "comfort distance",
        ];
        for t in want {
            assert_eq!(texts.iter().filter(|s| *s == t).count(), 1, "{t} in {texts:?}");
        }
    }

    #[test]
    fn a_ring_is_drawn_as_a_circle_of_its_radius() {
        // Two rings of 2.8 m: their paths in the SVG, one legend entry
        // (checked above); the drawn circle spans 5.6 m of the x axis.
        let svg = figure().draw().unwrap();
        assert!(svg.matches("stroke=\"#008000\"").count() >= 3, "two rings and a legend swatch");
        let d = disc((40.0, 38.0), 2.8);
        let (lo, hi) = d.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
        assert!((hi - lo - 5.6).abs() < 1e-9);
    }

    #[test]
    fn the_extent_holds_the_field_and_everything_outside_it() {
        assert_eq!(figure().extent(), (0.0, 60.0, 0.0, 50.0));
    }

    #[test]
    fn a_sector_spans_the_field_of_view_about_the_heading() {
        let s = domain(Domain::Sector { range: 2.0, fov: std::f64::consts::FRAC_PI_2 }, (1.0, 1.0, 0.0));
        assert_eq!(s[0], (1.0, 1.0));
        let (first, last) = (s[1], s[s.len() - 1]);
        let r = std::f64::consts::SQRT_2;
        assert!((first.0 - (1.0 + r)).abs() < 1e-12 && (first.1 - (1.0 - r)).abs() < 1e-12, "{first:?}");
        assert!((last.0 - (1.0 + r)).abs() < 1e-12 && (last.1 - (1.0 + r)).abs() < 1e-12, "{last:?}");
        for p in &s[1..] {
            assert!(((p.0 - 1.0).hypot(p.1 - 1.0) - 2.0).abs() < 1e-12);
        }
    }

    #[test]
    fn a_rectangle_is_centred() {
        assert_eq!(
            outline(Outline::Rectangle(4.0, 2.0), (10.0, 10.0)),
            [(8.0, 9.0), (12.0, 9.0), (12.0, 11.0), (8.0, 11.0)]
        );
    }
}
