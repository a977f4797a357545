//! Planner B (section 4.3): the objective (J_pnd closed form + barrier +
//! terminal) for one input sequence, and a full cold solve, at horizons
//! 2 to 6 with mixtures of 1 to 4 components. Also prints median and p99
//! of 100 timed solves per case.
//!
//! `cargo bench -p agent --bench planner_b -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, BenchmarkId, Criterion};
use nalgebra::{Matrix2, Vector2};

use agent::planner::barrier::{Obstacle, Shape};
use agent::planner::gmm::{Component, Gmm};
use agent::planner::pnd::BinarySensor;
use agent::planner::search::{Objective, SearchParams, SearchPlanner};
use agent::planner::sqp::Problem;
use agent::planner::{Field, Limits, Model, Robot, RobotState};

fn robot() -> Robot {
    Robot {
        model: Model::SimpleUnicycle,
        limits: Limits::default(),
        dt: 1.0,
        field: Field { x_min: 0.0, x_max: 40.0, y_min: 0.0, y_max: 40.0 },
    }
}

fn sensor() -> BinarySensor {
    BinarySensor { peak: 0.9, cov: Matrix2::identity() * 4.0 }
}

fn mixture(n: usize) -> Gmm {
    let centres = [(22.0, 20.0), (15.0, 25.0), (25.0, 12.0), (12.0, 12.0)];
    Gmm {
        components: centres[..n]
            .iter()
            .map(|&(x, y)| Component { weight: 1.0 / n as f64, mean: Vector2::new(x, y), cov: Matrix2::new(4.0, 1.0, 1.0, 3.0) })
            .collect(),
    }
}

fn obstacles() -> Vec<Obstacle> {
    vec![
        Obstacle { shape: Shape::Circle { radius: 2.0 }, position: Vector2::new(20.0, 14.0), velocity: Vector2::zeros() },
        Obstacle { shape: Shape::Rectangle { width: 3.0, height: 1.0 }, position: Vector2::new(14.0, 20.0), velocity: Vector2::new(0.3, 0.0) },
    ]
}

const START: RobotState = RobotState { x: 16.0, y: 16.0, theta: 0.7, v: 0.0 };

fn percentiles(h: usize, n: usize) {
    let (g, obs) = (mixture(n), obstacles());
    let mut t: Vec<f64> = (0..100)
        .map(|_| {
            let mut p = SearchPlanner::new(robot(), sensor(), SearchParams { horizon: h, ..SearchParams::default() });
            let t0 = Instant::now();
            black_box(p.plan(&START, &g, g.components[0].mean, &obs));
            t0.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    println!("planner_b horizon {h} components {n}: median {:.3} ms, p99 {:.3} ms (100 cold solves)", t[50], t[98]);
}

fn bench(c: &mut Criterion) {
    let mut cost = c.benchmark_group("planner_b_objective");
    for h in 2..=6usize {
        for n in [1usize, 4] {
            let (g, obs, r, s) = (mixture(n), obstacles(), robot(), sensor());
            let params = SearchParams { horizon: h, ..SearchParams::default() };
            let obj = Objective { robot: &r, start: START, sensor: &s, gmm: &g, map: g.components[0].mean, obstacles: &obs, params: &params, terminal: true };
            let u: Vec<f64> = [1.5, 0.1].iter().copied().cycle().take(2 * h).collect();
            cost.bench_function(BenchmarkId::new(format!("h{h}"), format!("n{n}")), |b| b.iter(|| black_box(obj.objective(black_box(&u)))));
        }
    }
    cost.finish();
    let mut solve = c.benchmark_group("planner_b_solve");
    for h in 2..=6usize {
        for n in 1..=4usize {
            percentiles(h, n);
            let (g, obs) = (mixture(n), obstacles());
            solve.bench_function(BenchmarkId::new(format!("h{h}"), format!("n{n}")), |b| {
                b.iter(|| {
                    let mut p = SearchPlanner::new(robot(), sensor(), SearchParams { horizon: h, ..SearchParams::default() });
                    black_box(p.plan(&START, &g, g.components[0].mean, &obs))
                })
            });
        }
    }
    solve.finish();
}

criterion_group!(benches, bench);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
}
