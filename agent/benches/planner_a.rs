//! Planner A (section 4.2): one full planning step (two sequential SQP
//! solves) at horizon 5, 10 and 20, from a cold start with the target
//! 6 m ahead and to the side. Also prints median and p99 of 200 timed
//! solves per horizon, since criterion reports no percentiles.
//!
//! `cargo bench -p agent --bench planner_a -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, BenchmarkId, Criterion};
use nalgebra::{Matrix2, Vector2};

use agent::planner::kalman::{Kf, KfModel};
use agent::planner::tracking::{TrackingParams, TrackingPlanner};
use agent::planner::{Field, Limits, Model, Robot, RobotState};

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

fn percentiles(h: usize) {
    let (s, kf, m) = case();
    let mut t: Vec<f64> = (0..200)
        .map(|_| {
            let mut p = TrackingPlanner::new(robot(), TrackingParams { horizon: h, ..TrackingParams::default() });
            let t0 = Instant::now();
            black_box(p.plan(&s, &kf, &m));
            t0.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    println!("planner_a horizon {h}: median {:.3} ms, p99 {:.3} ms (200 cold solves)", t[100], t[197]);
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("planner_a_solve");
    for h in [5usize, 10, 20] {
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
