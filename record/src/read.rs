//! Reading a record folder back: each file as its typed rows. Columns are
//! matched by header name (RECORD.md lets writers add columns), a last
//! line cut short by a kill is dropped, and every failure names the file
//! (and line) so a broken record can be fixed by hand.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;

pub use crate::error::ReadError;
use crate::error::io_at;
use crate::npy::{self, Array2};
use crate::{csv_file, estimates, events, measurements, obstacles, plan_paths, plans, robots, topology, truth};
use crate::{RunInfo, Summary};

/// The recorded PDFs of one (estimator, agent, step), one file per target.
pub type PdfFiles = BTreeMap<u16, PathBuf>;

/// Where the `.npy` PDFs are: keyed by (estimator, agent, step).
pub type PdfIndex = BTreeMap<(String, i64, u32), PdfFiles>;

/// A record folder, read a file at a time.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordDir {
    dir: PathBuf,
}

impl RecordDir {
    /// The record in `dir`; nothing is read until asked for.
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self { dir: dir.into() }
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn path(&self, file: &str) -> PathBuf {
        self.dir.join(file)
    }

    /// `run.json`.
    pub fn run(&self) -> Result<RunInfo, ReadError> {
        read_json(&self.path("run.json"))
    }

    /// `summary.json`; None when the run died before writing it.
    pub fn summary(&self) -> Result<Option<Summary>, ReadError> {
        let path = self.path("summary.json");
        if path.exists() {
            read_json(&path).map(Some)
        } else {
            Ok(None)
        }
    }

    pub fn truth(&self) -> Result<Vec<truth::Row>, ReadError> {
        self.csv("truth.csv")
    }

    pub fn robots(&self) -> Result<Vec<robots::Row>, ReadError> {
        self.csv("robots.csv")
    }

    pub fn topology(&self) -> Result<Vec<topology::Row>, ReadError> {
        self.csv("topology.csv")
    }

    pub fn measurements(&self) -> Result<Vec<measurements::Row>, ReadError> {
        self.csv("measurements.csv")
    }

    pub fn estimates(&self) -> Result<Vec<estimates::Row>, ReadError> {
        self.csv("estimates.csv")
    }

    /// `plans.csv`; None for a run without planned robots or obstacles.
    pub fn plans(&self) -> Result<Option<Vec<plans::Row>>, ReadError> {
        let path = self.path("plans.csv");
        if path.exists() {
            csv_file::read(&path).map(Some)
        } else {
            Ok(None)
        }
    }

    pub fn plan_paths(&self) -> Result<Vec<plan_paths::Row>, ReadError> {
        self.csv("plan_paths.csv")
    }

    pub fn obstacles(&self) -> Result<Vec<obstacles::Row>, ReadError> {
        self.csv("obstacles.csv")
    }

    /// `events.jsonl`, one JSON object per event.
    pub fn events(&self) -> Result<Vec<serde_json::Value>, ReadError> {
        events::read(&self.path("events.jsonl"))
    }

    /// Any CSV of the record (`aggregate.csv` of trials too) as rows `T`.
    pub fn csv<T: DeserializeOwned>(&self, file: &str) -> Result<Vec<T>, ReadError> {
        csv_file::read(&self.path(file))
    }

    /// One PDF: `pdf/<estimator>/a<agent>_t<target>_k<step>.npy`, which
    /// must have the grid's shape `(ny, nx)`.
    pub fn pdf(&self, estimator: &str, agent: i64, target: u16, step: u32, ny: usize, nx: usize) -> Result<Array2, ReadError> {
        npy::read(&self.path("pdf").join(estimator).join(npy::file_name(agent, target, step)), ny, nx)
    }

    /// Every PDF file of `pdf/`, by name; other files are ignored. No
    /// `pdf/` folder is an empty index.
    pub fn pdfs(&self) -> Result<PdfIndex, ReadError> {
        let pdf_dir = self.path("pdf");
        let mut index = PdfIndex::new();
        if !pdf_dir.exists() {
            return Ok(index);
        }
        for est in std::fs::read_dir(&pdf_dir).map_err(io_at(&pdf_dir))? {
            let est = est.map_err(io_at(&pdf_dir))?;
            let est_path = est.path();
            if !est_path.is_dir() {
                continue;
            }
            let estimator = est.file_name().to_string_lossy().into_owned();
            for file in std::fs::read_dir(&est_path).map_err(io_at(&est_path))? {
                let file = file.map_err(io_at(&est_path))?;
                let name = file.file_name().to_string_lossy().into_owned();
                if let Some((agent, target, step)) = npy::parse_file_name(&name) {
                    index.entry((estimator.clone(), agent, step)).or_default().insert(target, file.path());
                }
            }
        }
        Ok(index)
    }
}

fn read_json<T: DeserializeOwned>(path: &Path) -> Result<T, ReadError> {
    let text = std::fs::read_to_string(path).map_err(io_at(path))?;
    serde_json::from_str(&text).map_err(|source| ReadError::Json { path: path.to_owned(), source })
}

/// Finds the records in `dir`: `dir` itself, or else its `trial-*/`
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

    #[test]
    fn trials_are_found_in_order_and_a_record_is_itself() {
        let dir = std::env::temp_dir().join(format!("record-trials-{}", std::process::id()));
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
        let dir = std::env::temp_dir().join(format!("record-read-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("run.json"), r#"{"steps": 5, "agents": [], "targets": []}"#).unwrap();
        let r = RecordDir::new(&dir);
        let err = r.run().unwrap_err();
        let summary = r.summary();
        let _ = std::fs::remove_dir_all(&dir);
        assert!(matches!(err, ReadError::Json { .. }), "{err}");
        let cause = std::error::Error::source(&err).map(ToString::to_string).unwrap_or_default();
        assert!(cause.contains("grid"), "{cause}");
        assert!(matches!(summary, Ok(None)));
    }
}
