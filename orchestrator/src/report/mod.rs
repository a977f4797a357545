//! `swarm report RUN_DIR`: figures and a summary from a run record
//! (RECORD.md), written into `RUN_DIR/report/`. The model is chapter 3 of
//! the dissertation: MAP error and entropy per agent against CF (Figs. 3.4e-f,
//! 3.15), PDFs with the truth and the robots (Figs. 3.4a-d, 3.13), plus what
//! the links cost and carried.
//!
//! RUN_DIR is one record, or a folder of `trial-*/` records: then every
//! curve is the mean over the trials (with a band of one standard
//! deviation) and the PDFs and links are those of the first trial.
//!
//! A record with planned robots (`plans.csv`) also gets chapter 4's
//! figures: the trajectories with sensing domains and plans, tr(P) and the
//! clearance to obstacles, and a planning table in the summary.

pub mod metrics;
pub mod plan_facts;
pub mod plan_figures;
pub mod plan_summary;
pub mod tasks_summary;
pub mod plots;
pub mod people;
pub mod summary_md;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use metrics::{AgentKey, Averaged, Metric};
use plots::lines::{HLine, Line, LineChart, Marker};
use plots::pdf::{Panel, PdfFigure};
use plots::{Draw, PlotError};
use record::{Loaded, ReadError};

pub use record::CF;

/// What to draw beyond the defaults.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// The steps whose PDFs to draw; None: every step with a PDF of `agent`.
    pub steps: Option<Vec<u32>>,
    /// Whose PDFs to draw.
    pub agent: u16,
    /// The steps to draw the sensing domains and plans at in
    /// `trajectories.svg`; None: four evenly spaced, first to last.
    pub plan_steps: Option<Vec<u32>>,
}

/// Why the report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The record could not be read.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// A figure could not be drawn.
    #[error("drawing {file}")]
    Plot {
        file: String,
        #[source]
        source: PlotError,
    },
    /// The report folder or a file in it could not be written.
    #[error("writing {path}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// `--agent` names no agent of the run.
    #[error("no agent {agent} in the run (agents: {agents:?})")]
    NoAgent { agent: u16, agents: Vec<u16> },
    /// A step asked for has no PDF of the agent.
    #[error("no PDF of agent {agent} at step {step} (steps with one: {available:?})")]
    NoPdf { agent: u16, step: u32, available: Vec<u32> },
    /// A step asked for in the trajectories has no plan.
    #[error("no plan at step {step} (plans from step {first} to {last})")]
    NoPlan { step: u32, first: u32, last: u32 },
}

/// What was written.
#[derive(Debug, Clone)]
pub struct Report {
    /// `RUN_DIR/report`.
    pub dir: PathBuf,
    /// Every file written, in order.
    pub files: Vec<PathBuf>,
    /// How many records were averaged (1 for a single run).
    pub trials: usize,
}

/// Writes the report of the record (or trials) in `run_dir`.
pub fn write(run_dir: &Path, options: &Options) -> Result<Report, ReportError> {
    let records = record::read::record_dirs(run_dir)?.iter().map(|d| Loaded::load(d)).collect::<Result<Vec<_>, _>>()?;
    let dir = run_dir.join("report");
    std::fs::create_dir_all(&dir).map_err(|source| ReportError::Write { path: dir.clone(), source })?;
    let mut w = Writer { dir, files: Vec::new(), figures: Vec::new(), skipped: Vec::new() };
    let first = &records[0];
    let trials = |band: &str| {
        if records.len() > 1 {
            format!(" (mean of {} trials; {band} 1 s.d.)", records.len())
        } else {
            String::new()
        }
    };
    // Bands on every line of a few; on CF alone among a dozen agents.
    let (suffix, cf_suffix) = (trials("bands: \u{b1}"), trials("band: CF \u{b1}"));
    let name = &first.run.name;

    let markers = event_markers(first);
    let over = if records.len() > 1 { format!("agents; mean of {} trials", records.len()) } else { "agents".to_owned() };
    for (metric, file, title, y) in [
        (Metric::Error, "error", "MAP estimate error", "MAP error [m]"),
        (Metric::Entropy, "entropy", "Entropy of each PDF", "entropy [nats]"),
    ] {
        let targets = first.n_targets();
        let which = if targets > 1 { "mean over targets; " } else { "" };
        let mut chart = estimator_chart(&records, metric, None, format!("{title}: {name} (mean over {over}; band \u{b1}1 s.d.)"), y);
        chart.markers = markers.clone();
        w.figure(file, &format!("{title}: one line per estimator, the mean over {over} with a band of one s.d., and CF ({which}events marked)"), &chart)?;
        let mut chart = agent_chart(&records, metric, None, format!("{title} per agent: {name}{cf_suffix}"), y);
        chart.markers = markers.clone();
        w.figure(&format!("{file}_agents"), &format!("{title} per agent and CF ({which}one line per agent per estimator)"), &chart)?;
        if targets > 1 {
            for t in first.run.targets.iter().map(|t| t.id) {
                let mut chart =
                    estimator_chart(&records, metric, Some(t), format!("{title}, target {t}: {name} (mean over {over})"), y);
                chart.markers = markers.clone();
                w.figure(&format!("{file}_t{t}"), &format!("{title} of target {t}, per estimator"), &chart)?;
            }
        }
    }

    let bytes = metrics::average(&records.iter().map(metrics::bytes_per_link).collect::<Vec<_>>());
    let chart = LineChart {
        title: format!("Bytes sent per link per step, mean over agents: {name}{suffix}"),
        x_desc: "step".into(),
        y_desc: "bytes per link [B]".into(),
        lines: estimator_lines(first, &bytes, "", false),
        hline: None,
        markers: markers.clone(),
    };
    if chart.has_data() {
        w.figure("bytes", "bytes each agent sent per out-link at each step, mean over agents, per estimator", &chart)?;
    } else {
        w.skip("bytes", "no agent had a link up at any step");
    }

    let (max, mean): (Vec<_>, Vec<_>) = records.iter().map(metrics::cb_pairs).unzip();
    let (max, mean) = (metrics::average(&max), metrics::average(&mean));
    let bound = cb_bound(&records);
    let mut lines = estimator_lines(first, &max, " max", false);
    lines.extend(estimator_lines(first, &mean, " mean", true));
    let chart = LineChart {
        title: format!("Communication buffer size over agents: {name}{suffix}"),
        x_desc: "step".into(),
        y_desc: "CB size [pairs]".into(),
        lines,
        hline: bound.map(|b| HLine { label: format!("2N(N-1)T_u = {b}"), value: b as f64 }),
        markers,
    };
    if chart.has_data() {
        w.figure("cb_size", "CB pairs, max and mean over agents, against the Corollary 4 bound", &chart)?;
    } else {
        w.skip("cb_size", "no estimator keeps a communication buffer");
    }

    let trial = if records.len() > 1 { " (first trial)" } else { "" };
    if first.topology.is_empty() {
        w.skip("topology", "no link was up at any step");
    } else {
        let title = format!("Links up at each step: {name}{trial}");
        let fig = plots::topology::TopologyFigure { title: &title, links: &first.topology, steps: first.run.steps };
        w.figure("topology", "which directed links were up at each step", &fig)?;
    }

    pdf_figures(&mut w, first, options, trial)?;
    plan_figures::write(&mut w, &records, options, &suffix)?;

    let table = metrics::average_facts(&records.iter().map(metrics::facts).collect::<Vec<_>>());
    let mut text = summary_md::render(&records, &table, bound, &w.figures);
    if !w.skipped.is_empty() {
        text.push_str("\nNot drawn (nothing to show):\n\n");
        for (file, why) in &w.skipped {
            text.push_str(&format!("- `{file}`: {why}\n"));
        }
    }
    w.file("summary.md", text.as_bytes())?;
    Ok(Report { dir: w.dir, files: w.files, trials: records.len() })
}

/// Collects the files as they are written.
struct Writer {
    dir: PathBuf,
    files: Vec<PathBuf>,
    /// (file, what it shows), for summary.md.
    figures: Vec<(String, String)>,
    /// (file, why not), figures left out for having nothing to show.
    skipped: Vec<(String, String)>,
}

impl Writer {
    /// `<stem>.svg` and `<stem>.png` of one figure.
    fn figure(&mut self, stem: &str, what: &str, figure: &impl Draw) -> Result<(), ReportError> {
        let file = format!("{stem}.svg");
        let svg = plots::to_svg(figure).map_err(|source| ReportError::Plot { file: file.clone(), source })?;
        self.file(&file, svg.as_bytes())?;
        let png_file = format!("{stem}.png");
        let png = plots::to_png(figure).map_err(|source| ReportError::Plot { file: png_file.clone(), source })?;
        self.file(&png_file, &png)?;
        self.figures.push((file, what.to_owned()));
        Ok(())
    }

    fn skip(&mut self, stem: &str, why: &str) {
        self.skipped.push((format!("{stem}.svg"), why.to_owned()));
    }

    fn file(&mut self, file: &str, bytes: &[u8]) -> Result<(), ReportError> {
        let path = self.dir.join(file);
        std::fs::write(&path, bytes).map_err(|source| ReportError::Write { path: path.clone(), source })?;
        self.files.push(path);
        Ok(())
    }
}

/// Error or entropy: one line per agent per estimator, agents in an
/// estimator's hue, and CF in black on top.
fn agent_chart(records: &[Loaded], metric: Metric, target: Option<u16>, title: String, y: &str) -> LineChart {
    let curves = metrics::average(&records.iter().map(|r| metrics::per_agent(r, metric, target)).collect::<Vec<_>>());
    let first = &records[0];
    let agents = first.agent_ids();
    let estimators = first.estimators();
    let mut lines = Vec::new();
    for (i, est) in estimators.iter().enumerate() {
        for (j, a) in agents.iter().enumerate() {
            let key = AgentKey { estimator: est.clone(), agent: i64::from(*a) };
            if let Some(data) = curves.get(&key) {
                // One estimator: a hue per agent. Several: a hue per
                // estimator, its agents in shades of it.
                let colour = if estimators.len() == 1 {
                    plots::estimator_colour(j)
                } else {
                    plots::agent_colour(i, j, agents.len())
                };
                lines.push(Line {
                    label: key.label(),
                    colour,
                    width: 1,
                    dashed: false,
                    band: false,
                    data: data.clone(),
                });
            }
        }
    }
    let cf = AgentKey { estimator: CF.into(), agent: record::CF_AGENT };
    if let Some(data) = curves.get(&cf) {
        lines.push(Line {
            label: cf.label(),
            colour: plots::CF_COLOUR,
            width: 3,
            dashed: false,
            band: true,
            data: data.clone(),
        });
    }
    LineChart { title, x_desc: "step".into(), y_desc: y.into(), lines, hline: None, markers: Vec::new() }
}

/// Error or entropy: one line per estimator, the mean over every agent
/// (and trial) at each step with a band of one standard deviation over
/// them, estimators told apart by hue and dash; CF in black.
fn estimator_chart(records: &[Loaded], metric: Metric, target: Option<u16>, title: String, y: &str) -> LineChart {
    // One sample per (record, agent): estimator -> curve.
    let samples: Vec<BTreeMap<String, metrics::Curve>> = records
        .iter()
        .flat_map(|r| metrics::per_agent(r, metric, target))
        .map(|(key, curve)| BTreeMap::from([(key.estimator, curve)]))
        .collect();
    let curves = metrics::average(&samples);
    let mut lines = estimator_lines(&records[0], &curves, "", false);
    for (i, l) in lines.iter_mut().enumerate() {
        // Alternate solid and dashed, so a line on top of another shows.
        l.dashed = i % 2 == 1;
        l.width = if i % 2 == 1 { 3 } else { 2 };
    }
    if let Some(data) = curves.get(CF) {
        lines.push(Line { label: "CF".into(), colour: plots::CF_COLOUR, width: 2, dashed: false, band: true, data: data.clone() });
    }
    LineChart { title, x_desc: "step".into(), y_desc: y.into(), lines, hline: None, markers: Vec::new() }
}

/// The events worth a mark on a curve: the live and scheduled actions
/// that change the links or the processes, and agents lost unasked.
pub fn event_markers(record: &Loaded) -> Vec<Marker> {
    let mut out = Vec::new();
    let mut killed = std::collections::BTreeSet::new();
    for e in &record.events {
        let step = e["step"].as_u64().and_then(|s| u32::try_from(s).ok()).unwrap_or(0);
        match e["event"].as_str() {
            Some("control") => {
                let action = e["action"].as_str().unwrap_or("?");
                if matches!(action, "pause" | "resume" | "status") {
                    continue;
                }
                let args = e["detail"].as_object().and_then(|d| d.values().next()).cloned().unwrap_or_default();
                let n = |k: &str| args.get(k).and_then(|v| v.as_u64());
                let label = match (n("a"), n("b"), n("agent")) {
                    (Some(a), Some(b), _) => format!("{action} {a}-{b}"),
                    (_, _, Some(agent)) => {
                        if action == "kill" {
                            killed.insert((agent, step));
                        }
                        format!("{action} {agent}")
                    }
                    _ => action.to_owned(),
                };
                out.push(Marker { step: e["effective_step"].as_u64().map_or(step, |s| s as u32), label });
            }
            Some("agent_exit") if e["lost"] == true && step > 0 => {
                let agent = e["agent"].as_u64().unwrap_or(0);
                if !killed.contains(&(agent, step)) && !killed.contains(&(agent, step.saturating_sub(1))) {
                    out.push(Marker { step, label: format!("lost {agent}") });
                }
            }
            _ => {}
        }
    }
    out
}

/// One line per estimator, in its hue, labelled "<estimator><suffix>".
fn estimator_lines(first: &Loaded, curves: &BTreeMap<String, Averaged>, suffix: &str, dashed: bool) -> Vec<Line> {
    first
        .estimators()
        .iter()
        .enumerate()
        .filter_map(|(i, est)| {
            let data = curves.get(est)?.clone();
            Some(Line {
                label: format!("{est}{suffix}"),
                colour: plots::estimator_colour(i),
                width: 2,
                dashed,
                band: true,
                data,
            })
        })
        .collect()
}

/// Corollary 4's bound on the CB, 2N(N-1)T_u pairs, when the topology had
/// a T_u; over trials, the largest.
fn cb_bound(records: &[Loaded]) -> Option<u64> {
    records
        .iter()
        .filter_map(|r| {
            let t_u = r.summary.as_ref()?.topology.as_ref()?.interval_bound_t_u?;
            let n = r.run.agents.len() as u64;
            Some(2 * n * n.saturating_sub(1) * u64::try_from(t_u).ok()?)
        })
        .max()
}

/// `pdf_a<agent>_k<step>.svg` for each step asked for.
fn pdf_figures(w: &mut Writer, record: &Loaded, options: &Options, trial: &str) -> Result<(), ReportError> {
    let agent = options.agent;
    let agents = record.agent_ids();
    if !agents.contains(&agent) {
        return Err(ReportError::NoAgent { agent, agents });
    }
    let a = i64::from(agent);
    let estimators = record.estimators();
    let mut available: Vec<u32> =
        record.pdfs.keys().filter(|(e, ag, _)| *ag == a && estimators.contains(e)).map(|(_, _, s)| *s).collect();
    available.sort_unstable();
    available.dedup();
    let steps = options.steps.clone().unwrap_or_else(|| available.clone());
    let g = record.run.grid;
    let targets = record.n_targets();
    for &step in &steps {
        if !available.contains(&step) {
            return Err(ReportError::NoPdf { agent, step, available });
        }
        let mut panels = Vec::new();
        let sources =
            estimators.iter().map(|e| (e.clone(), a)).chain(std::iter::once((CF.to_owned(), record::CF_AGENT)));
        for (est, who) in sources {
            let Some(files) = record.pdfs.get(&(est.clone(), who, step)) else { continue };
            let mut mass = vec![0.0; g.nx * g.ny];
            for path in files.values() {
                let pdf = record::npy::read(path, g.ny, g.nx)?;
                for (m, v) in mass.iter_mut().zip(&pdf.data) {
                    *m += v;
                }
            }
            let caption = if who == a { format!("{est}, agent {agent}") } else { "CF".to_owned() };
            panels.push(Panel { caption, mass });
        }
        let sum = if targets > 1 { format!(", sum over {targets} targets") } else { String::new() };
        let fig = PdfFigure {
            title: format!("Agent {agent}'s PDF at step {step}{sum}: {}{trial}", record.run.name),
            grid: g,
            panels,
            truth: record.truth.iter().filter(|t| t.step == step).map(|t| (t.x, t.y)).collect(),
            robots: record.robots.iter().filter(|r| r.step == step).map(|r| (r.agent, r.x, r.y)).collect(),
            links: record.topology.iter().filter(|l| l.step == step).map(|l| (l.from, l.to)).collect(),
            agent,
            step,
        };
        w.figure(
            &format!("pdf_a{agent}_k{step}"),
            &format!("agent {agent}'s PDF at step {step} with the truth, the robots and the links up"),
            &fig,
        )?;
    }
    Ok(())
}
