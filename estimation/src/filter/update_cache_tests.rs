//! The replay cache against the plain update.

use super::*;
use crate::filter::map_cache::sum_bytes;
use crate::sensor::log_likelihood_rows;
use proptest::prelude::*;
use protocol::sensor::{SensorDomain, SensorModel};
use protocol::GridSpec;

fn cache_grid() -> Grid {
    Grid::new(GridSpec { x_min: 0.0, x_max: 20.0, y_min: 0.0, y_max: 10.0, nx: 40, ny: 20 })
        .expect("valid grid")
}

fn specs() -> [SensorSpec; 2] {
    let d = SensorDomain::default();
    [
        SensorSpec { model: SensorModel::Range { sigma: 1.5 }, domain: d },
        SensorSpec { model: SensorModel::Bearing { sigma: 0.2 }, domain: d },
    ]
}

fn obs(specs: &[SensorSpec; 2], j: usize, t: Step) -> Observation<'_> {
    let a = j as f64 + 0.3 * f64::from(t);
    Observation {
        spec: &specs[j % 2],
        pose: Pose { x: 10.0 + 8.0 * a.cos(), y: 5.0 + 4.0 * a.sin(), theta: 0.0 },
        reading: Reading::Scalar(if j.is_multiple_of(2) { 6.0 + a.sin() } else { a.cos() }),
    }
}

/// Replays as FIFO runs them (a growing set per time, every earlier
/// time again), with a bound that holds a handful of maps: every
/// result equals the uncached update bit for bit, and the bound holds.
#[test]
fn cached_updates_are_the_uncached_ones_bit_for_bit_within_the_bound() {
    let (g, s) = (cache_grid(), specs());
    let cells = g.cells();
    for limit in [0, 3 * sum_bytes(cells, g.ny()), super::super::map_cache::DEFAULT_BYTES] {
        let mut cache = MapCache::new(limit);
        for k in 1..=8u32 {
            for t in 1..=k {
                // Time t holds the pairs of robots 0..=(k - t), shuffled.
                let mut set: Vec<Observation<'_>> =
                    (0..=(k - t) as usize).map(|j| obs(&s, j, t)).collect();
                let n = set.len();
                set.rotate_left(k as usize % n);
                let (mut cached, mut plain) = (Pdf::uniform(&g), Pdf::uniform(&g));
                update_cached(&mut cached, &g, &set, Some((&mut cache, t)))
                    .expect("consistent");
                update(&mut plain, &g, &set).expect("consistent");
                let bits =
                    |p: &Pdf| p.as_slice().iter().map(|m| m.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&cached), bits(&plain), "limit {limit}, step {k}, time {t}");
                let (_, bytes) = cache.size();
                assert!(bytes <= limit.max(sum_bytes(cells, g.ny())), "{bytes} > {limit}");
            }
        }
    }
}

/// A replay past a forgotten time: the sums of later times are kept
/// (a replay reuses them, same bits), those of earlier ones are gone.
#[test]
fn forgotten_times_are_dropped_and_later_ones_kept() {
    let (g, s) = (cache_grid(), specs());
    let mut cache = MapCache::new(super::super::map_cache::DEFAULT_BYTES);
    let fuse = |cache: &mut MapCache, t: Step| {
        let set: Vec<Observation<'_>> = (0..3).map(|j| obs(&s, j, t)).collect();
        let mut pdf = Pdf::uniform(&g);
        update_cached(&mut pdf, &g, &set, Some((cache, t))).expect("consistent");
        pdf
    };
    let first: Vec<Pdf> = (1..=6).map(|t| fuse(&mut cache, t)).collect();
    assert_eq!(cache.size().0, 6);
    cache.forget_through(4);
    assert_eq!(cache.size().0, 2, "times 5 and 6 are left");
    assert_eq!(fuse(&mut cache, 5), first[4]);
    assert_eq!(fuse(&mut cache, 6), first[5]);
    assert_eq!(cache.size().0, 2, "reused, not made again");
}

/// The update as it was before the maps were cut to the prior's
/// cells: every map over the whole grid.
fn whole_grid(pdf: &mut Pdf, g: &Grid, set: &[Observation<'_>]) -> Result<(), Divergence> {
    let mut sum = LogSum::zeros(g.cells());
    for o in set {
        log_likelihood_rows(g, o.spec, o.pose, &o.reading, |iy, row| {
            sum.add_at(iy * g.nx(), row)
        });
    }
    posterior(pdf, &sum, &[0..g.cells()])
}

/// A prior held on a disc (with holes of exact zeros), as a localised
/// PDF is after some steps.
fn disc(g: &Grid, cx: f64, cy: f64, r: f64, holes: u64) -> Pdf {
    let w = g
        .centers()
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let inside = (c.x - cx).hypot(c.y - cy) <= r && (i as u64 * 7919 + holes) % 5 != 0;
            if inside {
                1.0 + (i % 13) as f64
            } else {
                0.0
            }
        })
        .collect();
    Pdf::from_weights(g, w).expect("the disc holds a cell")
}

proptest! {
    /// Replays with a different localised prior each time (so the
    /// cached sums are extended row by row), against the whole-grid
    /// update: the same bits, cached or not.
    #[test]
    fn maps_over_the_priors_cells_give_the_whole_grids_bits(
        discs in prop::collection::vec((2.0..18.0, 1.0..9.0, 1.5..8.0, 0u64..5), 1..12),
    ) {
        let (g, s) = (cache_grid(), specs());
        let mut cache = MapCache::new(super::super::map_cache::DEFAULT_BYTES);
        let bits = |p: &Pdf| p.as_slice().iter().map(|m| m.to_bits()).collect::<Vec<_>>();
        for (k, &(cx, cy, r, holes)) in discs.iter().enumerate() {
            let t = (k % 3) as Step;
            let set: Vec<Observation<'_>> = (0..=k % 5).map(|j| obs(&s, j, t)).collect();
            let prior = disc(&g, cx, cy, r, holes);
            let (mut cached, mut plain, mut whole) = (prior.clone(), prior.clone(), prior);
            let a = update_cached(&mut cached, &g, &set, Some((&mut cache, t)));
            let b = update(&mut plain, &g, &set);
            let c = whole_grid(&mut whole, &g, &set);
            prop_assert_eq!(a, c);
            prop_assert_eq!(b, c);
            prop_assert_eq!(bits(&cached), bits(&whole));
            prop_assert_eq!(bits(&plain), bits(&whole));
        }
    }
}
