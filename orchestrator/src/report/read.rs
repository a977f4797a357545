//! Loading a run record (RECORD.md) into typed rows. Columns are found by
//! header name, since the contract lets writers add columns; every parse
//! failure names the file and line so a broken record can be fixed by hand.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::Deserialize;

/// Why a record could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// A file could not be opened or read.
    #[error("reading {path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A JSON file (`run.json`, `summary.json`) is malformed or lacks a key
    /// the report needs.
    #[error("{path}: not the JSON the record should hold")]
    Json {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    /// A line of `events.jsonl` is not a JSON object.
    #[error("{path}:{line}: not a JSON object")]
    JsonLine {
        path: PathBuf,
        line: usize,
        #[source]
        source: serde_json::Error,
    },
    /// A CSV header lacks a column the contract requires.
    #[error("{path}: the header has no column `{column}`")]
    MissingColumn { path: PathBuf, column: &'static str },
    /// A CSV row is short, or a field does not parse.
    #[error("{path}:{line}: {message}")]
    Csv { path: PathBuf, line: usize, message: String },
    /// A PDF file is not a float64 C-order `.npy` of the grid's shape.
    #[error("{path}: {message}")]
    Npy { path: PathBuf, message: String },
    /// The folder holds neither `run.json` nor `trial-*/` records.
    #[error("{0}: not a run record (no run.json) and no trial-*/ records in it")]
    NotARecord(PathBuf),
}

fn io_at(path: &Path) -> impl FnOnce(std::io::Error) -> ReadError + '_ {
    move |source| ReadError::Io { path: path.to_owned(), source }
}

/// `run.json`'s `grid`: cell `(ix, iy)` spans
/// `[x_min + ix*dx, x_min + (ix+1)*dx)`, likewise in y.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct Grid {
    pub x_min: f64,
    pub x_max: f64,
    pub y_min: f64,
    pub y_max: f64,
    pub nx: usize,
    pub ny: usize,
}

impl Grid {
    pub fn dx(&self) -> f64 {
        (self.x_max - self.x_min) / self.nx as f64
    }

    pub fn dy(&self) -> f64 {
        (self.y_max - self.y_min) / self.ny as f64
    }
}

/// One entry of `run.json`'s `agents`.
#[derive(Debug, Clone, Deserialize)]
pub struct AgentInfo {
    pub id: u16,
    #[serde(default)]
    pub estimators: Vec<String>,
}

/// One entry of `run.json`'s `targets`.
#[derive(Debug, Clone, Deserialize)]
pub struct TargetInfo {
    pub id: u16,
}

/// What the report needs of `run.json` (the rest is ignored).
#[derive(Debug, Clone, Deserialize)]
pub struct RunInfo {
    #[serde(default)]
    pub name: String,
    pub steps: u32,
    #[serde(default)]
    pub seed: u64,
    pub grid: Grid,
    pub agents: Vec<AgentInfo>,
    pub targets: Vec<TargetInfo>,
    /// The scenario's estimators, in its order (CF is not listed).
    #[serde(default)]
    pub estimators: Vec<String>,
}

/// One entry of `summary.json`'s `agents_lost`.
#[derive(Debug, Clone, Deserialize)]
pub struct LostAgent {
    pub agent: u16,
    pub step: u32,
    #[serde(default)]
    pub code: Option<i32>,
    #[serde(default)]
    pub signal: Option<i32>,
}

/// `summary.json`'s `topology`: the connectivity figures of Definition 1.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct TopologySummary {
    #[serde(default)]
    pub frequently_jointly_strongly_connected: Option<bool>,
    #[serde(default)]
    pub interval_bound_t_u: Option<u32>,
    #[serde(default)]
    pub dissemination_bound_n_t_u: Option<u32>,
}

/// `summary.json`'s `messages`.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct MessageSummary {
    #[serde(default)]
    pub accepted: u64,
    #[serde(default)]
    pub dropped_link_down: u64,
    #[serde(default)]
    pub rejected: u64,
}

/// What the report needs of `summary.json`.
#[derive(Debug, Clone, Deserialize)]
pub struct Summary {
    #[serde(default)]
    pub steps_completed: u32,
    #[serde(default)]
    pub wall_time_s: Option<f64>,
    #[serde(default)]
    pub agents_lost: Vec<LostAgent>,
    #[serde(default)]
    pub topology: Option<TopologySummary>,
    #[serde(default)]
    pub messages: Option<MessageSummary>,
}

/// A row of `truth.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthRow {
    pub step: u32,
    pub target: u16,
    pub x: f64,
    pub y: f64,
}

/// A row of `robots.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotRow {
    pub step: u32,
    pub agent: u16,
    pub x: f64,
    pub y: f64,
}

/// A row of `topology.csv`: the directed link `from -> to` was up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct LinkRow {
    pub step: u32,
    pub from: u16,
    pub to: u16,
}

/// A row of `estimates.csv`, the columns the report uses. CF has
/// `agent == -1`.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimateRow {
    pub step: u32,
    pub agent: i64,
    pub estimator: String,
    pub target: u16,
    pub entropy: f64,
    pub error: f64,
    pub cb_pairs: u32,
    pub sent_bytes: u64,
}

/// The recorded PDFs of one (estimator, agent, step), one file per target.
pub type PdfFiles = BTreeMap<u16, PathBuf>;

/// Where the `.npy` PDFs are: keyed by (estimator, agent, step).
pub type PdfIndex = BTreeMap<(String, i64, u32), PdfFiles>;

/// A whole run record, loaded.
#[derive(Debug, Clone)]
pub struct Record {
    pub dir: PathBuf,
    pub run: RunInfo,
    /// `None` when the run died before writing it.
    pub summary: Option<Summary>,
    pub truth: Vec<TruthRow>,
    pub robots: Vec<RobotRow>,
    pub topology: Vec<LinkRow>,
    pub estimates: Vec<EstimateRow>,
    pub events: Vec<serde_json::Value>,
    pub pdfs: PdfIndex,
    /// The planning files, when the run had planned robots or obstacles.
    pub plans: Option<super::plans::Plans>,
}

impl Record {
    /// Loads the record in `dir`. A missing `summary.json` is allowed (a
    /// run cut short by a crash); every other file is required.
    pub fn load(dir: &Path) -> Result<Record, ReadError> {
        let run: RunInfo = read_json(&dir.join("run.json"))?;
        let summary_path = dir.join("summary.json");
        let summary = if summary_path.exists() { Some(read_json(&summary_path)?) } else { None };
        Ok(Record {
            dir: dir.to_owned(),
            summary,
            truth: read_csv(&dir.join("truth.csv"), &["step", "target", "x", "y"], |f| {
                Ok(TruthRow { step: f.get(0)?, target: f.get(1)?, x: f.get(2)?, y: f.get(3)? })
            })?,
            robots: read_csv(&dir.join("robots.csv"), &["step", "agent", "x", "y"], |f| {
                Ok(RobotRow { step: f.get(0)?, agent: f.get(1)?, x: f.get(2)?, y: f.get(3)? })
            })?,
            topology: read_csv(&dir.join("topology.csv"), &["step", "from", "to"], |f| {
                Ok(LinkRow { step: f.get(0)?, from: f.get(1)?, to: f.get(2)? })
            })?,
            estimates: read_csv(
                &dir.join("estimates.csv"),
                &["step", "agent", "estimator", "target", "entropy", "error", "cb_pairs", "sent_bytes"],
                |f| {
                    Ok(EstimateRow {
                        step: f.get(0)?,
                        agent: f.get(1)?,
                        estimator: f.get(2)?,
                        target: f.get(3)?,
                        entropy: f.get(4)?,
                        error: f.get(5)?,
                        cb_pairs: f.get(6)?,
                        sent_bytes: f.get(7)?,
                    })
                },
            )?,
            events: read_jsonl(&dir.join("events.jsonl"))?,
            pdfs: index_pdfs(&dir.join("pdf"))?,
            plans: super::plans::load(dir)?,
            run,
        })
    }

    /// The agent ids of the run, in order.
    pub fn agent_ids(&self) -> Vec<u16> {
        self.run.agents.iter().map(|a| a.id).collect()
    }

    /// The estimators that wrote rows, in the scenario's order (CF not
    /// included); names the scenario did not list follow, sorted.
    pub fn estimators(&self) -> Vec<String> {
        let mut names: Vec<String> = self.run.estimators.clone();
        let mut extra: Vec<&String> =
            self.estimates.iter().map(|e| &e.estimator).filter(|n| n.as_str() != super::CF).collect();
        extra.sort();
        extra.dedup();
        for n in extra {
            if !names.contains(n) {
                names.push(n.clone());
            }
        }
        names
    }

    /// The last step with any estimate (0 for an empty record).
    pub fn last_step(&self) -> u32 {
        self.estimates.iter().map(|e| e.step).max().unwrap_or(0)
    }

    /// The number of targets of the run.
    pub fn n_targets(&self) -> usize {
        self.run.targets.len()
    }
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, ReadError> {
    let text = std::fs::read_to_string(path).map_err(io_at(path))?;
    serde_json::from_str(&text).map_err(|source| ReadError::Json { path: path.to_owned(), source })
}

fn read_jsonl(path: &Path) -> Result<Vec<serde_json::Value>, ReadError> {
    let text = std::fs::read_to_string(path).map_err(io_at(path))?;
    complete_lines(&text)
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|source| ReadError::JsonLine { path: path.to_owned(), line: i + 1, source })
        })
        .collect()
}

/// The lines of `text` that end in a newline. The record writes each row
/// with its newline; a run killed mid-write can leave a last line cut
/// short, and that row is dropped rather than failing the whole report.
fn complete_lines(text: &str) -> impl Iterator<Item = &str> {
    text.split_inclusive('\n').filter(|l| l.ends_with('\n')).map(|l| l.trim_end_matches(['\n', '\r']))
}

/// One CSV row's fields, in the order of the columns asked for.
pub struct Fields<'a> {
    values: Vec<&'a str>,
    names: &'a [&'static str],
}

impl Fields<'_> {
    /// The `i`-th asked-for column, parsed.
    pub fn get<T: FromStr>(&self, i: usize) -> Result<T, String> {
        let v = self.values[i];
        v.parse().map_err(|_| format!("column {}: `{v}` is not a {}", self.names[i], short_type_name::<T>()))
    }
}

fn short_type_name<T>() -> &'static str {
    let full = std::any::type_name::<T>();
    full.rsplit("::").next().unwrap_or(full)
}

/// Reads a header-first CSV (never quoted, as the record writes it),
/// picking `columns` by name and handing each row's fields, in that order,
/// to `parse`.
pub fn read_csv<T>(
    path: &Path,
    columns: &'static [&'static str],
    parse: impl Fn(&Fields<'_>) -> Result<T, String>,
) -> Result<Vec<T>, ReadError> {
    let text = std::fs::read_to_string(path).map_err(io_at(path))?;
    parse_csv(path, &text, columns, parse)
}

fn parse_csv<T>(
    path: &Path,
    text: &str,
    columns: &'static [&'static str],
    parse: impl Fn(&Fields<'_>) -> Result<T, String>,
) -> Result<Vec<T>, ReadError> {
    let mut lines = complete_lines(text);
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let index: Vec<usize> = columns
        .iter()
        .map(|c| {
            header.iter().position(|h| h == c).ok_or(ReadError::MissingColumn { path: path.to_owned(), column: c })
        })
        .collect::<Result<_, _>>()?;
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        // Line 1 is the header.
        let lineno = i + 2;
        if line.is_empty() {
            continue;
        }
        let all: Vec<&str> = line.split(',').collect();
        if all.len() != header.len() {
            return Err(ReadError::Csv {
                path: path.to_owned(),
                line: lineno,
                message: format!("{} fields, the header has {}", all.len(), header.len()),
            });
        }
        let fields = Fields { values: index.iter().map(|&j| all[j]).collect(), names: columns };
        rows.push(parse(&fields).map_err(|message| ReadError::Csv { path: path.to_owned(), line: lineno, message })?);
    }
    Ok(rows)
}

/// `pdf/<estimator>/a<agent>_t<target>_k<step>.npy`, by name; other files
/// are ignored. No `pdf/` folder is an empty index.
fn index_pdfs(pdf_dir: &Path) -> Result<PdfIndex, ReadError> {
    let mut index = PdfIndex::new();
    if !pdf_dir.exists() {
        return Ok(index);
    }
    for est in std::fs::read_dir(pdf_dir).map_err(io_at(pdf_dir))? {
        let est = est.map_err(io_at(pdf_dir))?;
        let est_path = est.path();
        if !est_path.is_dir() {
            continue;
        }
        let estimator = est.file_name().to_string_lossy().into_owned();
        for file in std::fs::read_dir(&est_path).map_err(io_at(&est_path))? {
            let file = file.map_err(io_at(&est_path))?;
            let name = file.file_name().to_string_lossy().into_owned();
            if let Some((agent, target, step)) = parse_pdf_name(&name) {
                index.entry((estimator.clone(), agent, step)).or_default().insert(target, file.path());
            }
        }
    }
    Ok(index)
}

/// `a<agent>_t<target>_k<step>.npy` -> (agent, target, step).
pub fn parse_pdf_name(name: &str) -> Option<(i64, u16, u32)> {
    let rest = name.strip_prefix('a')?.strip_suffix(".npy")?;
    let (agent, rest) = rest.split_once("_t")?;
    let (target, step) = rest.split_once("_k")?;
    Some((agent.parse().ok()?, target.parse().ok()?, step.parse().ok()?))
}

/// Finds the records to report on: `dir` itself, or else its `trial-*/`
/// subfolders that hold a `run.json`, in name order.
pub fn record_dirs(dir: &Path) -> Result<Vec<PathBuf>, ReadError> {
    if dir.join("run.json").exists() {
        return Ok(vec![dir.to_owned()]);
    }
    let entries = std::fs::read_dir(dir).map_err(io_at(dir))?;
    let mut trials = Vec::new();
    for e in entries {
        let e = e.map_err(io_at(dir))?;
        let p = e.path();
        if e.file_name().to_string_lossy().starts_with("trial-") && p.join("run.json").exists() {
            trials.push(p);
        }
    }
    trials.sort();
    if trials.is_empty() {
        return Err(ReadError::NotARecord(dir.to_owned()));
    }
    Ok(trials)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(text: &str) -> Result<Vec<LinkRow>, ReadError> {
        parse_csv(Path::new("topology.csv"), text, &["step", "from", "to"], |f| {
            Ok(LinkRow { step: f.get(0)?, from: f.get(1)?, to: f.get(2)? })
        })
    }

    #[test]
    fn columns_are_found_by_name_in_any_order() {
        let got = rows("to,extra,step,from\n1,x,3,0\n").unwrap();
        assert_eq!(got, [LinkRow { step: 3, from: 0, to: 1 }]);
    }

    #[test]
    fn a_bad_field_names_file_line_and_column() {
        let err = rows("step,from,to\n1,0,1\n2,zero,1\n").unwrap_err();
        assert_eq!(err.to_string(), "topology.csv:3: column from: `zero` is not a u16");
        assert!(matches!(err, ReadError::Csv { line: 3, .. }));
    }

    #[test]
    fn a_short_row_is_an_error() {
        let err = rows("step,from,to\n1,0\n").unwrap_err();
        assert!(matches!(err, ReadError::Csv { line: 2, .. }), "{err}");
    }

    #[test]
    fn a_missing_column_is_named() {
        let err = rows("step,from\n1,0\n").unwrap_err();
        assert!(matches!(err, ReadError::MissingColumn { column: "to", .. }), "{err}");
    }

    #[test]
    fn a_last_line_cut_short_is_dropped() {
        // A run killed mid-write: the last row has no newline.
        let got = rows("step,from,to\n1,0,1\n2,1").unwrap();
        assert_eq!(got.len(), 1);
    }

    #[test]
    fn pdf_names_parse_including_cf() {
        assert_eq!(parse_pdf_name("a0_t2_k10.npy"), Some((0, 2, 10)));
        assert_eq!(parse_pdf_name("a-1_t0_k50.npy"), Some((-1, 0, 50)));
        assert_eq!(parse_pdf_name("a0_t0_k1.npy.tmp"), None);
        assert_eq!(parse_pdf_name("notes.txt"), None);
    }

    #[test]
    fn trials_are_found_in_order_and_a_record_is_itself() {
        let dir = std::env::temp_dir().join(format!("report-trials-{}", std::process::id()));
        for sub in ["trial-001", "trial-000", "other", "trial-002-empty"] {
            std::fs::create_dir_all(dir.join(sub)).unwrap();
        }
        for sub in ["trial-001", "trial-000", "other"] {
            std::fs::write(dir.join(sub).join("run.json"), "{}").unwrap();
        }
        let found = record_dirs(&dir);
        let itself = record_dirs(&dir.join("other"));
        let empty = record_dirs(&dir.join("trial-002-empty"));
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(found.unwrap(), [dir.join("trial-000"), dir.join("trial-001")]);
        assert_eq!(itself.unwrap(), [dir.join("other")]);
        assert!(matches!(empty, Err(ReadError::NotARecord(_))));
    }

    #[test]
    fn run_json_needs_the_grid() {
        let path = std::env::temp_dir().join(format!("report-read-{}.json", std::process::id()));
        std::fs::write(&path, r#"{"steps": 5, "agents": [], "targets": []}"#).unwrap();
        let err = read_json::<RunInfo>(&path).unwrap_err();
        let _ = std::fs::remove_file(&path);
        assert!(matches!(err, ReadError::Json { .. }), "{err}");
        let cause = std::error::Error::source(&err).map(ToString::to_string).unwrap_or_default();
        assert!(cause.contains("grid"), "{cause}");
    }
}
