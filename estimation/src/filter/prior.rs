//! The scenario's prior as a PDF on the grid: uniform, or a Gaussian
//! mixture evaluated at the cell centres (the cells are small against the
//! components in every shipped scenario, so the midpoint rule is enough).

use protocol::planning::{Prior, PriorComponent};

use super::error::PdfError;
use super::grid::Grid;
use super::pdf::Pdf;

/// The prior's PDF on `grid`. A mixture with no mass on the field is an
/// error, not a uniform fallback.
pub fn prior_pdf(grid: &Grid, prior: &Prior) -> Result<Pdf, PdfError> {
    match prior {
        Prior::Uniform => Ok(Pdf::uniform(grid)),
        Prior::Mixture(components) => Pdf::from_weights(grid, mixture_weights(grid, components)),
    }
}

/// Unnormalised mixture density at every cell centre.
pub fn mixture_weights(grid: &Grid, components: &[PriorComponent]) -> Vec<f64> {
    grid.centers()
        .iter()
        .map(|c| components.iter().map(|k| k.weight * gaussian(k, c.x, c.y)).sum())
        .collect()
}

fn gaussian(k: &PriorComponent, x: f64, y: f64) -> f64 {
    let [a, b, c, d] = k.cov;
    let det = a * d - b * c;
    if det <= 0.0 || !det.is_finite() {
        return 0.0;
    }
    let (dx, dy) = (x - k.mean.x, y - k.mean.y);
    // Inverse of [[a, b], [c, d]] applied as a quadratic form.
    let q = (d * dx * dx - (b + c) * dx * dy + a * dy * dy) / det;
    (-0.5 * q).exp() / (2.0 * std::f64::consts::PI * det.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::{GridSpec, Vec2};

    fn grid() -> Grid {
        let spec = GridSpec { x_min: 0.0, x_max: 10.0, y_min: 0.0, y_max: 10.0, nx: 20, ny: 20 };
        Grid::new(spec).expect("valid grid")
    }

    #[test]
    fn a_mixture_puts_its_mass_near_its_means() {
        let g = grid();
        let comp = |w, x, y| PriorComponent { weight: w, mean: Vec2::new(x, y), cov: [0.5, 0.0, 0.0, 0.5] };
        let pdf = prior_pdf(&g, &Prior::Mixture(vec![comp(0.75, 2.0, 2.0), comp(0.25, 8.0, 8.0)])).expect("mass");
        let near = |cx: f64, cy: f64| -> f64 {
            (0..g.cells()).filter(|&i| g.center(i).dist(Vec2::new(cx, cy)) < 2.5).map(|i| pdf.mass(i)).sum()
        };
        assert!((near(2.0, 2.0) - 0.75).abs() < 0.01, "{}", near(2.0, 2.0));
        assert!((near(8.0, 8.0) - 0.25).abs() < 0.01, "{}", near(8.0, 8.0));
    }

    #[test]
    fn a_mixture_off_the_field_is_refused() {
        let far = PriorComponent { weight: 1.0, mean: Vec2::new(1e4, 1e4), cov: [1.0, 0.0, 0.0, 1.0] };
        assert!(prior_pdf(&grid(), &Prior::Mixture(vec![far])).is_err());
    }
}
