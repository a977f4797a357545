//! The grid filter's core (ALGORITHMS.md section 2) on 100 x 100 and
//! 500 x 500 grids: one reading's likelihood map, row-wise and (for
//! comparison) cell by cell through the per-cell oracle; the fused update
//! of N pairs; the prediction; and, as the memory-speed floor of one pass
//! over the grid, a plain multiply-and-normalise.
//!
//! `cargo bench -p estimation --bench grid -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, Throughput};

use estimation::filter::{update, Grid, Observation, Pdf, Predictor};
use estimation::sensor::{add_log_likelihood, log_likelihood};
use protocol::model::TargetModel;
use protocol::sensor::{Reading, SensorDomain, SensorModel, SensorSpec};
use protocol::{GridSpec, Pose, Vec2};

const SIDES: [u32; 2] = [100, 500];

fn grid(side: u32) -> Grid {
    Grid::new(GridSpec { x_min: 0.0, x_max: 100.0, y_min: 0.0, y_max: 100.0, nx: side, ny: side })
        .expect("valid grid")
}

fn spec(model: SensorModel) -> SensorSpec {
    SensorSpec { model, domain: SensorDomain::default() }
}

/// The three sensors of the benches, each with a reading of a target at
/// (60, 55) from a robot at `pose`.
fn sensors() -> [(&'static str, SensorSpec, Reading); 3] {
    [
        ("range", spec(SensorModel::Range { sigma: 5.0 }), Reading::Scalar(33.0)),
        ("bearing", spec(SensorModel::Bearing { sigma: 0.3 }), Reading::Scalar(0.95)),
        (
            "range_bearing",
            spec(SensorModel::RangeBearing { cov: [4.0, 0.5, 0.5, 3.0] }),
            Reading::Planar(Vec2::new(40.0, 32.0)),
        ),
    ]
}

fn pose(j: usize) -> Pose {
    let a = j as f64 * 0.7;
    Pose { x: 50.0 + 30.0 * a.cos(), y: 50.0 + 30.0 * a.sin(), theta: a }
}

fn maps(c: &mut Criterion) {
    let mut group = c.benchmark_group("likelihood_map");
    for side in SIDES {
        let g = grid(side);
        group.throughput(Throughput::Elements(g.cells() as u64));
        for (name, s, z) in sensors() {
            let mut acc = vec![0.0; g.cells()];
            group.bench_function(BenchmarkId::new(format!("{name}_rows"), side), |b| {
                b.iter(|| add_log_likelihood(black_box(&mut acc), &g, &s, pose(0), &z))
            });
            if side == 100 {
                group.bench_function(
                    BenchmarkId::new(format!("{name}_per_cell_oracle"), side),
                    |b| {
                        b.iter(|| {
                            for (a, x) in acc.iter_mut().zip(g.centers()) {
                                *a += log_likelihood(&s, pose(0), &z, *x);
                            }
                            black_box(&acc);
                        })
                    },
                );
            }
        }
    }
    group.finish();
}

fn fused(c: &mut Criterion) {
    let mut group = c.benchmark_group("fused_update");
    group.sample_size(20);
    let all = sensors();
    for (side, counts) in [(100, &[1usize, 4, 16, 64][..]), (500, &[16][..])] {
        let g = grid(side);
        for &n in counts {
            let obs: Vec<Observation<'_>> = (0..n)
                .map(|j| {
                    let (_, s, z) = &all[j % 2]; // range and bearing alternate
                    Observation { spec: s, pose: pose(j), reading: *z }
                })
                .collect();
            group.throughput(Throughput::Elements((g.cells() * n) as u64));
            group.bench_function(BenchmarkId::new(format!("{side}x{side}"), n), |b| {
                b.iter(|| {
                    let mut pdf = Pdf::uniform(&g);
                    update(&mut pdf, &g, black_box(&obs)).expect("consistent");
                    pdf
                })
            });
        }
    }
    group.finish();
}

fn prediction_and_floor(c: &mut Criterion) {
    let mut group = c.benchmark_group("pass");
    let model = TargetModel { drift: Vec2::new(0.3, 0.2), sigma: 0.5 };
    for side in SIDES {
        let g = grid(side);
        group.throughput(Throughput::Elements(g.cells() as u64));
        let predictor = Predictor::new(&g, &model).expect("valid");
        // A spread PDF, so that every cell carries mass.
        let mut pdf = Pdf::uniform(&g);
        let obs = [Observation { spec: &sensors()[0].1, pose: pose(0), reading: sensors()[0].2 }];
        update(&mut pdf, &g, &obs).expect("consistent");
        // Each iteration from the same PDF: repeated steps would drift the
        // mass out of the field and into subnormal numbers.
        group.bench_function(BenchmarkId::new("predict", side), |b| {
            b.iter_batched_ref(
                || pdf.clone(),
                |p| predictor.predict(black_box(p)).expect("inside"),
                BatchSize::LargeInput,
            )
        });
        let like: Vec<f64> = (0..g.cells()).map(|i| 0.5 + (i % 7) as f64 * 0.01).collect();
        let mut out = vec![0.0; g.cells()];
        group.bench_function(BenchmarkId::new("multiply_normalise_floor", side), |b| {
            b.iter(|| {
                let mut total = 0.0;
                for ((o, m), l) in out.iter_mut().zip(pdf.as_slice()).zip(&like) {
                    *o = m * l;
                    total += *o;
                }
                let inv = 1.0 / total;
                out.iter_mut().for_each(|m| *m *= inv);
                black_box(&out);
            })
        });
    }
    group.finish();
}

criterion_group!(benches, maps, fused, prediction_and_floor);
criterion_main!(benches);
