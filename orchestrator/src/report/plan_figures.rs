//! The planning figures (chapter 4): `trajectories.svg` (Figs. 4.4, 4.8),
//! `trace_p.svg` (Fig. 4.5) and `clearance.svg`, written when the record
//! has `plans.csv`. Over trials, the trajectories are the first trial's and
//! the curves are means with a band of one standard deviation.

use std::collections::BTreeMap;

use super::metrics;
use record::load::Plans;
use super::plots::field::{FieldFigure, ObstacleTrack, RobotTrack, Snapshot, TargetTrack};
use super::plots::lines::{HLine, Line, LineChart};
use record::Loaded;
use super::{plan_facts, plots, Options, ReportError, Writer};

/// The steps to draw the sensing domains at: the ones asked for (each must
/// have a plan), or four evenly spaced from the first plan to the last.
pub fn snapshot_steps(plans: &Plans, asked: Option<&[u32]>) -> Result<Vec<u32>, ReportError> {
    let Some((lo, hi)) = plans.step_range() else {
        return Ok(Vec::new());
    };
    if let Some(asked) = asked {
        let have: std::collections::BTreeSet<u32> = plans.rows.iter().map(|r| r.step).collect();
        if let Some(&step) = asked.iter().find(|s| !have.contains(s)) {
            return Err(ReportError::NoPlan { step, first: lo, last: hi });
        }
        return Ok(asked.to_vec());
    }
    let mut steps: Vec<u32> =
        (0..4u32).map(|i| lo + ((f64::from(hi - lo) * f64::from(i) / 3.0).round() as u32)).collect();
    steps.dedup();
    Ok(steps)
}

/// Writes the three figures for `records` (whose first has plans).
pub(super) fn write(w: &mut Writer, records: &[Loaded], options: &Options, suffix: &str) -> Result<(), ReportError> {
    let first = &records[0];
    let Some(plans) = &first.plans else {
        return Ok(());
    };
    let name = &first.run.name;
    let steps = snapshot_steps(plans, options.plan_steps.as_deref())?;
    let trial = if records.len() > 1 { " (first trial)" } else { "" };
    let mut fig = trajectories(first, plans, &steps, format!("Trajectories: {name}{trial}"));
    fig.targets.extend(super::people::person_tracks(&first.dir, &steps));
    fig.rings.extend(super::people::person_rings(&first.dir, &steps));
    let at = steps.iter().map(u32::to_string).collect::<Vec<_>>().join(", ");
    w.figure(
        "trajectories",
        &format!(
            "the field with the obstacles, each robot's and target's path, and at steps {at} the sensing domains and planned paths"
        ),
        &fig,
    )?;

    let all: Vec<&Plans> = records.iter().filter_map(|r| r.plans.as_ref()).collect();
    let colours = agent_colours(first);
    let trace = metrics::average(&all.iter().map(|p| plan_facts::trace_p(p)).collect::<Vec<_>>());
    if !trace.is_empty() {
        let chart = LineChart {
            title: format!("Trace of the Kalman covariance: {name}{suffix}"),
            x_desc: "step".into(),
            y_desc: "tr(P) [m^2]".into(),
            lines: robot_lines(&trace, &colours),
            hline: None,
            markers: super::event_markers(first),
        };
        w.figure("trace_p", "tr(P) of each tracking robot's Kalman filter against the step", &chart)?;
    }
    let clearance = metrics::average(&all.iter().map(|p| plan_facts::clearance(p)).collect::<Vec<_>>());
    if !clearance.is_empty() {
        let safe = plans.planning.as_ref().and_then(|p| p.safe_distance);
        let chart = LineChart {
            title: format!("Distance to the nearest obstacle: {name}{suffix}"),
            x_desc: "step".into(),
            y_desc: "clearance [m]".into(),
            lines: robot_lines(&clearance, &colours),
            hline: safe.map(|value| HLine { label: "safe distance".into(), value }),
            markers: super::event_markers(first),
        };
        w.figure(
            "clearance",
            "each planned robot's distance to the nearest obstacle boundary, against the safe distance",
            &chart,
        )?;
    }
    if let Some(chart) = super::people::distance_chart(&first.dir, format!("Distance to the person: {name}{trial}")) {
        w.figure("follow_distance", "the follower's distance to the person against the comfort and safe distances (Fig. 5.10)", &chart)?;
    }
    Ok(())
}

/// A hue per robot, by its place among the run's agents.
fn agent_colours(record: &Loaded) -> BTreeMap<u16, plotters::style::RGBColor> {
    record.agent_ids().into_iter().enumerate().map(|(i, a)| (a, plots::estimator_colour(i))).collect()
}

fn robot_lines(
    curves: &BTreeMap<u16, metrics::Averaged>,
    colours: &BTreeMap<u16, plotters::style::RGBColor>,
) -> Vec<Line> {
    curves
        .iter()
        .map(|(a, data)| Line {
            label: format!("robot {a}"),
            colour: colours.get(a).copied().unwrap_or(plots::CF_COLOUR),
            width: 2,
            dashed: false,
            band: true,
            data: data.clone(),
        })
        .collect()
}

/// The field figure of one record at `steps`.
pub fn trajectories(record: &Loaded, plans: &Plans, steps: &[u32], title: String) -> FieldFigure {
    let g = record.run.grid;
    let colours = agent_colours(record);
    let mut poses = plans.poses.clone();
    poses.sort_by_key(|p| (p.agent, p.step));
    let robots = record
        .agent_ids()
        .into_iter()
        .map(|a| {
            let mine: Vec<_> = poses.iter().filter(|p| p.agent == a).collect();
            let domain = plans.sensors.get(&a).and_then(|s| s.domain());
            let snapshots = steps
                .iter()
                .filter_map(|&step| {
                    let p = mine.iter().find(|p| p.step == step)?;
                    Some(Snapshot {
                        step,
                        pose: (p.x, p.y, p.theta),
                        domain,
                        planned: plans.paths.get(&(step, a)).cloned().unwrap_or_default(),
                    })
                })
                .collect();
            RobotTrack {
                label: format!("robot {a}"),
                colour: colours.get(&a).copied().unwrap_or(plots::CF_COLOUR),
                path: mine.iter().map(|p| (p.x, p.y)).collect(),
                snapshots,
            }
        })
        .collect();
    let mut truth = record.truth.clone();
    truth.sort_by_key(|t| (t.target, t.step));
    let targets = record
        .run
        .targets
        .iter()
        .map(|t| {
            let mine: Vec<_> = truth.iter().filter(|r| r.target == t.id).collect();
            TargetTrack {
                label: format!("target {}", t.id),
                path: mine.iter().map(|r| (r.x, r.y)).collect(),
                at: mine.iter().filter(|r| steps.contains(&r.step)).map(|r| (r.x, r.y)).collect(),
            }
        })
        .collect();
    let obstacles = plans
        .obstacles
        .iter()
        .filter_map(|o| {
            let outline = o.outline()?;
            let centres: Centres =
                plans.obstacle_at.iter().filter(|((_, id), _)| *id == o.id).map(|((s, _), c)| (*s, *c)).collect();
            let moving = o.moving();
            let at = if moving {
                steps.iter().filter_map(|s| centres.get(s).copied()).collect()
            } else {
                centres.values().next().copied().into_iter().collect()
            };
            Some(ObstacleTrack { outline, at, path: centres.into_values().collect(), moving })
        })
        .collect();
    FieldFigure { title, field: (g.x_min, g.x_max, g.y_min, g.y_max), robots, targets, obstacles, rings: Vec::new() }
}

/// An obstacle's centre by step.
type Centres = BTreeMap<u32, (f64, f64)>;

#[cfg(test)]
mod tests {
    use std::path::Path;

    use record::csv_file::to_bytes;
    use record::{estimates, obstacles, plan_paths, plans, robots, topology, truth};

    use super::*;

    /// A two-robot record of `steps` steps: robot 0 tracks (tr(P) halves
    /// each step), robot 1 searches; one static and one moving obstacle.
    fn write_record(dir: &Path, steps: u32, seed: u64) {
        std::fs::create_dir_all(dir).unwrap();
        let run = serde_json::json!({
            "name": "synthetic", "seed": seed, "steps": steps,
            "grid": { "x_min": 0.0, "x_max": 20.0, "y_min": 0.0, "y_max": 10.0, "nx": 20, "ny": 10 },
            "estimators": ["fifo"],
            "agents": [
                { "id": 0, "pid": 1, "sensor": { "kind": "linear_fov", "cov": [1, 0, 0, 1], "max_range": 3.0, "fov": 1.0 } },
                { "id": 1, "pid": 2, "sensor": { "kind": "binary", "det_cov": [4, 0, 0, 4], "peak": 0.9 } }
            ],
            "targets": [{ "id": 0, "motion": { "kind": "static" } }],
            "planning": { "planner": "search", "dt": 0.5, "horizon": 2, "safe_distance": 1.0 },
            "obstacles": [
                { "id": 0, "shape": "rectangle", "size": [2.0, 1.0], "motion": { "kind": "static", "at": [10.0, 5.0] } },
                { "id": 1, "shape": "circle", "radius": 0.5, "motion": { "kind": "linear" } }
            ]
        });
        std::fs::write(dir.join("run.json"), run.to_string()).unwrap();
        let (mut truth, mut robots, mut estimates, mut plans, mut paths, mut obstacles) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for k in 1..=steps {
            let x = f64::from(k);
            truth.push(truth::Row { step: k, target: 0, x: 15.0, y: 5.0 });
            obstacles.push(obstacles::Row { step: k, obstacle: 0, x: 10.0, y: 5.0 });
            obstacles.push(obstacles::Row { step: k, obstacle: 1, x, y: 8.0 });
            for a in 0..2u16 {
                let y = 2.0 + 4.0 * f64::from(a);
                robots.push(robots::Row { step: k, agent: a, x, y, theta: 0.0 });
                estimates.push(estimates::Row {
                    step: k,
                    agent: i64::from(a),
                    estimator: "fifo".into(),
                    map_x: 15.0,
                    map_y: 5.0,
                    mean_x: 15.0,
                    mean_y: 5.0,
                    entropy: 1.0,
                    error: 1.0 / x,
                    ..Default::default()
                });
                plans.push(plans::Row {
                    step: k,
                    agent: a,
                    planner: if a == 0 { "tracking" } else { "search" }.into(),
                    next_x: x + 1.0,
                    next_y: y,
                    speed: 1.0,
                    objective: 0.5,
                    iterations: 3,
                    solve_us: 100 * k + u32::from(a),
                    fallbacks: k / 4,
                    clearance: Some(3.0 - 0.1 * x),
                    detected: k >= 3 && (a == 0 || k % 2 == 0),
                    tr_p: (a == 0).then(|| 200.0 / 2f64.powi(k as i32)),
                    components: 1,
                    localised: k == steps,
                    ..Default::default()
                });
                for i in 1..=2 {
                    paths.push(plan_paths::Row { step: k, agent: a, i, x: x + i as f64, y });
                }
            }
        }
        let csv = |file: &str, bytes: Vec<u8>| std::fs::write(dir.join(file), bytes).unwrap();
        csv("truth.csv", to_bytes(truth::HEADER, &truth).unwrap());
        csv("robots.csv", to_bytes(robots::HEADER, &robots).unwrap());
        csv("topology.csv", to_bytes::<topology::Row>(topology::HEADER, &[]).unwrap());
        csv("estimates.csv", to_bytes(estimates::HEADER, &estimates).unwrap());
        csv("plans.csv", to_bytes(plans::HEADER, &plans).unwrap());
        csv("plan_paths.csv", to_bytes(plan_paths::HEADER, &paths).unwrap());
        csv("obstacles.csv", to_bytes(obstacles::HEADER, &obstacles).unwrap());
        std::fs::write(dir.join("events.jsonl"), "").unwrap();
    }

    #[test]
    fn a_planned_record_gets_the_three_figures_and_a_table_per_trial() {
        let dir = std::env::temp_dir().join(format!("report-plans-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        write_record(&dir.join("trial-000"), 10, 1);
        write_record(&dir.join("trial-001"), 7, 2);
        let report = crate::report::write(&dir, &Options::default());
        let texts =
            |f: &str| crate::report::plots::svg_texts(&std::fs::read_to_string(dir.join("report").join(f)).unwrap());
        let result = report.map(|r| {
            let names: Vec<String> =
                r.files.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
            let md = std::fs::read_to_string(dir.join("report/summary.md")).unwrap();
            (names, texts("trajectories.svg"), texts("trace_p.svg"), texts("clearance.svg"), md)
        });
        let _ = std::fs::remove_dir_all(&dir);
        let (names, traj, trace, clear, md) = result.unwrap();
        for f in ["trajectories.svg", "trace_p.svg", "clearance.svg", "summary.md"] {
            assert!(names.iter().any(|n| n == f), "{f} in {names:?}");
        }
        // Trajectories of the first trial (10 steps): 1, 4, 7, 10.
        for t in [
            "robot 0",
            "robot 1",
            "target 0",
            "obstacle",
            "obstacle path",
            "sensing domain",
            "planned path",
            "k=4",
            "k=10",
        ] {
            assert_eq!(
                traj.iter().filter(|s| *s == t).count(),
                if t.starts_with("k=") { 2 } else { 1 },
                "{t} in {traj:?}"
            );
        }
        // tr(P) only for the tracking robot; so one line, no legend.
        assert!(trace.iter().any(|s| s.contains("mean of 2 trials")), "{trace:?}");
        assert!(!trace.iter().any(|s| s == "robot 1"), "{trace:?}");
        for t in ["robot 0", "robot 1", "safe distance", "clearance [m]"] {
            assert_eq!(clear.iter().filter(|s| *s == t).count(), 1, "{t} in {clear:?}");
        }
        // No summary.json: computed from plans.csv, one row per trial.
        // Trial 0, robot 1: detected at 4, 6, 8, 10 of steps 4..10: 4 of 7.
        assert!(md.contains("plans.csv where the run wrote no summary"), "{md}");
        assert!(md.contains("| 0 | 0 | tracking | 3 | 10 | 100% | 2.000 | 500 | 1000 | 2 | - |"), "{md}");
        assert!(md.contains("| 0 | 1 | search | 4 | 10 | 57% | 2.000 | 501 | 1001 | 2 | - |"), "{md}");
        assert!(md.contains("| 1 | 1 | search | 4 | 7 | 50% | 2.300 | 401 | 701 | 1 | - |"), "{md}");
    }

    #[test]
    fn default_steps_are_four_evenly_spaced_and_asked_ones_must_exist() {
        let row = |step| record::plans::Row { step, planner: "tracking".into(), solve_us: 1, ..Default::default() };
        let p = Plans { rows: (1..=120).map(row).collect(), ..Plans::default() };
        assert_eq!(snapshot_steps(&p, None).unwrap(), [1, 41, 80, 120]);
        assert_eq!(snapshot_steps(&p, Some(&[5, 6])).unwrap(), [5, 6]);
        assert!(matches!(
            snapshot_steps(&p, Some(&[121])),
            Err(ReportError::NoPlan { step: 121, first: 1, last: 120 })
        ));
        let short = Plans { rows: vec![row(3), row(4)], ..Plans::default() };
        assert_eq!(snapshot_steps(&short, None).unwrap(), [3, 4]);
    }
}
