//! The particle-filter DBFs against their grid twins: the same buffers and
//! schedule, the same readings, in process and in lockstep.
//!
//! - `configs/ring6-static-hetero.toml` (a fixed ring of six, three bearing
//!   sensors of 0.5 rad and three range sensors of 5 m alternating, one
//!   static target, a 100 x 100 grid of 1 m cells): over ten seeds the
//!   particle filter's final MAP error is within two cells of the grid's,
//!   for LIFO and for FIFO. The same with the target moving.
//! - Determinism: the same run twice gives the same particle sets bit for
//!   bit; FIFO-PF's estimates are the same with and without trimming
//!   (Theorem 3) and with and without its replay cache.

use std::num::NonZeroUsize;

use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

use protocol::agent_to_agent::{Pair, TargetReading, TrackRow};
use protocol::model::{FifoOptions, TargetModel};
use protocol::sensor::{SensorDomain, SensorModel, SensorSpec};
use protocol::{AgentId, GridSpec, Pose, Step, Vec2};

use super::testkit::{fjsc, lockstep, world, Links, World};
use super::{FifoDbf, FifoPf, Incoming, LifoDbf, LifoPf};
use crate::filter::{BayesFilter, Grid, ParticleParams, Pdf, DEFAULT_PARTICLES};
use crate::sensor::{agent_rng, observe};

type FifoMessage = (Vec<Pair>, Vec<TrackRow>);

const SEEDS: u64 = 10;
const STEPS: Step = 50;
/// Two cells of the ring6 grid, in metres.
const TWO_CELLS: f64 = 2.0;
const STATIC_TARGET: Vec2 = Vec2::new(62.0, 38.0);
/// Any constant will do: the tests only compare runs with the same one.
const STREAM: u64 = 0x5EED;

/// The field and grid of ring6-static-hetero.
fn ring6_grid() -> Grid {
    Grid::new(GridSpec { x_min: 0.0, x_max: 100.0, y_min: 0.0, y_max: 100.0, nx: 100, ny: 100 })
        .expect("valid grid")
}

/// The robots of ring6-static-hetero, in file order: sensor and pose.
fn ring6_team() -> (Vec<SensorSpec>, Vec<Pose>) {
    let at = [(12.0, 15.0), (50.0, 8.0), (90.0, 20.0), (88.0, 80.0), (45.0, 92.0), (8.0, 70.0)];
    let sensors = (0..6)
        .map(|j| {
            let model = if j % 2 == 0 {
                SensorModel::Bearing { sigma: 0.5 }
            } else {
                SensorModel::Range { sigma: 5.0 }
            };
            SensorSpec { model, domain: SensorDomain::default() }
        })
        .collect();
    let poses = at.iter().map(|&(x, y)| Pose { x, y, theta: 0.0 }).collect();
    (sensors, poses)
}

/// The fixed ring 0 - 1 - ... - 5 - 0, both directions, every step.
fn ring(n: usize, steps: Step) -> Links {
    let edges: Vec<(usize, usize)> =
        (0..n).flat_map(|i| [(i, (i + 1) % n), ((i + 1) % n, i)]).collect();
    Links { n, steps: vec![edges; steps as usize] }
}

/// Every robot's pair of every step (`pairs[j][t - 1]`) for a target at
/// `truth[t - 1]`, each robot drawing its noise from its agent stream.
fn ring6_pairs(seed: u64, truth: &[Vec2]) -> (Vec<SensorSpec>, Vec<Vec<Pair>>) {
    let (sensors, poses) = ring6_team();
    let pairs = (0..sensors.len())
        .map(|j| {
            let mut rng = agent_rng(seed, j as AgentId);
            truth
                .iter()
                .enumerate()
                .map(|(t, &x)| Pair {
                    agent: j as AgentId,
                    step: t as Step + 1,
                    pose: poses[j],
                    readings: vec![TargetReading {
                        target: 0,
                        reading: observe(&sensors[j], poses[j], x, &mut rng),
                    }],
                })
                .collect()
        })
        .collect();
    (sensors, pairs)
}

/// A target moving by `model` from `start`: the path the filters assume.
fn moving_truth(seed: u64, start: Vec2, model: TargetModel, steps: Step) -> Vec<Vec2> {
    let mut rng = StdRng::seed_from_u64(seed ^ 0x7A26E7);
    let mut x = start;
    (0..steps)
        .map(|_| {
            let now = x;
            let (u, v): (f64, f64) =
                (StandardNormal.sample(&mut rng), StandardNormal.sample(&mut rng));
            x = Vec2::new(
                x.x + model.drift.x + model.sigma * u,
                x.y + model.drift.y + model.sigma * v,
            );
            now
        })
        .collect()
}

fn particles(seed: u64, agent: usize) -> ParticleParams {
    ParticleParams::new(DEFAULT_PARTICLES, seed, agent as AgentId, STREAM)
}

/// LIFO-DBF on `F` for every robot, run in lockstep over `links`.
fn run_lifo<F: BayesFilter>(
    links: &Links,
    pairs: &[Vec<Pair>],
    mut make: impl FnMut(usize) -> LifoDbf<F>,
) -> Vec<LifoDbf<F>> {
    let mut robots: Vec<LifoDbf<F>> = (0..links.n).map(&mut make).collect();
    lockstep(
        links,
        &mut robots,
        |f, i, k, got: &[&Vec<Pair>]| {
            let cbs: Vec<&[Pair]> = got.iter().map(|cb| cb.as_slice()).collect();
            let out = f.step(k, pairs[i][k as usize - 1].clone(), &cbs).expect("valid step");
            assert_eq!(out.rejected_buffers, 0);
            f.outgoing()
        },
        |_, _, _| {},
    );
    robots
}

/// FIFO-DBF on `F` for every robot, run in lockstep over `links`; `check`
/// sees every robot after each of its steps.
fn run_fifo<F: BayesFilter>(
    links: &Links,
    pairs: &[Vec<Pair>],
    mut make: impl FnMut(usize) -> FifoDbf<F>,
    check: impl FnMut(Step, usize, &FifoDbf<F>),
) -> Vec<FifoDbf<F>> {
    let mut robots: Vec<FifoDbf<F>> = (0..links.n).map(&mut make).collect();
    lockstep(
        links,
        &mut robots,
        |f, i, k, got: &[&FifoMessage]| {
            let incoming: Vec<Incoming<'_>> =
                got.iter().map(|(pairs, track_list)| Incoming { pairs, track_list }).collect();
            let out = f.step(k, pairs[i][k as usize - 1].clone(), &incoming).expect("valid step");
            assert_eq!(out.rejected_buffers, 0);
            f.outgoing()
        },
        check,
    );
    robots
}

/// Mean over robots of the distance from the MAP estimate to `truth`.
fn mean_map_error<'a>(posteriors: impl Iterator<Item = &'a Pdf>, g: &Grid, truth: Vec2) -> f64 {
    let errors: Vec<f64> = posteriors.map(|p| p.map(g).dist(truth)).collect();
    errors.iter().sum::<f64>() / errors.len() as f64
}

/// Mean final MAP errors over seeds, grid and particle filter, of the LIFO
/// runs on ring6 for a target following `truth(seed)`.
fn lifo_errors(models: &[TargetModel], truth: impl Fn(u64) -> Vec<Vec2>, seeds: u64) -> (f64, f64) {
    let g = ring6_grid();
    let (mut grid_total, mut pf_total) = (0.0, 0.0);
    for seed in 0..seeds {
        let path = truth(seed);
        let (sensors, pairs) = ring6_pairs(seed, &path);
        let links = ring(sensors.len(), path.len() as Step);
        let at = path[path.len() - 1];
        let grid = run_lifo(&links, &pairs, |i| {
            LifoDbf::new(i as AgentId, g.clone(), sensors.clone(), models.to_vec()).expect("valid")
        });
        let pf = run_lifo(&links, &pairs, |i| {
            LifoPf::with_filter(
                i as AgentId,
                g.clone(),
                sensors.clone(),
                models.to_vec(),
                &particles(seed, i),
            )
            .expect("valid")
        });
        let e_grid = mean_map_error(grid.iter().filter_map(|f| f.posterior(0)), &g, at);
        let e_pf = mean_map_error(pf.iter().filter_map(|f| f.posterior(0)), &g, at);
        println!("lifo seed {seed}: grid {e_grid:.2} m, pf {e_pf:.2} m");
        grid_total += e_grid;
        pf_total += e_pf;
    }
    (grid_total / seeds as f64, pf_total / seeds as f64)
}

/// As [`lifo_errors`], for FIFO (trimming on, the default replay cache).
fn fifo_errors(models: &[TargetModel], truth: impl Fn(u64) -> Vec<Vec2>, seeds: u64) -> (f64, f64) {
    let g = ring6_grid();
    let options = FifoOptions::default();
    let (mut grid_total, mut pf_total) = (0.0, 0.0);
    for seed in 0..seeds {
        let path = truth(seed);
        let (sensors, pairs) = ring6_pairs(seed, &path);
        let links = ring(sensors.len(), path.len() as Step);
        let at = path[path.len() - 1];
        let make_grid = |i: usize| {
            FifoDbf::new(i as AgentId, g.clone(), sensors.clone(), models.to_vec(), options, 1)
                .expect("valid")
        };
        let make_pf = |i: usize| {
            FifoPf::with_filter(
                i as AgentId,
                g.clone(),
                sensors.clone(),
                models.to_vec(),
                options,
                1,
                &particles(seed, i),
            )
            .expect("valid")
        };
        let grid = run_fifo(&links, &pairs, make_grid, |_, _, _| {});
        let pf = run_fifo(&links, &pairs, make_pf, |_, _, _| {});
        let e_grid = mean_map_error(grid.iter().filter_map(|f| f.posterior(0)), &g, at);
        let e_pf = mean_map_error(pf.iter().filter_map(|f| f.posterior(0)), &g, at);
        println!("fifo seed {seed}: grid {e_grid:.2} m, pf {e_pf:.2} m");
        grid_total += e_grid;
        pf_total += e_pf;
    }
    (grid_total / seeds as f64, pf_total / seeds as f64)
}

fn static_truth(_seed: u64) -> Vec<Vec2> {
    vec![STATIC_TARGET; STEPS as usize]
}

// Tolerance of the comparisons below: two cells on the mean MAP error over
// the seeds and the six robots, the brief's reading of section 3.4.6 ("their
// results are very similar"). Measured (seeds 0-9, 4000 particles): static
// target, LIFO grid 0.85 m vs PF 0.82 m, FIFO grid 0.85 m vs PF 0.84 m;
// moving target (seeds 0-2), grid 1.69 m vs PF 1.11 m for both (plausibly
// the grid's numerical diffusion: each binned prediction of a sub-cell
// drift spreads mass over neighbouring cells, while particles move
// exactly). `--nocapture` prints them per seed.

#[test]
fn lifo_pf_is_within_two_cells_of_lifo_on_ring6_static_hetero() {
    let (grid, pf) = lifo_errors(&[TargetModel::STATIC], static_truth, SEEDS);
    println!("lifo static, mean over {SEEDS} seeds: grid {grid:.2} m, pf {pf:.2} m");
    assert!((pf - grid).abs() <= TWO_CELLS, "grid {grid} m, pf {pf} m");
}

#[test]
fn fifo_pf_is_within_two_cells_of_fifo_on_ring6_static_hetero() {
    let (grid, pf) = fifo_errors(&[TargetModel::STATIC], static_truth, SEEDS);
    println!("fifo static, mean over {SEEDS} seeds: grid {grid:.2} m, pf {pf:.2} m");
    assert!((pf - grid).abs() <= TWO_CELLS, "grid {grid} m, pf {pf} m");
}

/// The same team and ring with the target drifting across the field by the
/// filters' own model: the particle filter's prediction in Algorithm 3 and
/// Algorithm 5.
#[test]
fn pf_dbfs_track_a_moving_target_like_the_grid() {
    const MODEL: TargetModel = TargetModel { drift: Vec2::new(0.5, 0.3), sigma: 0.3 };
    const SEEDS_MOVING: u64 = 3;
    let truth = |seed| moving_truth(seed, Vec2::new(40.0, 40.0), MODEL, 30);
    let (grid, pf) = lifo_errors(&[MODEL], truth, SEEDS_MOVING);
    println!("lifo moving, mean over {SEEDS_MOVING} seeds: grid {grid:.2} m, pf {pf:.2} m");
    assert!((pf - grid).abs() <= TWO_CELLS, "lifo: grid {grid} m, pf {pf} m");
    let (grid, pf) = fifo_errors(&[MODEL], truth, SEEDS_MOVING);
    println!("fifo moving, mean over {SEEDS_MOVING} seeds: grid {grid:.2} m, pf {pf:.2} m");
    assert!((pf - grid).abs() <= TWO_CELLS, "fifo: grid {grid} m, pf {pf} m");
}

/// Theorem 3 and the replay cache for particles: over a switching
/// sequence, FIFO-PF's estimates after every step are the same bit for bit
/// with and without trimming and with and without the cache, and a rerun
/// reproduces them.
#[test]
fn fifo_pf_is_deterministic_and_trimming_and_the_cache_change_nothing() {
    const MOVING: TargetModel = TargetModel { drift: Vec2::new(0.4, -0.3), sigma: 0.5 };
    let g =
        Grid::new(GridSpec { x_min: 0.0, x_max: 20.0, y_min: 0.0, y_max: 20.0, nx: 14, ny: 14 })
            .expect("valid grid");
    let models = [TargetModel::STATIC, MOVING];
    for seed in 0..3 {
        let mut rng = StdRng::seed_from_u64(seed);
        let (n, k_max) = (5, 24);
        let (links, _) = fjsc(n, 3, k_max, &mut rng);
        let w: World = world(n, k_max, seed, &models);
        // Fewer particles than the default: this is about bits, not accuracy.
        let count = NonZeroUsize::new(500).expect("positive");
        let params = |i: usize| ParticleParams { count, ..particles(seed, i) };
        let trace = |trimming: bool, depth: usize| {
            let mut out: Vec<Vec<Vec<f64>>> = Vec::new();
            let make = |i: usize| {
                let options = FifoOptions { trimming, window: None };
                let mut f = FifoPf::with_filter(
                    i as AgentId,
                    g.clone(),
                    w.sensors.clone(),
                    models.to_vec(),
                    options,
                    1,
                    &params(i),
                )
                .expect("valid");
                f.set_replay_depth(depth);
                f
            };
            let robots = run_fifo(&links, &w.pairs, make, |_, _, f| {
                out.push(f.posteriors().map(|p| p.as_slice().to_vec()).collect());
            });
            let sets: Vec<_> = robots.iter().map(|f| f.belief(1).cloned()).collect();
            (out, sets)
        };
        let reference = trace(true, super::DEFAULT_REPLAY_DEPTH);
        assert_eq!(reference, trace(true, super::DEFAULT_REPLAY_DEPTH), "seed {seed}: rerun");
        assert_eq!(reference, trace(false, super::DEFAULT_REPLAY_DEPTH), "seed {seed}: trimming");
        assert_eq!(reference, trace(true, 0), "seed {seed}: replay cache");
    }
}

/// LIFO-PF on a moving target twice, and with the robots' particle streams
/// swapped: the same run is the same bit for bit, another stream is not.
#[test]
fn lifo_pf_is_deterministic() {
    const MOVING: TargetModel = TargetModel { drift: Vec2::new(0.5, 0.3), sigma: 0.3 };
    let g = ring6_grid();
    let path = moving_truth(4, Vec2::new(40.0, 40.0), MOVING, 12);
    let (sensors, pairs) = ring6_pairs(4, &path);
    let links = ring(sensors.len(), path.len() as Step);
    let run = |seed: u64| {
        let robots = run_lifo(&links, &pairs, |i| {
            LifoPf::with_filter(
                i as AgentId,
                g.clone(),
                sensors.clone(),
                vec![MOVING],
                &particles(seed, i),
            )
            .expect("valid")
        });
        robots.iter().map(|f| f.belief(0).cloned()).collect::<Vec<_>>()
    };
    let a = run(4);
    assert_eq!(a, run(4));
    assert_ne!(a, run(5));
}
