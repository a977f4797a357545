//! A weighted particle set and its histogram on the grid: the belief of the
//! particle filter, and the PDF every report and metric is computed from.

use protocol::Vec2;

use crate::filter::grid::Grid;
use crate::filter::pdf::Pdf;

/// Particles, their weights and the histogram of those weights per cell.
///
/// Invariants, kept by every step of [`ParticleFilter`](super::ParticleFilter):
/// the weights are non-negative and sum to 1 (up to rounding); every
/// particle of positive weight is inside the field; `histogram` is the
/// histogram of the current weights. A particle that left the field keeps
/// weight 0 until the next resampling replaces it.
#[derive(Debug, Clone, PartialEq)]
pub struct ParticleSet {
    pub(super) positions: Vec<Vec2>,
    pub(super) weights: Vec<f64>,
    /// Kept with the particles, not computed on demand, so that a DBF can
    /// hand out `&Pdf` for any belief it holds (estimate, stored, cached).
    /// Its cost is one pass over the particles and one over the cells per
    /// step, a few percent of an update.
    pub(super) histogram: Pdf,
}

impl ParticleSet {
    /// Equal weights on `positions`, all inside the field of `grid`.
    pub(super) fn equal(grid: &Grid, positions: Vec<Vec2>) -> ParticleSet {
        let n = positions.len().max(1);
        let weights = vec![1.0 / n as f64; positions.len()];
        let mut set = ParticleSet { positions, weights, histogram: Pdf::uniform(grid) };
        set.rebuild_histogram(grid);
        set
    }

    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    pub fn positions(&self) -> &[Vec2] {
        &self.positions
    }

    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The particle weights summed per cell: the belief as a grid PDF.
    pub fn histogram(&self) -> &Pdf {
        &self.histogram
    }

    /// Effective sample size `1 / sum w^2`: `N` for equal weights, 1 when
    /// one particle holds everything.
    pub fn ess(&self) -> f64 {
        1.0 / self.weights.iter().map(|w| w * w).sum::<f64>()
    }

    /// Weighted mean of the positions.
    pub fn mean(&self) -> Vec2 {
        let (mut x, mut y) = (0.0, 0.0);
        for (p, w) in self.positions.iter().zip(&self.weights) {
            x += w * p.x;
            y += w * p.y;
        }
        Vec2::new(x, y)
    }

    /// Weighted covariance of the positions, row-major 2x2.
    pub fn covariance(&self) -> [f64; 4] {
        let mu = self.mean();
        let (mut xx, mut xy, mut yy) = (0.0, 0.0, 0.0);
        for (p, w) in self.positions.iter().zip(&self.weights) {
            let (dx, dy) = (p.x - mu.x, p.y - mu.y);
            xx += w * dx * dx;
            xy += w * dx * dy;
            yy += w * dy * dy;
        }
        [xx, xy, xy, yy]
    }

    /// Cells of the histogram with any mass.
    pub fn occupied_cells(&self) -> usize {
        self.histogram.as_slice().iter().filter(|&&m| m > 0.0).count()
    }

    /// Distinct particle positions among those of positive weight: what
    /// resampling without roughening would wear down to one.
    pub fn distinct_positions(&self) -> usize {
        let mut alive: Vec<(u64, u64)> = self
            .positions
            .iter()
            .zip(&self.weights)
            .filter(|(_, &w)| w > 0.0)
            .map(|(p, _)| (p.x.to_bits(), p.y.to_bits()))
            .collect();
        alive.sort_unstable();
        alive.dedup();
        alive.len()
    }

    /// Recomputes the histogram from the weights. Keeps the old one if no
    /// weight falls in the field, which the invariants rule out.
    pub(super) fn rebuild_histogram(&mut self, grid: &Grid) {
        let mut masses = vec![0.0; grid.cells()];
        for (p, &w) in self.positions.iter().zip(&self.weights) {
            if w > 0.0 {
                if let Some(cell) = grid.cell_of(*p) {
                    masses[cell] += w;
                }
            }
        }
        if let Ok(pdf) = Pdf::from_weights(grid, masses) {
            self.histogram = pdf;
        }
    }
}
