//! One reading's log-likelihood over the whole grid, row by row: what the
//! grid filters fuse. It computes what [`log_likelihood`] gives cell by
//! cell (the oracle the tests compare with), but with the sensor model
//! matched once per reading rather than once per cell, what is constant per
//! reading or per row hoisted out of the cell loop, and the cell loop free
//! of calls and data-dependent branches (`fastmath`'s `atan2`), so that
//! the compiler can vectorise it.
//!
//! Where it differs from the oracle, by design:
//! - a binary sensor's detection is `ln peak - m / 2` (with `m` the
//!   Mahalanobis distance), where the oracle takes the log of an `exp`
//!   that underflows to 0 beyond `m ~ 1490`; both say the cell is
//!   negligible there, this one says by how much;
//! - a cell centre within a rounding error of the domain's edge (range or
//!   field of view) may fall on the other side of it.
//!
//! [`log_likelihood`]: super::log_likelihood

use std::f64::consts::{PI, TAU};
use std::ops::Range;

use protocol::sensor::{Reading, SensorModel, SensorSpec};
use protocol::Pose;

use super::angle::wrap_angle;
use super::gaussian::Cov2;
use wide::f64x4;

use crate::fastmath::{atan2, atan2_x4};
use crate::filter::Grid;

/// Adds `ln P(reading | target in cell)` of a robot at `pose` to `acc[cell]`
/// for every cell (`acc` has one entry per cell of `grid`). Impossible
/// cells get `-inf`; a reading that does not fit the model, or a spec that
/// validation would refuse, makes every cell impossible.
pub fn add_log_likelihood(
    acc: &mut [f64],
    grid: &Grid,
    spec: &SensorSpec,
    pose: Pose,
    reading: &Reading,
) {
    let nx = grid.nx();
    debug_assert_eq!(acc.len(), nx * grid.ny());
    log_likelihood_rows(grid, spec, pose, reading, |iy, row| {
        acc[iy * nx..(iy + 1) * nx].iter_mut().zip(row).for_each(|(a, l)| *a += l);
    });
}

/// The same map a row at a time: `each(iy, row)` gets row `iy`'s values,
/// so that a caller can fold them in while the row is in cache, with no
/// map of the whole grid.
pub fn log_likelihood_rows(
    grid: &Grid,
    spec: &SensorSpec,
    pose: Pose,
    reading: &Reading,
    mut each: impl FnMut(usize, &[f64]),
) {
    let mut rows = LikelihoodRows::new(grid, spec, pose, reading);
    for iy in 0..grid.ny() {
        each(iy, rows.row(iy, 0..grid.nx()));
    }
}

/// One reading's map, any part of any row on demand: what a filter needs
/// where only the cells its prior holds matter. A cell's value does not
/// depend on which part of its row is asked for.
pub struct LikelihoodRows<'g> {
    grid: &'g Grid,
    /// Cell centres' x offsets from the robot, one per column.
    xs: Vec<f64>,
    pose: Pose,
    domain: Domain,
    model: Model,
    inside: Vec<bool>,
    buffer: Vec<f64>,
}

impl<'g> LikelihoodRows<'g> {
    pub fn new(grid: &'g Grid, spec: &SensorSpec, pose: Pose, reading: &Reading) -> Self {
        let nx = grid.nx();
        LikelihoodRows {
            grid,
            xs: grid.centers()[..nx].iter().map(|c| c.x - pose.x).collect(),
            pose,
            domain: Domain::new(spec, pose),
            model: Model::new(spec.model, reading, spec.domain.p_detect),
            inside: vec![true; nx],
            buffer: vec![0.0; nx],
        }
    }

    /// Row `iy`'s values over the columns `cols` (within the row).
    pub fn row(&mut self, iy: usize, cols: Range<usize>) -> &[f64] {
        let nx = self.grid.nx();
        let n = cols.len();
        if n == 0 {
            return &[];
        }
        let (row, xs, inside) = (&mut self.buffer[..n], &self.xs[cols.clone()], &mut self.inside[..n]);
        row.fill(0.0);
        let first = iy * nx + cols.start;
        let dy = self.grid.centers()[first].y - self.pose.y;
        self.domain.row(xs, dy, inside);
        let inside = &*inside;
        match self.model {
            Model::Miss { inside: value } => {
                for (a, &i) in row.iter_mut().zip(inside) {
                    *a += if i { value } else { 0.0 };
                }
            }
            Model::BinaryMiss { p, cov } => {
                for ((a, &dx), &i) in row.iter_mut().zip(xs).zip(inside) {
                    if i {
                        *a += (-p * (-0.5 * cov.mahalanobis2(dx, dy)).exp()).ln_1p();
                    }
                }
            }
            Model::Impossible => row.iter_mut().for_each(|a| *a = f64::NEG_INFINITY),
            Model::Range { z, inv_sigma, c } => detection(row, xs, inside, |dx| {
                let u = (z - (dx * dx + dy * dy).sqrt()) * inv_sigma;
                c - 0.5 * u * u
            }),
            Model::Bearing { z, inv_sigma, c } => {
                let splat = f64x4::splat;
                let (z, dy, inv_sigma, c) = (splat(z), splat(dy), splat(inv_sigma), splat(c));
                detection_x4(row, xs, inside, |dx| {
                    let e = z - atan2_x4(dy, dx);
                    // z in (-pi, pi], the angle in [-pi, pi]: one turn at most.
                    let e = e.simd_gt(splat(PI)).bitselect(e - splat(TAU), e);
                    let e = e.simd_lt(splat(-PI)).bitselect(e + splat(TAU), e);
                    let u = e * inv_sigma;
                    c - splat(0.5) * u * u
                })
            }
            Model::Planar { zx, zy, cov, c, absolute: false } => {
                detection(row, xs, inside, |dx| c - 0.5 * cov.mahalanobis2(zx - dx, zy - dy))
            }
            Model::Planar { zx, zy, cov, c, absolute: true } => {
                // Of the cell's own position: its centre, not the offset.
                let centers = &self.grid.centers()[first..first + n];
                let cy = centers.first().map_or(0.0, |c| c.y);
                for ((a, c0), &i) in row.iter_mut().zip(centers).zip(inside) {
                    let l = c - 0.5 * cov.mahalanobis2(zx - c0.x, zy - cy);
                    *a += if i { l } else { f64::NEG_INFINITY };
                }
            }
            Model::BinaryHit { c, cov } => {
                detection(row, xs, inside, |dx| c - 0.5 * cov.mahalanobis2(dx, dy))
            }
        }
        row
    }
}

/// A detection's cell loop: `density(dx)` inside the domain, `-inf` outside.
#[inline(always)]
fn detection(row: &mut [f64], xs: &[f64], inside: &[bool], density: impl Fn(f64) -> f64) {
    for ((a, &dx), &i) in row.iter_mut().zip(xs).zip(inside) {
        let l = density(dx);
        *a += if i { l } else { f64::NEG_INFINITY };
    }
}

/// [`detection`] four cells at a time: the densities stored straight into
/// `row` (the last lanes of a short chunk computed on a copy of the row's
/// last cell and dropped), then `-inf` where the domain excludes a cell.
#[inline(always)]
fn detection_x4(row: &mut [f64], xs: &[f64], inside: &[bool], density: impl Fn(f64x4) -> f64x4) {
    let n = row.len().min(xs.len()).min(inside.len());
    let Some(&last) = xs[..n].last() else { return };
    let (whole, rest) = (n / 4 * 4, n % 4);
    // Whole chunks with fixed-size copies (a copy of a length known only
    // at run time is a call to memcpy per chunk).
    for (out, dx) in row[..whole].chunks_exact_mut(4).zip(xs[..whole].chunks_exact(4)) {
        let dx: [f64; 4] = [dx[0], dx[1], dx[2], dx[3]];
        let l = density(f64x4::new(dx)).to_array();
        out.copy_from_slice(&l);
    }
    if rest > 0 {
        let mut lanes = [last; 4];
        lanes[..rest].copy_from_slice(&xs[whole..n]);
        let l = density(f64x4::new(lanes)).to_array();
        row[whole..n].copy_from_slice(&l[..rest]);
    }
    for (a, &i) in row[..n].iter_mut().zip(inside) {
        *a = if i { *a } else { f64::NEG_INFINITY };
    }
}

/// What one reading contributes, with its constants worked out.
#[derive(Clone, Copy)]
enum Model {
    /// A miss of a sensor whose detection chance is `p_detect` everywhere
    /// in its domain: `ln(1 - p_detect)` inside.
    Miss {
        inside: f64,
    },
    /// A binary sensor's miss: `ln(1 - p_detect * peak * e^(-m/2))` inside.
    BinaryMiss {
        p: f64,
        cov: Cov2,
    },
    /// `c - u^2 / 2`, `u = (z - range) / sigma`.
    Range {
        z: f64,
        inv_sigma: f64,
        c: f64,
    },
    /// `c - u^2 / 2`, `u` the wrapped bearing error over sigma.
    Bearing {
        z: f64,
        inv_sigma: f64,
        c: f64,
    },
    /// A planar Gaussian of the offset (`absolute`: of the position).
    Planar {
        zx: f64,
        zy: f64,
        cov: Cov2,
        c: f64,
        absolute: bool,
    },
    /// `ln(p_detect * peak) - m / 2`.
    BinaryHit {
        c: f64,
        cov: Cov2,
    },
    Impossible,
}

impl Model {
    fn new(model: SensorModel, reading: &Reading, p_detect: f64) -> Model {
        let ln_pd = p_detect.ln();
        let normal = |sigma: f64| ln_pd - sigma.ln() - 0.5 * TAU.ln();
        let gaussian = |cov: Cov2| ln_pd - TAU.ln() - 0.5 * cov.det().ln();
        let built = match (model, reading) {
            (SensorModel::Binary { det_cov, peak }, Reading::Miss) => {
                Cov2::new(det_cov).map(|cov| Model::BinaryMiss { p: p_detect * peak, cov })
            }
            (_, Reading::Miss) => Some(Model::Miss { inside: (-p_detect).ln_1p() }),
            (SensorModel::Range { sigma }, Reading::Scalar(z)) => {
                Some(Model::Range { z: *z, inv_sigma: 1.0 / sigma, c: normal(sigma) })
            }
            (SensorModel::Bearing { sigma }, Reading::Scalar(z)) => {
                Some(Model::Bearing { z: wrap_angle(*z), inv_sigma: 1.0 / sigma, c: normal(sigma) })
            }
            (SensorModel::RangeBearing { cov }, Reading::Planar(z)) => Cov2::new(cov).map(|cov| {
                Model::Planar { zx: z.x, zy: z.y, cov, c: gaussian(cov), absolute: false }
            }),
            (SensorModel::LinearFov { cov }, Reading::Planar(z)) => Cov2::new(cov).map(|cov| {
                Model::Planar { zx: z.x, zy: z.y, cov, c: gaussian(cov), absolute: true }
            }),
            (SensorModel::Binary { det_cov, peak }, Reading::Scalar(z)) if *z == 1.0 => {
                Cov2::new(det_cov).map(|cov| Model::BinaryHit { c: ln_pd + peak.ln(), cov })
            }
            _ => None,
        };
        match built {
            // The constants are NaN only for a spec validation refuses
            // (p_detect or sigma out of range): impossible, as the oracle.
            Some(m) if m.constants_finite() => m,
            _ => Model::Impossible,
        }
    }

    fn constants_finite(&self) -> bool {
        match *self {
            Model::Miss { inside } => !inside.is_nan(),
            Model::BinaryMiss { p, .. } => p.is_finite(),
            Model::Range { z, inv_sigma, c } | Model::Bearing { z, inv_sigma, c } => {
                z.is_finite() && inv_sigma.is_finite() && !c.is_nan() && c < f64::INFINITY
            }
            Model::Planar { zx, zy, c, .. } => zx.is_finite() && zy.is_finite() && !c.is_nan(),
            Model::BinaryHit { c, .. } => !c.is_nan(),
            Model::Impossible => true,
        }
    }
}

/// The sensing domain's test, per row.
struct Domain {
    max_range2: Option<f64>,
    /// Heading and half-width of the field of view.
    fov: Option<(f64, f64)>,
}

impl Domain {
    fn new(spec: &SensorSpec, pose: Pose) -> Domain {
        Domain {
            // NaN compares false: everything outside, as in_domain.
            max_range2: spec.domain.max_range.map(|r| if r >= 0.0 { r * r } else { f64::NAN }),
            fov: spec.domain.fov.map(|fov| (pose.theta, 0.5 * fov)),
        }
    }

    fn row(&self, xs: &[f64], dy: f64, inside: &mut [bool]) {
        if self.max_range2.is_none() && self.fov.is_none() {
            return; // all true from the start
        }
        for (i, &dx) in inside.iter_mut().zip(xs) {
            let d2 = dx * dx + dy * dy;
            let within = self.max_range2.is_none_or(|r2| d2 <= r2);
            let in_view = self.fov.is_none_or(|(theta, half)| {
                d2 == 0.0 || wrap_angle(atan2(dy, dx) - theta).abs() <= half
            });
            *i = within && in_view;
        }
    }
}

#[cfg(test)]
#[path = "map_tests.rs"]
mod tests;
