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
use plots::lines::{HLine, Line, LineChart};
use plots::pdf::{Panel, PdfFigure};
use plots::PlotError;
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
    let mut w = Writer { dir, files: Vec::new(), figures: Vec::new() };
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

    for (metric, file, title, y) in [
        (Metric::Error, "error", "MAP estimate error", "MAP error [m]"),
        (Metric::Entropy, "entropy", "Entropy of each PDF", "entropy [nats]"),
    ] {
        let targets = first.n_targets();
        let which = if targets > 1 { "mean over targets; " } else { "" };
        let chart = agent_chart(&records, metric, None, format!("{title}: {name}{cf_suffix}"), y);
        w.svg(
            &format!("{file}.svg"),
            &format!("{title} per agent and CF ({which}one line per agent per estimator)"),
            chart.draw(),
        )?;
        if targets > 1 {
            for t in first.run.targets.iter().map(|t| t.id) {
                let chart =
                    agent_chart(&records, metric, Some(t), format!("{title}, target {t}: {name}{cf_suffix}"), y);
                w.svg(&format!("{file}_t{t}.svg"), &format!("{title} of target {t}"), chart.draw())?;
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
    };
    w.svg(
        "bytes.svg",
        "bytes each agent sent per out-link at each step, mean over agents, per estimator",
        chart.draw(),
    )?;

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
    };
    w.svg("cb_size.svg", "CB pairs, max and mean over agents, against the Corollary 4 bound", chart.draw())?;

    let trial = if records.len() > 1 { " (first trial)" } else { "" };
    let svg = plots::topology::draw(&format!("Links up at each step: {name}{trial}"), &first.topology, first.run.steps);
    w.svg("topology.svg", "which directed links were up at each step", svg)?;

    pdf_figures(&mut w, first, options, trial)?;
    plan_figures::write(&mut w, &records, options, &suffix)?;

    let table = metrics::average_facts(&records.iter().map(metrics::facts).collect::<Vec<_>>());
    let text = summary_md::render(&records, &table, bound, &w.figures);
    w.file("summary.md", text.as_bytes())?;
    Ok(Report { dir: w.dir, files: w.files, trials: records.len() })
}

/// Collects the files as they are written.
struct Writer {
    dir: PathBuf,
    files: Vec<PathBuf>,
    /// (file, what it shows), for summary.md.
    figures: Vec<(String, String)>,
}

impl Writer {
    fn svg(&mut self, file: &str, what: &str, svg: Result<String, PlotError>) -> Result<(), ReportError> {
        let svg = svg.map_err(|source| ReportError::Plot { file: file.to_owned(), source })?;
        self.file(file, svg.as_bytes())?;
        self.figures.push((file.to_owned(), what.to_owned()));
        Ok(())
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
    LineChart { title, x_desc: "step".into(), y_desc: y.into(), lines, hline: None }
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
        let file = format!("pdf_a{agent}_k{step}.svg");
        w.svg(
            &file,
            &format!("agent {agent}'s PDF at step {step} with the truth, the robots and the links up"),
            fig.draw(),
        )?;
    }
    Ok(())
}
