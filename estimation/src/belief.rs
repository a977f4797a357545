//! What a PDF says about its target, in the shape every filter reports it
//! (ALGORITHMS.md section 7): one function, so agents and the centralised baseline
//! summarise beliefs identically.

use protocol::agent_to_orchestrator::Estimate;
use protocol::model::EstimatorKind;
use protocol::{TargetId, Vec2};

use crate::filter::{Grid, Pdf};

/// The estimate of `pdf` with its buffer figures at zero; `truth` (where
/// the target really is, known to the reporting side, never to a filter)
/// gives the mass of the true cell; `with_pdf` attaches the full PDF.
pub fn estimate(
    estimator: EstimatorKind,
    target: TargetId,
    pdf: &Pdf,
    grid: &Grid,
    truth: Option<Vec2>,
    diverged: bool,
    with_pdf: bool,
) -> Estimate {
    Estimate {
        estimator,
        target,
        map: pdf.map(grid),
        mean: pdf.mean(grid),
        cov: pdf.covariance(grid),
        entropy: pdf.entropy(),
        true_cell_mass: truth.and_then(|p| grid.cell_of(p)).map_or(0.0, |c| pdf.mass(c)),
        diverged,
        cb_pairs: 0,
        cb_bytes: 0,
        stored_lag: 0,
        lost_pairs: 0,
        sent_bytes: 0,
        recv_bytes: 0,
        pdf: with_pdf.then(|| pdf.as_slice().to_vec()),
    }
}
