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
//!
//! The folder is claimed first ([`folder`]): refused if it holds anything
//! (unless a record there is to be replaced), locked while the record is
//! written, and no file of it is ever written through a symbolic link.

pub mod aggregate;
pub mod csv_file;
pub mod error;
pub mod estimates;
pub mod events;
pub mod figures;
pub mod folder;
pub mod format;
pub mod load;
pub mod measurements;
pub mod npy;
pub mod obstacles;
pub mod people;
pub mod plan_paths;
pub mod planning;
pub mod plans;
pub mod read;
mod reserve;
pub mod robots;
pub mod run_info;
pub mod schema;
pub mod summary;
pub mod tasks;
pub mod topology;
pub mod truth;

use std::ffi::OsStr;
use std::io::Write;
use std::path::{Path, PathBuf};

use protocol::sensor::Reading;
use protocol::{GridSpec, Pose, Vec2};

use csv_file::CsvFile;
use error::at;
use events::EventFile;
use folder::Dir;

pub use error::{ReadError, RecordError};
pub use estimates::{EstimateRow, HEADER as ESTIMATES_HEADER};
pub use folder::{Existing, Folder, FolderError};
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
    reserve: reserve::Reserve,
    /// `pdf/`, opened once: each estimator's folder is made from it.
    pdf: Dir,
    /// The claimed folder, its lock held as long as the record lives
    /// (declared last: dropped after every file is closed).
    folder: Folder,
}

impl Record {
    /// Claims `dir` ([`Folder::claim`]: a folder that holds anything is
    /// refused unless `existing` replaces the record it holds) and starts
    /// the record's files in it. `logs/` is made here too, so that the
    /// agents' logs go into a folder of this run, not through a link.
    pub fn create(dir: &Path, existing: Existing) -> Result<Self, FolderError> {
        let folder = Folder::claim(dir, existing)?;
        let dir = folder.path().to_owned();
        let pdf = folder.make_dir("pdf")?;
        folder.make_dir("logs")?;
        Ok(Self {
            truth: CsvFile::create(&dir, "truth.csv", truth::HEADER)?,
            robots: CsvFile::create(&dir, "robots.csv", robots::HEADER)?,
            topology: CsvFile::create(&dir, "topology.csv", topology::HEADER)?,
            measurements: CsvFile::create(&dir, "measurements.csv", measurements::HEADER)?,
            estimates: CsvFile::create(&dir, "estimates.csv", estimates::HEADER)?,
            events: EventFile::create(&dir)?,
            reserve: reserve::Reserve::create(&dir),
            dir,
            pdf,
            folder,
        })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn write_json(&self, name: &str, value: &serde_json::Value) -> Result<(), RecordError> {
        let text = serde_json::to_string_pretty(value).unwrap_or_default() + "\n";
        let written = write_aside(self.folder.dir(), &self.dir, name, text.as_bytes());
        self.on_failure(written)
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

    /// One reading of `agent`, whose sensor is of kind `sensor`.
    pub fn measurement(&mut self, step: u32, agent: u16, target: u16, r: &Reading, sensor: measurements::SensorKind) -> Result<(), RecordError> {
        self.measurements.row(&measurements::Row::new(step, agent, target, r, sensor))
    }

    /// `pdf/grid.json`: the grid every PDF of the record is on.
    pub fn pdf_grid(&self, grid: &GridSpec) -> Result<(), RecordError> {
        let value = schema::grid_json((grid.x_min, grid.x_max), (grid.y_min, grid.y_max), grid.nx as usize, grid.ny as usize);
        let text = serde_json::to_string_pretty(&value).unwrap_or_default() + "\n";
        let written = write_aside(&self.pdf, &self.dir.join("pdf"), "grid.json", text.as_bytes());
        self.on_failure(written)
    }

    pub fn estimate(&mut self, row: &EstimateRow<'_>) -> Result<(), RecordError> {
        self.estimates.row(&row.row())
    }

    /// Appends one event: `kind` plus the fields of `fields` (an object).
    pub fn event(&mut self, step: u32, kind: &str, fields: serde_json::Value) -> Result<(), RecordError> {
        let written = self.events.write(&events::line(step, kind, fields));
        self.on_failure(written)
    }

    /// A write failed (a full disk, most likely): frees the reserve, so
    /// that what the run writes next (why it stopped) has room.
    fn on_failure(&self, written: Result<(), RecordError>) -> Result<(), RecordError> {
        if written.is_err() {
            self.reserve.release();
        }
        written
    }

    /// `pdf/<estimator>/a<agent>_t<target>_k<step>.npy`.
    pub fn pdf(&self, estimator: &str, agent: i64, target: u16, step: u32, grid: &GridSpec, mass: &[f64]) -> Result<(), RecordError> {
        let path = self.dir.join("pdf").join(estimator);
        // One plain name: a path would be resolved, links and all.
        if estimator.is_empty() || estimator.contains('/') || estimator == "." || estimator == ".." {
            let e = std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a plain estimator name");
            return Err(at(&path)(e));
        }
        let written = self.pdf.make_dir(OsStr::new(estimator)).map_err(at(&path)).and_then(|dir| {
            let name = npy::file_name(agent, target, step);
            let mut bytes = Vec::new();
            npy::write(&mut bytes, grid.ny as usize, grid.nx as usize, mass).map_err(at(&path.join(&name)))?;
            write_aside(&dir, &path, &name, &bytes)
        });
        self.on_failure(written)
    }

    /// Ends a step: everything written so far reaches the files.
    pub fn flush_step(&mut self) -> Result<(), RecordError> {
        let written = (|| {
            self.truth.flush()?;
            self.robots.flush()?;
            self.topology.flush()?;
            self.measurements.flush()?;
            self.estimates.flush()
        })();
        self.on_failure(written)
    }
}

/// Writes `bytes` to `name` in `dir` (at `path`) aside and renames it, so a
/// reader never sees half a file and a crash never leaves one. The file
/// aside is created new and not through a link; the rename replaces a
/// link at `name`, never its target.
fn write_aside(dir: &Dir, path: &Path, name: &str, bytes: &[u8]) -> Result<(), RecordError> {
    let tmp = format!(".{name}.tmp");
    let tmp_path = path.join(&tmp);
    let mut file = dir.create_file(OsStr::new(&tmp)).map_err(at(&tmp_path))?;
    let written = file
        .write_all(bytes)
        .map_err(at(&tmp_path))
        .and_then(|()| dir.rename(OsStr::new(&tmp), OsStr::new(name)).map_err(at(&path.join(name))));
    if written.is_err() {
        // A full disk must not leave a half-written temp file behind (the
        // next write of the name would find it and fail).
        let _ = dir.remove(OsStr::new(&tmp), false);
    }
    written
}
