//! `estimates.csv`: every estimator's belief about every target at every
//! step, and CF's (agent -1). The columns: RECORD.md.

use protocol::agent_to_orchestrator::Estimate;
use protocol::Vec2;
use serde::{Deserialize, Serialize};

use crate::format;

pub const HEADER: &str = "step,agent,estimator,target,map_x,map_y,mean_x,mean_y,entropy,error,cb_pairs,cb_bytes,sent_bytes,recv_bytes,cov_xx,cov_xy,cov_yy,true_mass,diverged,stored_lag,lost_pairs,nees";

/// One row of `estimates.csv`. CF has `agent == -1` and estimator `cf`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub step: u32,
    pub agent: i64,
    pub estimator: String,
    pub target: u16,
    #[serde(with = "format::float")]
    pub map_x: f64,
    #[serde(with = "format::float")]
    pub map_y: f64,
    #[serde(with = "format::float")]
    pub mean_x: f64,
    #[serde(with = "format::float")]
    pub mean_y: f64,
    #[serde(with = "format::float")]
    pub entropy: f64,
    /// Distance of the MAP estimate from the truth.
    #[serde(with = "format::float")]
    pub error: f64,
    pub cb_pairs: u32,
    pub cb_bytes: u32,
    pub sent_bytes: u32,
    pub recv_bytes: u32,
    #[serde(with = "format::float")]
    pub cov_xx: f64,
    #[serde(with = "format::float")]
    pub cov_xy: f64,
    #[serde(with = "format::float")]
    pub cov_yy: f64,
    #[serde(with = "format::float")]
    pub true_mass: f64,
    #[serde(with = "format::flag")]
    pub diverged: bool,
    pub stored_lag: u32,
    pub lost_pairs: u32,
    /// Empty when the covariance is singular.
    #[serde(with = "format::opt_float")]
    pub nees: Option<f64>,
}

/// What the clock hands the writer for one row: the estimate itself, and
/// the figures against the truth.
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

    /// The row as written.
    pub fn row(&self) -> Row {
        let e = self.estimate;
        Row {
            step: self.step,
            agent: self.agent,
            estimator: self.estimator.to_owned(),
            target: e.target,
            map_x: e.map.x,
            map_y: e.map.y,
            mean_x: e.mean.x,
            mean_y: e.mean.y,
            entropy: e.entropy,
            error: self.error,
            cb_pairs: e.cb_pairs,
            cb_bytes: e.cb_bytes,
            sent_bytes: e.sent_bytes,
            recv_bytes: e.recv_bytes,
            cov_xx: e.cov[0],
            cov_xy: e.cov[1],
            cov_yy: e.cov[3],
            true_mass: e.true_cell_mass,
            diverged: e.diverged,
            stored_lag: e.stored_lag,
            lost_pairs: e.lost_pairs,
            nees: self.nees,
        }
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

    /// Awkward floats come out as Rust's `{}` writes them, the bytes every
    /// record so far holds (not the csv crate's own `1e-7`, `100.0`).
    #[test]
    fn golden_bytes_of_one_row() {
        let mut e = estimate(Vec2::new(0.1 + 0.2, -0.0), [100.0, 1e-7, 1e-7, f64::INFINITY]);
        e.map = Vec2::new(1e21, 1e-7);
        e.entropy = f64::NAN;
        e.true_cell_mass = -0.0;
        e.diverged = true;
        (e.cb_pairs, e.cb_bytes, e.sent_bytes, e.recv_bytes, e.stored_lag, e.lost_pairs) = (1, 2, 3, 4, 5, 6);
        let mut row = EstimateRow::new(7, -1, "cf", &e, Vec2::new(0.0, 0.0));
        row.error = 100.0;
        row.nees = None;
        let line = |row: &EstimateRow<'_>| {
            let bytes = crate::csv_file::to_bytes(HEADER, &[row.row()]).unwrap();
            String::from_utf8(bytes).unwrap()
        };
        let golden = "7,-1,cf,0,1000000000000000000000,0.0000001,0.30000000000000004,-0,NaN,100,1,2,3,4,100,0.0000001,inf,-0,1,5,6,\n";
        assert_eq!(line(&row), format!("{HEADER}\n{golden}"));
        row.nees = Some(0.1 + 0.2);
        assert!(line(&row).ends_with(",5,6,0.30000000000000004\n"));
    }

    #[test]
    fn round_trip() {
        let e = estimate(Vec2::new(0.1 + 0.2, -0.0), [100.0, 1e-7, 1e-7, 3.0]);
        let rows = [
            EstimateRow::new(1, 0, "lifo", &e, Vec2::new(1.0, 1.0)).row(),
            EstimateRow::new(1, -1, "cf", &e, Vec2::new(0.0, 0.0)).row(),
        ];
        assert!(rows[0].nees.is_some());
        crate::csv_file::assert_round_trip(HEADER, &rows);
    }
}
