//! The Bayes update of Eq. 3.4: multiply the PDF by the product of the
//! likelihoods of a set of readings, then normalise.
//!
//! Done in log space: a long run multiplies thousands of small likelihoods,
//! and a straight product would underflow to an all-zero grid long before
//! the evidence is actually contradictory.

use std::cell::RefCell;
use std::ops::Range;

use protocol::sensor::{Reading, SensorSpec};
use protocol::{Pose, Step};

use super::error::Divergence;
use super::grid::Grid;
use super::log_sum::{LogSum, MAX_TERMS};
use super::map_cache::{extend, MapCache, ObservationKey};
use super::pdf::{total, zero_negligible_total, Pdf};
use wide::f64x4;

use crate::fastmath::{exp_nonpositive_x4, EXP_FLOOR};
use crate::sensor::LikelihoodRows;

/// One reading with what is needed to score it: the sensor that made it
/// (the robot's own or a peer's) and the pose it was made from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation<'a> {
    pub spec: &'a SensorSpec,
    pub pose: Pose,
    pub reading: Reading,
}

/// Replaces `pdf` by `pdf * prod_j L(z_j)`, normalised.
///
/// The result is bit-for-bit independent of the order of `observations`:
/// their log-likelihood maps are summed in one canonical order (of their
/// bits, [`ObservationKey`]), so two robots fusing the same set in
/// different orders hold the same PDF. An empty set leaves the PDF exactly
/// as it was.
///
/// If the product is zero in every cell, returns
/// [`Divergence::NoConsistentCell`] and leaves `pdf` unchanged (likewise
/// [`Divergence::GridMismatch`] for a PDF of another grid).
pub fn update(
    pdf: &mut Pdf,
    grid: &Grid,
    observations: &[Observation<'_>],
) -> Result<(), Divergence> {
    update_cached(pdf, grid, observations, None)
}

/// [`update`], taking the maps of readings fused at `time` before from
/// `cache` and keeping the new ones there. The result is the same bit for
/// bit.
pub(crate) fn update_cached(
    pdf: &mut Pdf,
    grid: &Grid,
    observations: &[Observation<'_>],
    mut cache: Option<(&mut MapCache, Step)>,
) -> Result<(), Divergence> {
    if pdf.len() != grid.cells() {
        return Err(Divergence::GridMismatch { pdf: pdf.len(), grid: grid.cells() });
    }
    if observations.is_empty() {
        return Ok(());
    }
    let mut keyed: Vec<(ObservationKey, &Observation<'_>)> =
        observations.iter().map(|o| (ObservationKey::of(o.spec, o.pose, &o.reading), o)).collect();
    keyed.sort_unstable_by_key(|(k, _)| *k);
    let cells = grid.cells();
    let nx = grid.nx();
    // Only the cells the prior holds can hold the posterior: the maps are
    // made there alone (each reading's set up once, on first use).
    let need = alive_spans(pdf.as_slice(), nx);
    let mut maps: Vec<Option<LikelihoodRows<'_>>> = keyed.iter().map(|_| None).collect();
    let add = |i: usize, iy: usize, cols: Range<usize>, sum: &mut LogSum| {
        if cols.is_empty() {
            return;
        }
        let o = keyed[i].1;
        let map = maps[i].get_or_insert_with(|| LikelihoodRows::new(grid, o.spec, o.pose, &o.reading));
        sum.add_at(iy * nx + cols.start, map.row(iy, cols));
    };
    let keys: Vec<ObservationKey> = keyed.iter().map(|(k, _)| *k).collect();
    let alive = span_cells(&need, nx);
    match cache.as_mut() {
        // Past MAX_TERMS a sum may round: sum afresh in the canonical order.
        Some((cache, time)) if keys.len() <= MAX_TERMS => {
            posterior(pdf, cache.sum(*time, &keys, cells, &need, add), &alive)
        }
        _ => {
            let mut sum = LogSum::zeros(cells);
            extend(&mut sum, &mut vec![0..0; need.len()], keys.len(), &[], &need, add);
            posterior(pdf, &sum, &alive)
        }
    }
}

/// Per row, the columns from its first to its last alive cell (mass > 0;
/// empty if none): outside them the posterior is 0 whatever the maps.
fn alive_spans(prior: &[f64], nx: usize) -> Vec<Range<usize>> {
    let alive = |p: &f64| *p > 0.0;
    prior
        .chunks_exact(nx)
        .map(|row| match (row.iter().position(alive), row.iter().rposition(alive)) {
            (Some(first), Some(last)) => first..last + 1,
            _ => 0..0,
        })
        .collect()
}

/// The cells of `spans` (per row of `nx`) as ranges of the whole grid.
fn span_cells(spans: &[Range<usize>], nx: usize) -> Vec<Range<usize>> {
    spans.iter().enumerate().map(|(iy, s)| iy * nx + s.start..iy * nx + s.end).collect()
}

/// Below this total the fast product may have lost precision to
/// underflow, and the exact log-space form is used instead.
const MIN_FAST_TOTAL: f64 = 1e-200;

/// Four cells' prior, log-likelihood sum and whether they are alive
/// (prior > 0, false for NaN), from `start`; the lanes at or past `end`
/// are dead.
#[inline(always)]
fn lanes(prior: &[f64], hi: &[f64], lo: &[f64], start: usize, end: usize) -> (f64x4, f64x4, f64x4) {
    let (mut p, mut v) = ([0.0; 4], [f64::NEG_INFINITY; 4]);
    if end - start >= 4 {
        // Fixed-size loads: no loop, no bounds to test per lane.
        let (pr, h, l) = (&prior[start..start + 4], &hi[start..start + 4], &lo[start..start + 4]);
        p = [pr[0], pr[1], pr[2], pr[3]];
        v = [h[0] + l[0], h[1] + l[1], h[2] + l[2], h[3] + l[3]];
    } else {
        for j in 0..end - start {
            p[j] = prior[start + j];
            v[j] = hi[start + j] + lo[start + j];
        }
    }
    let p = f64x4::new(p);
    (p, f64x4::new(v), p.simd_gt(f64x4::ZERO))
}

/// The largest sum over the alive cells (`-inf` if none is), all of
/// which are in `alive` (ranges of cells).
fn alive_max(prior: &[f64], sum: &LogSum, alive: &[Range<usize>]) -> f64 {
    let (hi, lo) = sum.parts();
    let mut best = f64x4::splat(f64::NEG_INFINITY);
    for cells in alive {
        for start in cells.clone().step_by(4) {
            let (_, v, alive) = lanes(prior, hi, lo, start, cells.end);
            // The sums are never NaN (LogSum maps NaN terms to -inf).
            best = best.max(alive.bitselect(v, f64x4::splat(f64::NEG_INFINITY)));
        }
    }
    best.to_array().into_iter().fold(f64::NEG_INFINITY, f64::max)
}

/// `p exp(sum - max)` per cell into `out`, four cells at a time; 0 where
/// the cell is dead, and where it is more than `-EXP_FLOOR` below the best
/// (`exp` is 0 there), without its `exp` when all four are.
fn fast_product(prior: &[f64], sum: &LogSum, max: f64, alive: &[Range<usize>], out: &mut Vec<f64>) {
    let (hi, lo) = sum.parts();
    let splat = f64x4::splat;
    let floor = splat(max + EXP_FLOOR);
    out.clear();
    out.resize(prior.len(), 0.0);
    for cells in alive {
        for start in cells.clone().step_by(4) {
            let (p, v, alive) = lanes(prior, hi, lo, start, cells.end);
            let live = alive & v.simd_gt(floor);
            if live.any() {
                // exp of -inf is 0 (below the floor), so dead lanes give 0.
                let e = exp_nonpositive_x4(live.bitselect(v - splat(max), splat(f64::NEG_INFINITY)));
                let m = live.bitselect(p * e, f64x4::ZERO).to_array();
                if start + 4 <= cells.end {
                    out[start..start + 4].copy_from_slice(&m);
                } else {
                    out[start..cells.end].copy_from_slice(&m[..cells.end - start]);
                }
            }
        }
    }
}

thread_local! {
    /// The posterior's masses before they replace the prior's, which are
    /// kept here for the next update: no allocation per update.
    static MASSES: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// `pdf * exp(sum)`, normalised, negligible masses zero
/// ([`zero_negligible_total`]).
///
/// Fast form: `p * exp(sum - max sum)`, one `exp` per cell and no `ln`.
/// Its factors are at most 1 and the best cell's is 1, so the product
/// only loses precision where the prior itself is below ~1e-200 of its
/// best cell; the total says when, and the exact form
/// `exp(ln p + sum - max)` then takes over.
///
/// `sum` need only hold the cells of `alive` (ranges of cells that hold
/// every alive cell of the prior).
fn posterior(pdf: &mut Pdf, sum: &LogSum, alive: &[Range<usize>]) -> Result<(), Divergence> {
    let max = alive_max(pdf.as_slice(), sum, alive);
    if max == f64::NEG_INFINITY {
        return Err(Divergence::NoConsistentCell);
    }
    MASSES.with(|masses| product(pdf, sum, max, alive, &mut masses.borrow_mut()))
}

fn product(
    pdf: &mut Pdf,
    sum: &LogSum,
    max: f64,
    alive_cells: &[Range<usize>],
    masses: &mut Vec<f64>,
) -> Result<(), Divergence> {
    let alive = |p: f64| p > 0.0; // false for NaN as well as for 0
    fast_product(pdf.as_slice(), sum, max, alive_cells, masses);
    let mut mass = total(masses);
    if !(mass > MIN_FAST_TOTAL && mass.is_finite()) {
        let log_post = pdf.as_slice().iter().zip(sum.values()).map(|(&p, l)| {
            if alive(p) {
                p.ln() + l
            } else {
                f64::NEG_INFINITY
            }
        });
        let max = log_post.clone().fold(f64::NEG_INFINITY, f64::max);
        if max == f64::NEG_INFINITY {
            return Err(Divergence::NoConsistentCell);
        }
        // Shifting by the maximum puts the best cell at exp(0) = 1, so the
        // sum cannot underflow.
        masses.iter_mut().zip(log_post).for_each(|(m, l)| *m = (l - max).exp());
        mass = total(masses);
    }
    let mass = zero_negligible_total(masses, mass);
    if pdf.set_normalised(masses, mass) {
        Ok(())
    } else {
        // Unreachable with a finite maximum, but a PDF must never be left
        // half-written: report it as what it would be.
        Err(Divergence::NoConsistentCell)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::sensor::{SensorDomain, SensorModel};
    use protocol::{GridSpec, Vec2};

    fn grid() -> Grid {
        Grid::new(GridSpec { x_min: 0.0, x_max: 10.0, y_min: 0.0, y_max: 10.0, nx: 20, ny: 20 })
            .expect("valid grid")
    }

    fn range(sigma: f64) -> SensorSpec {
        SensorSpec { model: SensorModel::Range { sigma }, domain: SensorDomain::default() }
    }

    fn bearing(sigma: f64) -> SensorSpec {
        SensorSpec { model: SensorModel::Bearing { sigma }, domain: SensorDomain::default() }
    }

    #[test]
    fn order_does_not_matter() {
        let g = grid();
        let (r, b) = (range(0.8), bearing(0.2));
        let obs = [
            Observation {
                spec: &r,
                pose: Pose { x: 1.0, y: 1.0, theta: 0.0 },
                reading: Reading::Scalar(5.0),
            },
            Observation {
                spec: &b,
                pose: Pose { x: 9.0, y: 1.0, theta: 0.0 },
                reading: Reading::Scalar(2.3),
            },
            Observation {
                spec: &r,
                pose: Pose { x: 5.0, y: 9.0, theta: 0.0 },
                reading: Reading::Scalar(4.1),
            },
            Observation {
                spec: &b,
                pose: Pose { x: 1.0, y: 8.0, theta: 0.0 },
                reading: Reading::Scalar(-0.7),
            },
        ];
        let mut forward = Pdf::uniform(&g);
        update(&mut forward, &g, &obs).expect("consistent");
        let mut reversed_obs = obs;
        reversed_obs.reverse();
        reversed_obs.swap(0, 2);
        let mut reversed = Pdf::uniform(&g);
        update(&mut reversed, &g, &reversed_obs).expect("consistent");
        assert_eq!(forward, reversed, "bit-exact regardless of order");
        // One-at-a-time differs only by rounding.
        let mut sequential = Pdf::uniform(&g);
        for o in &obs {
            update(&mut sequential, &g, std::slice::from_ref(o)).expect("consistent");
        }
        let diff = forward.as_slice().iter().zip(sequential.as_slice()).map(|(a, b)| (a - b).abs());
        assert!(diff.fold(0.0, f64::max) < 1e-14);
        assert!((forward.as_slice().iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn matches_direct_product() {
        let g = grid();
        let r = range(1.0);
        let pose = Pose { x: 2.0, y: 3.0, theta: 0.0 };
        let mut pdf = Pdf::uniform(&g);
        update(&mut pdf, &g, &[Observation { spec: &r, pose, reading: Reading::Scalar(4.0) }])
            .expect("consistent");
        let w: Vec<f64> = g
            .centers()
            .iter()
            .map(|c| (-0.5 * (4.0 - c.dist(pose.position())).powi(2)).exp())
            .collect();
        let total: f64 = w.iter().sum();
        for (p, w) in pdf.as_slice().iter().zip(&w) {
            assert!((p - w / total).abs() < 1e-15);
        }
    }

    #[test]
    fn long_runs_do_not_underflow() {
        // 2000 sharp range readings: the straight product would be ~1e-2000.
        let g = grid();
        let r = range(0.05);
        let pose = Pose { x: 0.0, y: 0.0, theta: 0.0 };
        let target = g.center(210);
        let z = Reading::Scalar(target.dist(pose.position()) + 0.3);
        let mut pdf = Pdf::uniform(&g);
        for _ in 0..2000 {
            update(&mut pdf, &g, &[Observation { spec: &r, pose, reading: z }])
                .expect("consistent");
        }
        assert!(pdf.as_slice().iter().all(|p| p.is_finite()));
        assert!((pdf.as_slice().iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn contradiction_is_reported_and_pdf_kept() {
        let g = grid();
        // A range sensor that can only see 1 m, with p_detect = 1: a miss
        // rules out the disc, a detection rules out everything else.
        let s = SensorSpec {
            model: SensorModel::Range { sigma: 0.1 },
            domain: SensorDomain { max_range: Some(1.0), fov: None, p_detect: 1.0 },
        };
        let pose = Pose { x: 5.0, y: 5.0, theta: 0.0 };
        let mut pdf = Pdf::uniform(&g);
        let before = pdf.clone();
        let obs = [
            Observation { spec: &s, pose, reading: Reading::Miss },
            Observation { spec: &s, pose, reading: Reading::Scalar(0.5) },
        ];
        assert_eq!(update(&mut pdf, &g, &obs), Err(Divergence::NoConsistentCell));
        assert_eq!(pdf, before);
        assert!(pdf.as_slice().iter().all(|p| !p.is_nan()));
    }

    #[test]
    fn negative_information_removes_the_seen_region() {
        let g = grid();
        let s = SensorSpec {
            model: SensorModel::Range { sigma: 0.1 },
            domain: SensorDomain { max_range: Some(2.0), fov: None, p_detect: 0.9 },
        };
        let pose = Pose { x: 5.0, y: 5.0, theta: 0.0 };
        let mut pdf = Pdf::uniform(&g);
        update(&mut pdf, &g, &[Observation { spec: &s, pose, reading: Reading::Miss }])
            .expect("ok");
        let inside = g.cell_of(Vec2::new(5.2, 5.2)).expect("in field");
        let outside = g.cell_of(Vec2::new(9.0, 9.0)).expect("in field");
        assert!((pdf.mass(inside) / pdf.mass(outside) - 0.1).abs() < 1e-12);
    }

    #[test]
    fn pdf_of_another_grid_is_refused() {
        let g = grid();
        let other =
            Grid::new(GridSpec { x_min: 0.0, x_max: 1.0, y_min: 0.0, y_max: 1.0, nx: 2, ny: 2 })
                .expect("valid grid");
        let mut pdf = Pdf::uniform(&other);
        let r = range(1.0);
        let obs = [Observation { spec: &r, pose: Pose::default(), reading: Reading::Scalar(1.0) }];
        assert_eq!(update(&mut pdf, &g, &obs), Err(Divergence::GridMismatch { pdf: 4, grid: 400 }));
        let predictor = crate::filter::Predictor::new(
            &g,
            &protocol::model::TargetModel { drift: Vec2::new(1.0, 0.0), sigma: 0.0 },
        )
        .expect("valid model");
        assert!(matches!(predictor.predict(&mut pdf), Err(Divergence::GridMismatch { .. })));
    }
}

/// The replay cache against the plain update.
#[cfg(test)]
#[path = "update_cache_tests.rs"]
mod cache_tests;
