//! Unit tests of the particle filter: the invariants of a set (weights and
//! histogram normalised, everything inside the field), resampling when and
//! only when the effective sample size is low, no collapse on a static
//! target, prediction by the target model, divergence, and determinism.

use protocol::model::TargetModel;
use protocol::sensor::{Reading, SensorDomain, SensorModel, SensorSpec};
use protocol::{GridSpec, Pose, Vec2};
use rand::rngs::StdRng;
use rand::SeedableRng;

use super::resample::{reflect_into, systematic, Kernel};
use super::*;
use crate::sensor::{agent_rng, observe};

/// The field and grid of `configs/ring6-static-hetero.toml`.
fn grid() -> Grid {
    Grid::new(GridSpec { x_min: 0.0, x_max: 100.0, y_min: 0.0, y_max: 100.0, nx: 100, ny: 100 })
        .expect("valid grid")
}

fn params(count: usize, key: u64) -> ParticleParams {
    ParticleParams { count: NonZeroUsize::new(count).expect("positive"), key }
}

fn filter(model: TargetModel, count: usize) -> ParticleFilter {
    ParticleFilter::new(&grid(), &model, 0, &params(count, 17)).expect("valid model")
}

fn spec(model: SensorModel) -> SensorSpec {
    SensorSpec { model, domain: SensorDomain::default() }
}

/// The robots of ring6-static-hetero: bearing (0.5 rad) and range (5 m)
/// sensors alternating.
fn team() -> Vec<(SensorSpec, Pose)> {
    let at = [(12.0, 15.0), (50.0, 8.0), (90.0, 20.0), (88.0, 80.0), (45.0, 92.0), (8.0, 70.0)];
    at.iter()
        .enumerate()
        .map(|(j, &(x, y))| {
            let model = if j % 2 == 0 {
                SensorModel::Bearing { sigma: 0.5 }
            } else {
                SensorModel::Range { sigma: 5.0 }
            };
            (spec(model), Pose { x, y, theta: 0.0 })
        })
        .collect()
}

const TARGET: Vec2 = Vec2::new(62.0, 38.0);

/// Every robot's reading of the target at each of `steps` steps.
fn readings(team: &[(SensorSpec, Pose)], steps: usize, seed: u64) -> Vec<Vec<Reading>> {
    let mut rngs: Vec<StdRng> = (0..team.len()).map(|j| agent_rng(seed, j as u16)).collect();
    (0..steps)
        .map(|_| team.iter().zip(&mut rngs).map(|((s, p), r)| observe(s, *p, TARGET, r)).collect())
        .collect()
}

fn observations<'a>(team: &'a [(SensorSpec, Pose)], z: &[Reading]) -> Vec<Observation<'a>> {
    team.iter()
        .zip(z)
        .map(|((spec, pose), &reading)| Observation { spec, pose: *pose, reading })
        .collect()
}

fn assert_invariants(set: &ParticleSet, g: &Grid) {
    let total: f64 = set.weights().iter().sum();
    // Rounding of a sum of 4000 terms of ~1/4000: ~1e-13.
    assert!((total - 1.0).abs() < 1e-12, "weights sum to {total}");
    assert!(set.weights().iter().all(|w| *w >= 0.0 && w.is_finite()));
    let mass: f64 = set.histogram().as_slice().iter().sum();
    assert!((mass - 1.0).abs() < 1e-12, "histogram sums to {mass}");
    for (p, w) in set.positions().iter().zip(set.weights()) {
        assert!(*w == 0.0 || g.cell_of(*p).is_some(), "live particle {p:?} outside the field");
    }
}

#[test]
fn the_uniform_prior_covers_the_field_evenly() {
    let g = grid();
    let f = filter(TargetModel::STATIC, 4000);
    let set = f.prior(&g, &Pdf::uniform(&g));
    assert_eq!(set.len(), 4000);
    assert_invariants(&set, &g);
    let mu = set.mean();
    let c = set.covariance();
    // Uniform on [0, 100]: mean 50, variance 100^2 / 12 = 833. Stratified
    // sampling over the cells is far tighter than the 1/sqrt(N) of
    // independent draws (0.5 m on the mean, 2 % on the variance), so 0.5 m
    // and 2 % are loose bounds.
    assert!((mu.x - 50.0).abs() < 0.5 && (mu.y - 50.0).abs() < 0.5, "{mu:?}");
    assert!((c[0] / 833.33 - 1.0).abs() < 0.02 && (c[3] / 833.33 - 1.0).abs() < 0.02, "{c:?}");
    assert!(c[1].abs() < 0.02 * 833.33);
    // No lattice: every column and every row holds particles, about 40
    // each (a common offset left 60 of the 100 columns empty).
    let (mut columns, mut rows) = ([0usize; 100], [0usize; 100]);
    for p in set.positions() {
        let cell = g.cell_of(*p).expect("inside");
        columns[cell % 100] += 1;
        rows[cell / 100] += 1;
    }
    for counts in [columns, rows] {
        let (lo, hi) = (counts.iter().min(), counts.iter().max());
        assert!(lo >= Some(&20) && hi <= Some(&60), "per line {lo:?}..{hi:?}");
    }
    // One particle per stratum of 2.5 cells: neighbouring strata share a
    // cell now and then, so most but not all particles have a cell of
    // their own.
    assert!(set.occupied_cells() > 3000, "{}", set.occupied_cells());
}

#[test]
fn a_peaked_prior_puts_particles_only_where_it_has_mass() {
    let g = grid();
    let f = filter(TargetModel::STATIC, 1000);
    let mut w = vec![0.0; g.cells()];
    w[505] = 3.0;
    w[9999] = 1.0;
    let set = f.prior(&g, &Pdf::from_weights(&g, w).expect("valid"));
    assert_invariants(&set, &g);
    let h = set.histogram();
    // Systematic sampling: each cell gets floor or ceil of N times its mass.
    assert_eq!((h.mass(505), h.mass(9999)), (0.75, 0.25));
    assert_eq!(set.occupied_cells(), 2);
}

#[test]
fn systematic_resampling_copies_by_weight_and_never_picks_zero_weight() {
    let items: Vec<usize> = (0..5).collect();
    let weights = [0.0, 0.5, 0.0, 0.3, 0.2];
    let mut rng = StdRng::seed_from_u64(3);
    for n in [1, 7, 10, 1000] {
        let out = systematic(&items, &weights, n, &mut rng);
        assert_eq!(out.len(), n);
        for (i, &w) in weights.iter().enumerate() {
            let copies = out.iter().filter(|&&o| o == i).count() as f64;
            let want = w * n as f64;
            // Systematic resampling's defining property.
            assert!(copies >= want.floor() && copies <= want.ceil(), "{i}: {copies} vs {want}");
        }
    }
    assert!(systematic(&items, &[0.0; 5], 3, &mut rng).is_empty());
}

#[test]
fn resamples_when_and_only_when_the_effective_sample_size_is_low() {
    let g = grid();
    let f = filter(TargetModel::STATIC, 4000);
    let team = team();
    let prior = f.prior(&g, &Pdf::uniform(&g));
    // A vague reading (range, sigma 40 m) barely moves the weights.
    let vague = spec(SensorModel::Range { sigma: 40.0 });
    let mut set = prior.clone();
    let z = Reading::Scalar(TARGET.dist(team[1].1.position()));
    let obs = [Observation { spec: &vague, pose: team[1].1, reading: z }];
    f.update(&mut set, &g, 1, &obs).expect("consistent");
    assert!(set.ess() >= RESAMPLE_BELOW * 4000.0, "ess {}", set.ess());
    assert!(set.weights().iter().any(|&w| w != set.weights()[0]), "not resampled");
    assert_eq!(set.positions(), prior.positions(), "an update alone moves nothing");
    assert_invariants(&set, &g);
    // Six sharp readings rule out most of the field: the set is resampled,
    // its weights equal again and its particles where the readings agree.
    let mut set = prior.clone();
    let z = &readings(&team, 1, 5)[0];
    f.update(&mut set, &g, 1, &observations(&team, z)).expect("consistent");
    assert!(set.weights().iter().all(|&w| w == 1.0 / 4000.0), "resampled");
    assert!((set.ess() - 4000.0).abs() < 1e-6);
    assert_invariants(&set, &g);
    assert!(set.mean().dist(TARGET) < 15.0, "{:?}", set.mean());
}

#[test]
fn no_collapse_on_a_static_target_after_fifty_steps() {
    let g = grid();
    let f = filter(TargetModel::STATIC, DEFAULT_PARTICLES.get());
    let team = team();
    for seed in 0..5 {
        let mut set = f.prior(&g, &Pdf::uniform(&g));
        let mut reference = Pdf::uniform(&g);
        for (k, z) in readings(&team, 50, seed).iter().enumerate() {
            let obs = observations(&team, z);
            f.update(&mut set, &g, k as u32 + 1, &obs).expect("consistent");
            crate::filter::update(&mut reference, &g, &obs).expect("consistent");
            assert_invariants(&set, &g);
        }
        let c = set.covariance();
        let spread = (c[0] + c[3]).sqrt();
        // The grid filter on the same readings: its spread includes the
        // bins' own variance, 1/12 m^2 per axis (Sheppard), taken out here.
        let r = reference.covariance(&g);
        let grid_spread = (r[0] + r[3] - 2.0 / 12.0).sqrt();
        let map_error = set.histogram().map(&g).dist(TARGET);
        // A collapsed set would have spread ~0, one occupied cell and a
        // handful of distinct points. Measured over these seeds: spread
        // 0.88-0.91 m against the grid's 0.71-0.75 m (the roughening's ~6 %
        // per resampling shows as ~1.2x), 25-42 cells, 4000 distinct
        // positions, MAP error equal to the grid's (0.7-1.6 m).
        assert!(spread > 0.6 * grid_spread, "seed {seed}: spread {spread} vs {grid_spread} m");
        assert!(spread < 1.6 * grid_spread, "seed {seed}: spread {spread} vs {grid_spread} m");
        assert!(set.occupied_cells() > 10, "seed {seed}: {} cells", set.occupied_cells());
        assert!(set.distinct_positions() > 2000, "seed {seed}: {}", set.distinct_positions());
        assert!(map_error < 3.0, "seed {seed}: MAP error {map_error} m");
    }
}

#[test]
fn the_roughening_kernel_follows_the_set_and_has_a_floor() {
    let g = grid();
    let f = filter(TargetModel::STATIC, 4000);
    let set = f.prior(&g, &Pdf::uniform(&g));
    let k = Kernel::new(&set, &g).covariance();
    let c = set.covariance();
    let h2 = bandwidth(4000).powi(2);
    let floor = (ROUGHEN_FLOOR_CELLS * g.dx()).powi(2);
    assert!((k[0] - (h2 * c[0] + floor)).abs() < 1e-9 * k[0]);
    assert!((k[1] - h2 * c[1]).abs() < 1e-9 * k[0]);
    assert!((k[3] - (h2 * c[3] + floor)).abs() < 1e-9 * k[3]);
    assert!((bandwidth(4000) - 4000f64.powf(-1.0 / 6.0)).abs() < 1e-15);
    // All particles on one point: the kernel falls back to the floor.
    let point = ParticleSet::equal(&g, vec![g.center(4242); 100]);
    let k = Kernel::new(&point, &g).covariance();
    assert!((k[0] - floor).abs() < 1e-15 && k[1].abs() < 1e-15 && (k[3] - floor).abs() < 1e-15);
}

#[test]
fn jitter_is_reflected_into_the_field() {
    let g = grid();
    assert_eq!(reflect_into(&g, Vec2::new(-0.3, 100.2)), Vec2::new(0.3, 99.8));
    assert_eq!(reflect_into(&g, Vec2::new(250.0, -500.0)), Vec2::new(0.0, 100.0));
    assert_eq!(reflect_into(&g, Vec2::new(0.0, 100.0)), Vec2::new(0.0, 100.0));
    // Particles in the corner cell, then a reading sharp enough to resample
    // them: the jitter pushes about half of them over the edges, and all
    // must come back inside.
    let f = filter(TargetModel::STATIC, 2000);
    let mut w = vec![0.0; g.cells()];
    w[0] = 1.0;
    let mut set = f.prior(&g, &Pdf::from_weights(&g, w).expect("valid"));
    let s = spec(SensorModel::RangeBearing { cov: [0.01, 0.0, 0.0, 0.01] });
    let pose = Pose { x: 5.0, y: 5.0, theta: 0.0 };
    let obs = [Observation { spec: &s, pose, reading: Reading::Planar(Vec2::new(-4.9, -4.9)) }];
    for k in 1..=5 {
        f.update(&mut set, &g, k, &obs).expect("consistent");
        assert_invariants(&set, &g);
        assert!(set.positions().iter().all(|p| g.cell_of(*p).is_some()));
    }
}

#[test]
fn prediction_moves_by_the_model_and_drops_what_leaves() {
    let g = grid();
    let model = TargetModel { drift: Vec2::new(2.0, -1.0), sigma: 1.5 };
    let f = filter(model, 4000);
    let mut w = vec![0.0; g.cells()];
    w[50 * 100 + 50] = 1.0;
    let mut set = f.prior(&g, &Pdf::from_weights(&g, w).expect("valid"));
    let (mu0, c0) = (set.mean(), set.covariance());
    f.predict(&mut set, &g, 1).expect("stays inside");
    assert_invariants(&set, &g);
    let (mu, c) = (set.mean(), set.covariance());
    // 4000 draws of N(0, 1.5^2): standard error of the mean 0.024 m, of the
    // variance 2.25 * sqrt(2 / 4000) = 0.05; bounds at ~5 standard errors.
    assert!((mu.x - mu0.x - 2.0).abs() < 0.12 && (mu.y - mu0.y + 1.0).abs() < 0.12, "{mu:?}");
    assert!((c[0] - c0[0] - 2.25).abs() < 0.25 && (c[3] - c0[3] - 2.25).abs() < 0.25, "{c:?}");
    // A whole-field jump leaves nothing: a divergence, the set unchanged.
    let off = filter(TargetModel { drift: Vec2::new(500.0, 0.0), sigma: 0.0 }, 100);
    let mut set = off.prior(&g, &Pdf::uniform(&g));
    let before = set.clone();
    assert_eq!(off.predict(&mut set, &g, 1), Err(Divergence::MassLeftField));
    assert_eq!(set, before);
    // 30 % of the field's width: the particles that leave get weight 0 and
    // the rest are renormalised; the ESS is still 70 %, so no resampling.
    let shift = |dx: f64| {
        let f = filter(TargetModel { drift: Vec2::new(dx, 0.0), sigma: 0.0 }, 1000);
        let mut set = f.prior(&g, &Pdf::uniform(&g));
        f.predict(&mut set, &g, 1).expect("some stay");
        assert_invariants(&set, &g);
        set
    };
    let set = shift(30.0);
    let live: Vec<f64> = set
        .positions()
        .iter()
        .zip(set.weights())
        .filter(|(_, &w)| w > 0.0)
        .map(|(p, _)| p.x)
        .collect();
    assert_eq!(live.len(), 700);
    assert!(live.iter().all(|&x| x >= 30.0));
    // 60 %: the ESS falls to 40 %, so the survivors are resampled and
    // roughened. The kernel (h = 1000^(-1/6) = 0.32 of the survivors' 11.5 m
    // standard deviation) leaks ~3.6 % of them back over x = 60.
    let set = shift(60.0);
    assert!(set.weights().iter().all(|&w| w == 1e-3), "resampled");
    assert!((set.mean().x - 80.0).abs() < 1.0, "{:?}", set.mean());
    let leaked = set.positions().iter().filter(|p| p.x < 60.0).count();
    assert!(leaked < 100, "{leaked} of 1000 below x = 60");
    // A static model is the identity, bit for bit.
    let still = filter(TargetModel::STATIC, 500);
    let mut set = still.prior(&g, &Pdf::uniform(&g));
    let before = set.clone();
    still.predict(&mut set, &g, 7).expect("identity");
    assert_eq!(set, before);
}

#[test]
fn contradictory_readings_are_a_divergence_and_keep_the_set() {
    let g = grid();
    let f = filter(TargetModel::STATIC, 500);
    let s = SensorSpec {
        model: SensorModel::Range { sigma: 0.1 },
        domain: SensorDomain { max_range: Some(1.0), fov: None, p_detect: 1.0 },
    };
    let pose = Pose { x: 50.0, y: 50.0, theta: 0.0 };
    let mut set = f.prior(&g, &Pdf::uniform(&g));
    let before = set.clone();
    let obs = [
        Observation { spec: &s, pose, reading: Reading::Miss },
        Observation { spec: &s, pose, reading: Reading::Scalar(0.5) },
    ];
    assert_eq!(f.update(&mut set, &g, 1, &obs), Err(Divergence::NoConsistentCell));
    assert_eq!(set, before);
    assert_eq!(f.update(&mut set, &g, 1, &[]), Ok(()), "nothing to fuse");
    assert_eq!(set, before);
    let other =
        Grid::new(GridSpec { x_min: 0.0, x_max: 1.0, y_min: 0.0, y_max: 1.0, nx: 2, ny: 2 })
            .expect("valid grid");
    assert_eq!(
        f.update(&mut set, &other, 1, &obs),
        Err(Divergence::GridMismatch { pdf: 10_000, grid: 4 })
    );
}

#[test]
fn same_inputs_same_set_bit_for_bit_and_order_does_not_matter() {
    let g = grid();
    let model = TargetModel { drift: Vec2::new(0.3, 0.1), sigma: 0.5 };
    let team = team();
    let z = readings(&team, 10, 9);
    let run = |key: u64, reverse: bool| {
        let f = ParticleFilter::new(&g, &model, 0, &params(2000, key)).expect("valid");
        let mut set = f.prior(&g, &Pdf::uniform(&g));
        for (k, zk) in z.iter().enumerate() {
            let mut obs = observations(&team, zk);
            if reverse {
                obs.reverse();
            }
            let time = k as u32 + 1;
            f.predict(&mut set, &g, time).expect("inside");
            f.update(&mut set, &g, time, &obs).expect("consistent");
        }
        set
    };
    let a = run(1, false);
    assert_eq!(a, run(1, false));
    assert_eq!(a, run(1, true), "reading order");
    assert_ne!(a.positions(), run(2, false).positions(), "another key, other noise");
    // The key of an estimator: a pure function of seed, agent and stream.
    let p = ParticleParams::new(DEFAULT_PARTICLES, 4, 2, 99);
    assert_eq!(p, ParticleParams::new(DEFAULT_PARTICLES, 4, 2, 99));
    assert_ne!(p.key, ParticleParams::new(DEFAULT_PARTICLES, 4, 3, 99).key);
    assert_ne!(p.key, ParticleParams::new(DEFAULT_PARTICLES, 5, 2, 99).key);
}
