//! The field as a grid of equal cells (ALGORITHMS.md section 2), with every cell centre
//! computed once: likelihoods are evaluated at the centres for every reading
//! of every step.

use protocol::{GridSpec, Vec2};

use super::error::GridError;

/// Upper bound on the number of cells: a 4096 x 4096 grid of f64 is 128 MiB
/// per PDF, already far beyond what the runtime needs (100 x 100).
const MAX_CELLS: usize = 1 << 24;

/// A validated grid. Cell `(ix, iy)` has index `iy * nx + ix` and spans
/// `[x_min + ix*dx, x_min + (ix+1)*dx) x [y_min + iy*dy, ...)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    spec: GridSpec,
    centers: Vec<Vec2>,
}

impl Grid {
    pub fn new(spec: GridSpec) -> Result<Grid, GridError> {
        let bounds = [spec.x_min, spec.x_max, spec.y_min, spec.y_max];
        if !bounds.iter().all(|b| b.is_finite()) {
            return Err(GridError::NonFinite);
        }
        if !(spec.x_max > spec.x_min && spec.y_max > spec.y_min) {
            return Err(GridError::EmptyExtent);
        }
        if spec.nx == 0 || spec.ny == 0 || spec.cells() > MAX_CELLS {
            return Err(GridError::CellCount { nx: spec.nx, ny: spec.ny, max: MAX_CELLS });
        }
        let (dx, dy) = (spec.dx(), spec.dy());
        let centers = (0..spec.ny)
            .flat_map(|iy| {
                (0..spec.nx).map(move |ix| {
                    Vec2::new(
                        spec.x_min + (f64::from(ix) + 0.5) * dx,
                        spec.y_min + (f64::from(iy) + 0.5) * dy,
                    )
                })
            })
            .collect();
        Ok(Grid { spec, centers })
    }

    pub fn spec(&self) -> &GridSpec {
        &self.spec
    }

    pub fn cells(&self) -> usize {
        self.centers.len()
    }

    pub fn nx(&self) -> usize {
        self.spec.nx as usize
    }

    pub fn ny(&self) -> usize {
        self.spec.ny as usize
    }

    /// Cell width in metres.
    pub fn dx(&self) -> f64 {
        self.spec.dx()
    }

    /// Cell height in metres.
    pub fn dy(&self) -> f64 {
        self.spec.dy()
    }

    /// Centre of `cell`. Cell indices come from this crate (loops over
    /// `0..cells()`), never from a message; an index out of range panics
    /// like slice indexing.
    pub fn center(&self, cell: usize) -> Vec2 {
        self.centers[cell]
    }

    /// All centres, in cell-index order.
    pub fn centers(&self) -> &[Vec2] {
        &self.centers
    }

    /// The cell holding `p`, or `None` outside the field (or NaN). The field
    /// is closed: a point on the upper edge belongs to the last cell, so a
    /// target standing on the boundary still has a true cell.
    pub fn cell_of(&self, p: Vec2) -> Option<usize> {
        let s = &self.spec;
        if !(p.x >= s.x_min && p.x <= s.x_max && p.y >= s.y_min && p.y <= s.y_max) {
            return None;
        }
        let ix = axis_index((p.x - s.x_min) / s.dx(), self.nx());
        let iy = axis_index((p.y - s.y_min) / s.dy(), self.ny());
        Some(iy * self.nx() + ix)
    }
}

/// `floor(u)` clamped into `0..n`; `u` is known to be in `[0, n]` up to
/// rounding.
fn axis_index(u: f64, n: usize) -> usize {
    // Truncation of a non-negative finite value is floor; the clamp covers
    // the closed upper edge and rounding just past it.
    (u.max(0.0) as usize).min(n - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> GridSpec {
        GridSpec { x_min: -1.0, x_max: 3.0, y_min: 0.0, y_max: 2.0, nx: 4, ny: 2 }
    }

    #[test]
    fn centres_and_indices_agree() {
        let g = Grid::new(spec()).expect("valid grid");
        assert_eq!(g.cells(), 8);
        assert_eq!(g.center(0), Vec2::new(-0.5, 0.5));
        assert_eq!(g.center(5), Vec2::new(0.5, 1.5));
        for cell in 0..g.cells() {
            assert_eq!(g.cell_of(g.center(cell)), Some(cell));
        }
    }

    #[test]
    fn cell_of_handles_edges_and_outside() {
        let g = Grid::new(spec()).expect("valid grid");
        assert_eq!(g.cell_of(Vec2::new(-1.0, 0.0)), Some(0));
        assert_eq!(g.cell_of(Vec2::new(3.0, 2.0)), Some(7));
        assert_eq!(g.cell_of(Vec2::new(0.0, 0.99)), Some(1));
        assert_eq!(g.cell_of(Vec2::new(3.01, 1.0)), None);
        assert_eq!(g.cell_of(Vec2::new(0.0, -0.01)), None);
        assert_eq!(g.cell_of(Vec2::new(f64::NAN, 1.0)), None);
    }

    #[test]
    fn rejects_bad_specs() {
        let mut s = spec();
        s.nx = 0;
        assert!(matches!(Grid::new(s), Err(GridError::CellCount { .. })));
        let mut s = spec();
        s.x_max = s.x_min;
        assert_eq!(Grid::new(s), Err(GridError::EmptyExtent));
        let mut s = spec();
        s.y_min = f64::NAN;
        assert_eq!(Grid::new(s), Err(GridError::NonFinite));
    }
}
