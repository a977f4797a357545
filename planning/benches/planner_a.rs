//! Planner A (section 4.2): one full planning step (two sequential SQP
//! solves) at horizon 5, 10 and 20, from a cold start with the target
//! 6 m ahead and to the side. Also prints median and p99 of 200 timed
//! solves per horizon, since criterion reports no percentiles.
//!
//! `cargo bench -p agent --bench planner_a -- --warm-up-time 1 --measurement-time 3`
//! `PLANNER_SOLVES=n` changes the number of timed solves (e.g. a few under
//! `valgrind --tool=callgrind ... -- --bench none`, which skips criterion).

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, BenchmarkId, Criterion};
use nalgebra::{Matrix2, Vector2};

use planning::kalman::{Kf, KfModel};
use planning::tracking::{TrackingParams, TrackingPlanner};
use planning::{Field, Limits, Model, Robot, RobotState};

fn robot() -> Robot {
    Robot {
        model: Model::Unicycle,
        limits: Limits::default(),
        dt: 0.5,
        field: Field { x_min: 0.0, x_max: 50.0, y_min: 0.0, y_max: 50.0 },
    }
}

fn case() -> (RobotState, Kf, KfModel) {
    let model = KfModel {
        a: Matrix2::identity(),
        bu: Vector2::new(0.1, 0.05),
        q: Matrix2::identity() * 0.01,
        c: Matrix2::identity(),
        r: Matrix2::identity(),
    };
    let kf = Kf { mean: Vector2::new(25.0, 24.0), cov: Matrix2::identity() * 2.0 };
    (RobotState { x: 20.0, y: 20.0, theta: 0.2, v: 1.0 }, kf, model)
}

/// Number of timed solves per case (`PLANNER_SOLVES`, default 200).
fn solves() -> usize {
    std::env::var("PLANNER_SOLVES").ok().and_then(|v| v.parse().ok()).filter(|&n| n > 0).unwrap_or(200)
}

fn percentiles(h: usize) {
    let (s, kf, m) = case();
    let n = solves();
    let mut iterations = 0;
    let mut t: Vec<f64> = (0..n)
        .map(|_| {
            let mut p = TrackingPlanner::new(robot(), TrackingParams { horizon: h, ..TrackingParams::default() });
            let t0 = Instant::now();
            let plan = black_box(p.plan(&s, &kf, &m));
            let ms = t0.elapsed().as_secs_f64() * 1e3;
            // A fallback would time something other than a solve.
            assert!(plan.outcome.is_solved(), "horizon {h}: {:?}", plan.outcome);
            iterations = plan.iterations;
            ms
        })
        .collect();
    t.sort_by(f64::total_cmp);
    let (median, p99) = (t[n / 2], t[(n * 99 / 100).min(n - 1)]);
    println!("planner_a horizon {h}: median {median:.3} ms, p99 {p99:.3} ms ({n} cold solves, {iterations} SQP iterations)");
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("planner_a_solve");
    // `PLANNER_HORIZONS=10,20` limits the horizons (for instruction counts).
    let horizons: Vec<usize> = match std::env::var("PLANNER_HORIZONS") {
        Ok(v) => v.split(',').filter_map(|h| h.trim().parse().ok()).collect(),
        Err(_) => vec![5, 10, 20],
    };
    for h in horizons {
        percentiles(h);
        let (s, kf, m) = case();
        g.bench_with_input(BenchmarkId::from_parameter(h), &h, |b, &h| {
            b.iter(|| {
                let mut p = TrackingPlanner::new(robot(), TrackingParams { horizon: h, ..TrackingParams::default() });
                black_box(p.plan(&s, &kf, &m))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
}
