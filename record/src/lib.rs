//! The run record of RECORD.md: a contract that tests and outside tools
//! read. One module per file kind, each with the serde type of its rows
//! (or of the whole file, for `run.json` and `summary.json`); [`Record`]
//! and [`planning::PlanRecord`] write them, [`read`] reads them back, and
//! [`figures`] computes the final figures from the rows, for the live
//! score and the report alike.
//!
//! Each step's rows of a file are written in one `write_all`, each event
//! line in one, PDFs and JSON files aside and renamed: a record cut short
//! by a crash parses up to its last complete step.

pub mod aggregate;
pub mod csv_file;
pub mod error;
pub mod estimates;
pub mod events;
pub mod figures;
pub mod format;
pub mod load;
pub mod measurements;
pub mod npy;
pub mod obstacles;
pub mod plan_paths;
pub mod planning;
pub mod plans;
pub mod read;
pub mod robots;
pub mod run_info;
pub mod summary;
pub mod topology;
pub mod truth;

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use protocol::sensor::Reading;
use protocol::{GridSpec, Pose, Vec2};

use csv_file::CsvFile;
use error::at;
use events::EventFile;

pub use error::{ReadError, RecordError};
pub use estimates::{EstimateRow, HEADER as ESTIMATES_HEADER};
pub use load::Loaded;
pub use read::RecordDir;
pub use run_info::RunInfo;
pub use summary::Summary;

/// The estimator name the centralised baseline is recorded under.
pub const CF: &str = "cf";
/// The agent id of the centralised baseline in the record.
pub const CF_AGENT: i64 = -1;

/// The writer of a run's record (the planning files: [`planning`]).
pub struct Record {
    dir: PathBuf,
    truth: CsvFile<truth::Row>,
    robots: CsvFile<robots::Row>,
    topology: CsvFile<topology::Row>,
    measurements: CsvFile<measurements::Row>,
    estimates: CsvFile<estimates::Row>,
    events: EventFile,
}

impl Record {
    pub fn create(dir: &Path) -> Result<Self, RecordError> {
        fs::create_dir_all(dir.join("pdf")).map_err(at(dir))?;
        Ok(Self {
            dir: dir.to_owned(),
            truth: CsvFile::create(dir, "truth.csv", truth::HEADER)?,
            robots: CsvFile::create(dir, "robots.csv", robots::HEADER)?,
            topology: CsvFile::create(dir, "topology.csv", topology::HEADER)?,
            measurements: CsvFile::create(dir, "measurements.csv", measurements::HEADER)?,
            estimates: CsvFile::create(dir, "estimates.csv", estimates::HEADER)?,
            events: EventFile::create(dir)?,
        })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn write_json(&self, name: &str, value: &serde_json::Value) -> Result<(), RecordError> {
        let path = self.dir.join(name);
        let text = serde_json::to_string_pretty(value).unwrap_or_default();
        // Write then rename, so a reader never sees half a file.
        let tmp = self.dir.join(format!(".{name}.tmp"));
        let written = fs::write(&tmp, text + "\n").map_err(at(&tmp)).and_then(|()| fs::rename(&tmp, &path).map_err(at(&path)));
        if written.is_err() {
            // A full disk must not leave a half-written temp file behind.
            let _ = fs::remove_file(&tmp);
        }
        written
    }

    pub fn truth(&mut self, step: u32, target: usize, p: Vec2) -> Result<(), RecordError> {
        let target = self.id(target, "truth.csv")?;
        self.truth.row(&truth::Row { step, target, x: p.x, y: p.y })
    }

    pub fn robot(&mut self, step: u32, agent: usize, p: Pose) -> Result<(), RecordError> {
        let agent = self.id(agent, "robots.csv")?;
        self.robots.row(&robots::Row { step, agent, x: p.x, y: p.y, theta: p.theta })
    }

    /// An index as the agent or target id it is (ids are `u16`).
    fn id(&self, i: usize, file: &str) -> Result<u16, RecordError> {
        u16::try_from(i).map_err(|_| RecordError {
            path: self.dir.join(file),
            source: std::io::Error::new(std::io::ErrorKind::InvalidInput, format!("id {i} is beyond u16")),
        })
    }

    pub fn link(&mut self, step: u32, from: u16, to: u16) -> Result<(), RecordError> {
        self.topology.row(&topology::Row { step, from, to })
    }

    pub fn measurement(&mut self, step: u32, agent: u16, target: u16, r: &Reading) -> Result<(), RecordError> {
        self.measurements.row(&measurements::Row::new(step, agent, target, r))
    }

    pub fn estimate(&mut self, row: &EstimateRow<'_>) -> Result<(), RecordError> {
        self.estimates.row(&row.row())
    }

    /// Appends one event: `kind` plus the fields of `fields` (an object).
    pub fn event(&mut self, step: u32, kind: &str, fields: serde_json::Value) -> Result<(), RecordError> {
        self.events.write(&events::line(step, kind, fields))
    }

    /// `pdf/<estimator>/a<agent>_t<target>_k<step>.npy`.
    pub fn pdf(&self, estimator: &str, agent: i64, target: u16, step: u32, grid: &GridSpec, mass: &[f64]) -> Result<(), RecordError> {
        let dir = self.dir.join("pdf").join(estimator);
        fs::create_dir_all(&dir).map_err(at(&dir))?;
        let name = npy::file_name(agent, target, step);
        let path = dir.join(&name);
        // Written aside and renamed, so a crash never leaves half an array.
        let tmp = dir.join(format!(".{name}.tmp"));
        let write = || -> Result<(), RecordError> {
            let mut out = BufWriter::new(File::create(&tmp).map_err(at(&tmp))?);
            npy::write(&mut out, grid.ny as usize, grid.nx as usize, mass).map_err(at(&tmp))?;
            out.flush().map_err(at(&tmp))?;
            drop(out);
            fs::rename(&tmp, &path).map_err(at(&path))
        };
        let written = write();
        if written.is_err() {
            let _ = fs::remove_file(&tmp);
        }
        written
    }

    /// Ends a step: everything written so far reaches the files.
    pub fn flush_step(&mut self) -> Result<(), RecordError> {
        self.truth.flush()?;
        self.robots.flush()?;
        self.topology.flush()?;
        self.measurements.flush()?;
        self.estimates.flush()
    }
}
