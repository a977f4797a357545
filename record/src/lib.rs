//! The run record of RECORD.md: a contract that tests and outside tools
//! read. Each step's rows of a file are written in one `write_all`, each
//! event line in one, PDFs and JSON files aside and renamed: a record cut
//! short by a crash parses up to its last complete step.

pub mod npy;
pub mod planning;

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use protocol::agent_to_orchestrator::Estimate;
use protocol::sensor::Reading;
use protocol::{GridSpec, Pose, Vec2};

/// Why the record could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {source}")]
pub struct RecordError {
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
}

fn at(path: &Path) -> impl FnOnce(std::io::Error) -> RecordError + '_ {
    move |source| RecordError { path: path.to_owned(), source }
}

/// One file of the record. Rows collect in memory and reach the file in
/// one `write_all` per step (per line for events), so what a crash leaves
/// is whole steps; only a kill inside that one write can tear its tail,
/// and the readers drop a last line without its newline.
struct Csv {
    path: PathBuf,
    file: File,
    pending: Vec<u8>,
}

impl Csv {
    fn create(dir: &Path, name: &str, header: Option<&str>) -> Result<Self, RecordError> {
        let path = dir.join(name);
        let file = File::create(&path).map_err(at(&path))?;
        let mut csv = Self { path, file, pending: Vec::new() };
        if let Some(header) = header {
            csv.row(format_args!("{header}"))?;
            csv.flush()?;
        }
        Ok(csv)
    }

    fn row(&mut self, line: std::fmt::Arguments<'_>) -> Result<(), RecordError> {
        self.pending.write_fmt(line).map_err(at(&self.path))?;
        self.pending.push(b'\n');
        Ok(())
    }

    fn flush(&mut self) -> Result<(), RecordError> {
        if self.pending.is_empty() {
            return Ok(());
        }
        self.file.write_all(&self.pending).map_err(at(&self.path))?;
        self.pending.clear();
        Ok(())
    }
}

/// The estimator name the centralised baseline is recorded under.
pub const CF: &str = "cf";
/// The agent id of the centralised baseline in the record.
pub const CF_AGENT: i64 = -1;

/// One row of `estimates.csv`.
pub struct EstimateRow<'a> {
    pub step: u32,
    pub agent: i64,
    pub estimator: &'a str,
    pub estimate: &'a Estimate,
    /// Distance of the MAP estimate from the truth.
    pub error: f64,
    /// Normalised estimation error squared of the mean against the truth,
    /// `d' P^-1 d`; `None` when the covariance is singular (a belief in a
    /// single cell).
    pub nees: Option<f64>,
}

impl<'a> EstimateRow<'a> {
    pub fn new(step: u32, agent: i64, estimator: &'a str, estimate: &'a Estimate, truth: Vec2) -> Self {
        let [a, b, c, d] = estimate.cov;
        let det = a * d - b * c;
        let (ex, ey) = (truth.x - estimate.mean.x, truth.y - estimate.mean.y);
        let nees = (det > 0.0 && det.is_finite()).then(|| (d * ex * ex - (b + c) * ex * ey + a * ey * ey) / det);
        Self { step, agent, estimator, estimate, error: estimate.map.dist(truth), nees }
    }
}

pub struct Record {
    dir: PathBuf,
    truth: Csv,
    robots: Csv,
    topology: Csv,
    measurements: Csv,
    estimates: Csv,
    events: Csv,
}

pub const ESTIMATES_HEADER: &str = "step,agent,estimator,target,map_x,map_y,mean_x,mean_y,entropy,error,cb_pairs,cb_bytes,sent_bytes,recv_bytes,cov_xx,cov_xy,cov_yy,true_mass,diverged,stored_lag,lost_pairs,nees";

impl Record {
    pub fn create(dir: &Path) -> Result<Self, RecordError> {
        fs::create_dir_all(dir.join("pdf")).map_err(at(dir))?;
        Ok(Self {
            dir: dir.to_owned(),
            truth: Csv::create(dir, "truth.csv", Some("step,target,x,y"))?,
            robots: Csv::create(dir, "robots.csv", Some("step,agent,x,y,theta"))?,
            topology: Csv::create(dir, "topology.csv", Some("step,from,to"))?,
            measurements: Csv::create(dir, "measurements.csv", Some("step,agent,target,detected,z1,z2"))?,
            estimates: Csv::create(dir, "estimates.csv", Some(ESTIMATES_HEADER))?,
            events: Csv::create(dir, "events.jsonl", None)?,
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
        fs::write(&tmp, text + "\n").map_err(at(&tmp))?;
        fs::rename(&tmp, &path).map_err(at(&path))
    }

    pub fn truth(&mut self, step: u32, target: usize, p: Vec2) -> Result<(), RecordError> {
        self.truth.row(format_args!("{step},{target},{},{}", p.x, p.y))
    }

    pub fn robot(&mut self, step: u32, agent: usize, p: Pose) -> Result<(), RecordError> {
        self.robots.row(format_args!("{step},{agent},{},{},{}", p.x, p.y, p.theta))
    }

    pub fn link(&mut self, step: u32, from: u16, to: u16) -> Result<(), RecordError> {
        self.topology.row(format_args!("{step},{from},{to}"))
    }

    pub fn measurement(&mut self, step: u32, agent: u16, target: u16, r: &Reading) -> Result<(), RecordError> {
        match r {
            Reading::Miss => self.measurements.row(format_args!("{step},{agent},{target},0,,")),
            Reading::Scalar(z) => self.measurements.row(format_args!("{step},{agent},{target},1,{z},")),
            Reading::Planar(v) => {
                self.measurements.row(format_args!("{step},{agent},{target},1,{},{}", v.x, v.y))
            }
        }
    }

    pub fn estimate(&mut self, row: &EstimateRow<'_>) -> Result<(), RecordError> {
        let e = row.estimate;
        self.estimates.row(format_args!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            row.step,
            row.agent,
            row.estimator,
            e.target,
            e.map.x,
            e.map.y,
            e.mean.x,
            e.mean.y,
            e.entropy,
            row.error,
            e.cb_pairs,
            e.cb_bytes,
            e.sent_bytes,
            e.recv_bytes,
            e.cov[0],
            e.cov[1],
            e.cov[3],
            e.true_cell_mass,
            u8::from(e.diverged),
            e.stored_lag,
            e.lost_pairs,
            row.nees.map(|v| v.to_string()).unwrap_or_default(),
        ))
    }

    /// Appends one event: `kind` plus the fields of `fields` (an object).
    pub fn event(&mut self, step: u32, kind: &str, fields: serde_json::Value) -> Result<(), RecordError> {
        let mut object = serde_json::json!({ "step": step, "event": kind });
        if let (Some(o), serde_json::Value::Object(extra)) = (object.as_object_mut(), fields) {
            o.extend(extra);
        }
        self.events.row(format_args!("{object}"))?;
        // Events are rare and matter most when something is going wrong.
        self.events.flush()
    }

    /// `pdf/<estimator>/a<agent>_t<target>_k<step>.npy`.
    pub fn pdf(&self, estimator: &str, agent: i64, target: u16, step: u32, grid: &GridSpec, mass: &[f64]) -> Result<(), RecordError> {
        let dir = self.dir.join("pdf").join(estimator);
        fs::create_dir_all(&dir).map_err(at(&dir))?;
        let name = format!("a{agent}_t{target}_k{step}.npy");
        let path = dir.join(&name);
        // Written aside and renamed, so a crash never leaves half an array.
        let tmp = dir.join(format!(".{name}.tmp"));
        let mut out = BufWriter::new(File::create(&tmp).map_err(at(&tmp))?);
        npy::write(&mut out, grid.ny as usize, grid.nx as usize, mass).map_err(at(&tmp))?;
        out.flush().map_err(at(&tmp))?;
        drop(out);
        fs::rename(&tmp, &path).map_err(at(&path))
    }

    /// Ends a step: everything written so far reaches the files.
    pub fn flush_step(&mut self) -> Result<(), RecordError> {
        for csv in [&mut self.truth, &mut self.robots, &mut self.topology, &mut self.measurements, &mut self.estimates, &mut self.events] {
            csv.flush()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::model::EstimatorKind;

    fn estimate(mean: Vec2, cov: [f64; 4]) -> Estimate {
        Estimate {
            estimator: EstimatorKind::Lifo,
            target: 0,
            map: Vec2::new(0.5, 0.5),
            mean,
            cov,
            entropy: 0.0,
            true_cell_mass: 0.0,
            diverged: false,
            cb_pairs: 0,
            cb_bytes: 0,
            stored_lag: 0,
            lost_pairs: 0,
            sent_bytes: 0,
            recv_bytes: 0,
            pdf: None,
        }
    }

    #[test]
    fn nees_is_the_mahalanobis_square_of_the_mean_error() {
        // Errors of 2 and 1 against variances 4 and 1: 4/4 + 1/1 = 2.
        let e = estimate(Vec2::new(0.0, 0.0), [4.0, 0.0, 0.0, 1.0]);
        let row = EstimateRow::new(1, 0, "lifo", &e, Vec2::new(2.0, 1.0));
        assert!((row.nees.unwrap() - 2.0).abs() < 1e-12);
        assert!((row.error - (1.5f64.powi(2) + 0.5f64.powi(2)).sqrt()).abs() < 1e-12);
        // Correlated: P = [[2, 1], [1, 2]], d = (1, 1): d' P^-1 d = 2/3.
        let e = estimate(Vec2::new(0.0, 0.0), [2.0, 1.0, 1.0, 2.0]);
        let row = EstimateRow::new(1, 0, "lifo", &e, Vec2::new(1.0, 1.0));
        assert!((row.nees.unwrap() - 2.0 / 3.0).abs() < 1e-12);
        // A belief in one cell has no covariance to normalise by.
        let e = estimate(Vec2::new(0.0, 0.0), [0.0; 4]);
        assert_eq!(EstimateRow::new(1, 0, "lifo", &e, Vec2::new(1.0, 1.0)).nees, None);
    }
}
