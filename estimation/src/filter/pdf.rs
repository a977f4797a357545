//! A probability mass function over the grid's cells, and the summaries of
//! it that every filter reports (ALGORITHMS.md sections 2 and 7).

use protocol::Vec2;

use super::error::PdfError;
use super::grid::Grid;

/// Masses below this fraction of the total are zero, after an update and
/// after a prediction. Together they are at most `cells * 1e-30` of the
/// total, below what an f64 total can resolve (2.2e-16) on any grid of
/// fewer than 10^14 cells: no estimate can see them. A grid step works
/// only where there is mass (each row's span of it), so the cut is also
/// what bounds the work: at 1e-290 a posterior reached out to e^-668 of
/// its peak, 61% of the cells at 16 robots (`configs/scale16.toml`, step
/// 30); at 1e-30 to e^-69, 14%, and a step costs a third less. Kept, they
/// would also fill the PDF with subnormal numbers, whose arithmetic is
/// some hundred times slower.
pub(crate) const NEGLIGIBLE_MASS: f64 = 1e-30;

/// Sets to 0 every mass below [`NEGLIGIBLE_MASS`] of `total` (and NaN),
/// after an update and after a prediction.
pub(crate) fn zero_negligible(masses: &mut [f64], total: f64) {
    let cut = NEGLIGIBLE_MASS * total;
    masses.iter_mut().for_each(|m| *m = if *m >= cut { *m } else { 0.0 });
}

/// [`zero_negligible`] then [`total`], in one pass and to the same bits.
pub(crate) fn zero_negligible_total(masses: &mut [f64], total: f64) -> f64 {
    let cut = NEGLIGIBLE_MASS * total;
    let mut lanes = [0.0; 8];
    for chunk in masses.chunks_mut(8) {
        for (s, m) in lanes.iter_mut().zip(chunk) {
            *m = if *m >= cut { *m } else { 0.0 };
            *s += *m;
        }
    }
    let [a, b, c, d, e, f, g, h] = lanes;
    ((a + b) + (c + d)) + ((e + f) + (g + h))
}

/// The sum of `masses` in one fixed order that vectorises: eight running
/// sums over the cells' indices mod 8, then those added pairwise. A plain
/// left-to-right sum is one dependent add per cell, several times slower
/// than the rest of an update; this order is as deterministic.
pub(crate) fn total(masses: &[f64]) -> f64 {
    let mut lanes = [0.0; 8];
    let chunks = masses.chunks_exact(8);
    let tail = chunks.remainder();
    for chunk in chunks {
        lanes.iter_mut().zip(chunk).for_each(|(s, m)| *s += m);
    }
    lanes.iter_mut().zip(tail).for_each(|(s, m)| *s += m);
    let [a, b, c, d, e, f, g, h] = lanes;
    ((a + b) + (c + d)) + ((e + f) + (g + h))
}

/// Non-negative cell masses that sum to 1 (up to rounding). Only this
/// module and the filter steps, which renormalise, can change the masses,
/// so the invariant holds everywhere else.
#[derive(Debug, PartialEq)]
pub struct Pdf {
    mass: Vec<f64>,
}

impl Clone for Pdf {
    fn clone(&self) -> Pdf {
        Pdf { mass: self.mass.clone() }
    }

    /// Into the masses already there: the filters' replays copy PDFs into
    /// kept ones every step, and a fresh allocation of a grid's worth each
    /// time cost more than the copy.
    fn clone_from(&mut self, source: &Pdf) {
        self.mass.clone_from(&source.mass);
    }
}

impl Pdf {
    /// Equal mass in every cell: the default prior (ALGORITHMS.md section 2), non-zero at
    /// any true target cell.
    pub fn uniform(grid: &Grid) -> Pdf {
        let n = grid.cells();
        Pdf { mass: vec![1.0 / n as f64; n] }
    }

    /// A PDF proportional to `weights` (a scenario's prior, a test fixture).
    pub fn from_weights(grid: &Grid, weights: Vec<f64>) -> Result<Pdf, PdfError> {
        if weights.len() != grid.cells() {
            return Err(PdfError::Length { found: weights.len(), expected: grid.cells() });
        }
        if let Some((cell, &value)) =
            weights.iter().enumerate().find(|(_, w)| !(w.is_finite() && **w >= 0.0))
        {
            return Err(PdfError::BadWeight { cell, value });
        }
        let mut pdf = Pdf { mass: weights };
        if pdf.normalise() {
            Ok(pdf)
        } else {
            Err(PdfError::ZeroMass)
        }
    }

    /// Divides by the total. Returns false, leaving the masses untouched,
    /// when the total is zero or not finite.
    pub(crate) fn normalise(&mut self) -> bool {
        let total = total(&self.mass);
        if !(total > 0.0 && total.is_finite()) {
            return false;
        }
        for m in &mut self.mass {
            *m /= total;
        }
        true
    }

    /// Takes `masses` (one per cell, summing to `total`) divided by
    /// `total`, if it is positive and finite, handing the old masses back
    /// in `masses` for reuse; otherwise keeps the PDF as it was and returns
    /// false.
    pub(crate) fn set_normalised(&mut self, masses: &mut Vec<f64>, total: f64) -> bool {
        if masses.len() != self.mass.len() || !(total > 0.0 && total.is_finite()) {
            return false;
        }
        masses.iter_mut().for_each(|m| *m /= total);
        std::mem::swap(&mut self.mass, masses);
        true
    }

    /// Exchanges the masses with `masses`, which must hold one normalised
    /// mass per cell; the caller gets the old ones back.
    pub(crate) fn swap_masses(&mut self, masses: &mut Vec<f64>) {
        debug_assert_eq!(masses.len(), self.mass.len());
        std::mem::swap(&mut self.mass, masses);
    }

    pub fn as_slice(&self) -> &[f64] {
        &self.mass
    }

    pub fn len(&self) -> usize {
        self.mass.len()
    }

    pub fn is_empty(&self) -> bool {
        self.mass.is_empty()
    }

    /// Mass of `cell`; 0 for an index outside the grid (there is no mass
    /// there).
    pub fn mass(&self, cell: usize) -> f64 {
        self.mass.get(cell).copied().unwrap_or(0.0)
    }

    /// Index of the cell of largest mass, lowest index on ties.
    pub fn map_cell(&self) -> usize {
        let mut best = 0;
        for (i, &m) in self.mass.iter().enumerate() {
            if m > self.mass[best] {
                best = i;
            }
        }
        best
    }

    /// The MAP estimate: centre of [`map_cell`](Self::map_cell).
    pub fn map(&self, grid: &Grid) -> Vec2 {
        grid.center(self.map_cell())
    }

    /// Posterior mean over the cell centres.
    pub fn mean(&self, grid: &Grid) -> Vec2 {
        let (mut x, mut y) = (0.0, 0.0);
        for (m, c) in self.mass.iter().zip(grid.centers()) {
            x += m * c.x;
            y += m * c.y;
        }
        Vec2::new(x, y)
    }

    /// Covariance about the mean over the cell centres, row-major 2x2.
    pub fn covariance(&self, grid: &Grid) -> [f64; 4] {
        let mu = self.mean(grid);
        let (mut xx, mut xy, mut yy) = (0.0, 0.0, 0.0);
        for (m, c) in self.mass.iter().zip(grid.centers()) {
            let (dx, dy) = (c.x - mu.x, c.y - mu.y);
            xx += m * dx * dx;
            xy += m * dx * dy;
            yy += m * dy * dy;
        }
        [xx, xy, xy, yy]
    }

    /// `-sum p ln p`, natural log, with `0 ln 0 = 0`.
    pub fn entropy(&self) -> f64 {
        -self.mass.iter().filter(|&&p| p > 0.0).map(|&p| p * p.ln()).sum::<f64>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::GridSpec;

    fn grid() -> Grid {
        // 4 x 2 cells of 1 m; centres x in {0.5 .. 3.5}, y in {0.5, 1.5}.
        Grid::new(GridSpec { x_min: 0.0, x_max: 4.0, y_min: 0.0, y_max: 2.0, nx: 4, ny: 2 })
            .expect("valid grid")
    }

    #[test]
    fn uniform_pdf_metrics() {
        let g = grid();
        let p = Pdf::uniform(&g);
        assert!((p.as_slice().iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!((p.entropy() - 8f64.ln()).abs() < 1e-14);
        assert_eq!(p.map_cell(), 0, "ties go to the lowest index");
        let mu = p.mean(&g);
        assert!((mu.x - 2.0).abs() < 1e-14 && (mu.y - 1.0).abs() < 1e-14);
        let c = p.covariance(&g);
        // Discrete uniform over {0.5,1.5,2.5,3.5}: variance 1.25; over {0.5,1.5}: 0.25.
        assert!((c[0] - 1.25).abs() < 1e-14 && (c[3] - 0.25).abs() < 1e-14);
        assert!(c[1].abs() < 1e-14 && c[1] == c[2]);
    }

    #[test]
    fn two_cell_pdf_metrics() {
        let g = grid();
        // Mass 0.75 in cell 1 (1.5, 0.5), 0.25 in cell 6 (2.5, 1.5).
        let mut w = vec![0.0; 8];
        w[1] = 3.0;
        w[6] = 1.0;
        let p = Pdf::from_weights(&g, w).expect("valid weights");
        assert_eq!(p.mass(1), 0.75);
        assert_eq!(p.mass(99), 0.0);
        assert_eq!(p.map(&g), Vec2::new(1.5, 0.5));
        let mu = p.mean(&g);
        assert!((mu.x - 1.75).abs() < 1e-15 && (mu.y - 0.75).abs() < 1e-15);
        let c = p.covariance(&g);
        // Bernoulli(0.25) on a unit offset in x and in y: var = cov = 3/16.
        for v in c {
            assert!((v - 0.1875).abs() < 1e-15, "{c:?}");
        }
        let h = -(0.75f64 * 0.75f64.ln() + 0.25 * 0.25f64.ln());
        assert!((p.entropy() - h).abs() < 1e-15);
    }

    #[test]
    fn map_ties_pick_lowest_index() {
        let g = grid();
        let p = Pdf::from_weights(&g, vec![0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0]).expect("ok");
        assert_eq!(p.map_cell(), 2);
    }

    #[test]
    fn rejects_bad_weights() {
        let g = grid();
        assert_eq!(Pdf::from_weights(&g, vec![0.0; 8]), Err(PdfError::ZeroMass));
        assert!(matches!(Pdf::from_weights(&g, vec![1.0; 7]), Err(PdfError::Length { .. })));
        let mut w = vec![1.0; 8];
        w[3] = -1.0;
        assert!(matches!(Pdf::from_weights(&g, w), Err(PdfError::BadWeight { cell: 3, .. })));
        let mut w = vec![1.0; 8];
        w[4] = f64::NAN;
        assert!(matches!(Pdf::from_weights(&g, w), Err(PdfError::BadWeight { cell: 4, .. })));
    }
}
