//! Planner B (section 4.3): the objective (J_pnd closed form + barrier +
//! terminal) for one input sequence, and a full cold solve, at horizons
//! 2 to 6 with mixtures of 1 to 4 components. Also prints median and p99
//! of 100 timed solves per case.
//!
//! `cargo bench -p agent --bench planner_b -- --warm-up-time 1 --measurement-time 3`
//! `PLANNER_SOLVES=n` changes the number of timed solves.

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, BenchmarkId, Criterion};
use nalgebra::{Matrix2, Vector2};

use planning::barrier::{self, Obstacle, Shape};
use planning::gmm::{Component, Gmm};
use planning::pnd::BinarySensor;
use planning::search::{Objective, SearchParams, SearchPlanner};
use planning::problem::Problem;
use planning::{Field, Limits, Model, Robot, RobotState};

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
    // Within reach of the horizon: far mass leaves J_pnd flat between the
    // thresholds and the solve stops at its start.
    let centres = [(22.0, 20.0), (18.0, 23.0), (23.0, 15.0), (13.0, 19.0)];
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

/// Number of timed solves per case (`PLANNER_SOLVES`, default 100).
fn solves() -> usize {
    std::env::var("PLANNER_SOLVES").ok().and_then(|v| v.parse().ok()).filter(|&n| n > 0).unwrap_or(100)
}

fn percentiles(h: usize, n: usize) {
    let (g, obs) = (mixture(n), obstacles());
    let count = solves();
    let mut iterations = 0;
    let mut t: Vec<f64> = (0..count)
        .map(|_| {
            let mut p = SearchPlanner::new(robot(), sensor(), SearchParams { horizon: h, ..SearchParams::default() });
            let t0 = Instant::now();
            let plan = black_box(p.plan(&START, &g, g.components[0].mean, &obs));
            let ms = t0.elapsed().as_secs_f64() * 1e3;
            // A fallback or a start that is already optimal would time no real solve.
            assert!(plan.outcome.is_solved() && plan.iterations >= 2, "h {h} n {n}: {:?} after {} iterations", plan.outcome, plan.iterations);
            iterations = plan.iterations;
            ms
        })
        .collect();
    t.sort_by(f64::total_cmp);
    let (median, p99) = (t[count / 2], t[(count * 99 / 100).min(count - 1)]);
    println!("planner_b horizon {h} components {n}: median {median:.3} ms, p99 {p99:.3} ms ({count} cold solves, {iterations} SQP iterations)");
}

/// A path in reach of the barriers but clear of them: away from the
/// circle, straight on at 1.5 m/s with a slight turn.
fn clear_inputs(h: usize) -> Vec<f64> {
    [1.5, -0.1].iter().copied().cycle().take(2 * h).collect()
}

fn bench(c: &mut Criterion) {
    let mut cost = c.benchmark_group("planner_b_objective");
    for h in 2..=6usize {
        for n in [1usize, 4] {
            let (g, obs, r, s) = (mixture(n), obstacles(), robot(), sensor());
            let params = SearchParams { horizon: h, ..SearchParams::default() };
            let obj = Objective { robot: &r, start: START, sensor: &s, gmm: &g, map: g.components[0].mean, obstacles: &obs, params: &params, terminal: true };
            let u = clear_inputs(h);
            let pos = obj.positions(&u);
            let col = barrier::barrier(&obs, &pos, r.dt, params.safe_distance, params.barrier_range);
            // Otherwise the bench times the early return of an infinite barrier.
            assert!(col.is_finite() && col > 0.0, "h {h}: barrier {col}");
            assert!(obj.objective(&u).is_finite());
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
