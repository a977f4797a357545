//! What one particle-filter step costs (dissertation Algorithm 1 as
//! `filter/particle` runs it): predict by a moving target's model, update
//! with six readings (the ring6-static-hetero team: three bearings, three
//! ranges), and the systematic resampling with roughening that those
//! readings trigger from the uniform prior, at 10^3, 10^4 and 10^5
//! particles; against it, the grid filter's predict and update on the same
//! 100 x 100 grid.
//!
//! `cargo bench -p agent --bench particle -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;
use std::num::NonZeroUsize;

use criterion::{criterion_group, BatchSize, BenchmarkId, Criterion};

use estimation::filter::{
    update, BayesFilter, Grid, Observation, ParticleFilter, ParticleParams, Pdf, Predictor,
};
use protocol::model::TargetModel;
use protocol::sensor::{Reading, SensorDomain, SensorModel, SensorSpec};
use protocol::{GridSpec, Pose, Vec2};

const COUNTS: [usize; 3] = [1_000, 10_000, 100_000];
const MODEL: TargetModel = TargetModel { drift: Vec2::new(0.5, 0.3), sigma: 0.3 };
const TARGET: Vec2 = Vec2::new(62.0, 38.0);

fn grid() -> Grid {
    Grid::new(GridSpec { x_min: 0.0, x_max: 100.0, y_min: 0.0, y_max: 100.0, nx: 100, ny: 100 })
        .expect("valid grid")
}

/// The ring6-static-hetero robots, each with a noise-free reading of the
/// target (the cost does not depend on the noise).
fn team() -> Vec<(SensorSpec, Pose, Reading)> {
    let at = [(12.0, 15.0), (50.0, 8.0), (90.0, 20.0), (88.0, 80.0), (45.0, 92.0), (8.0, 70.0)];
    at.iter()
        .enumerate()
        .map(|(j, &(x, y))| {
            let pose = Pose { x, y, theta: 0.0 };
            let (model, z) = if j % 2 == 0 {
                (SensorModel::Bearing { sigma: 0.5 }, (TARGET.y - y).atan2(TARGET.x - x))
            } else {
                (SensorModel::Range { sigma: 5.0 }, TARGET.dist(pose.position()))
            };
            (SensorSpec { model, domain: SensorDomain::default() }, pose, Reading::Scalar(z))
        })
        .collect()
}

fn step(c: &mut Criterion) {
    let g = grid();
    let team = team();
    let obs: Vec<Observation<'_>> = team
        .iter()
        .map(|(spec, pose, reading)| Observation { spec, pose: *pose, reading: *reading })
        .collect();
    let mut group = c.benchmark_group("particle_step_100x100_6_readings");
    group.sample_size(10);
    for n in COUNTS {
        let params = ParticleParams::new(NonZeroUsize::new(n).expect("positive"), 1, 0, 0xBE7C);
        let f = ParticleFilter::new(&g, &MODEL, 0, &params).expect("valid model");
        let prior = f.prior(&g, &Pdf::uniform(&g));
        // The benchmarked step must resample, or it would not measure it.
        let mut probe = prior.clone();
        f.predict(&mut probe, &g, 1).expect("inside");
        f.update(&mut probe, &g, 1, &obs).expect("consistent");
        assert!(probe.weights().iter().all(|&w| w == 1.0 / n as f64), "{n}: not resampled");
        group.bench_with_input(BenchmarkId::new("predict_update_resample", n), &n, |b, _| {
            b.iter_batched(
                || prior.clone(),
                |mut set| {
                    f.predict(&mut set, &g, 1).expect("inside");
                    f.update(&mut set, &g, 1, &obs).expect("consistent");
                    black_box(set)
                },
                BatchSize::LargeInput,
            )
        });
    }
    let predictor = Predictor::new(&g, &MODEL).expect("valid model");
    let uniform = Pdf::uniform(&g);
    group.bench_function("grid_predict_update_10000_cells", |b| {
        b.iter_batched(
            || uniform.clone(),
            |mut pdf| {
                predictor.predict(&mut pdf).expect("inside");
                update(&mut pdf, &g, &obs).expect("consistent");
                black_box(pdf)
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

criterion_group!(benches, step);

fn main() {
    benches();
    criterion::Criterion::default().configure_from_args().final_summary();
}
