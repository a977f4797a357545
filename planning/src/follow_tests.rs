use nalgebra::Vector2;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use super::*;
use crate::barrier::{clearance, Shape};
use crate::kinematics::{Field, Limits, Model};
use crate::problem::{fd_gradient, fd_jacobian};

fn robot() -> Robot {
    // Section 5.4.1: acceleration in [-3, 1] m/s^2, turn rate within 90 deg/s.
    let limits = Limits { v_min: 0.0, v_max: 3.0, a_min: -3.0, a_max: 1.0, omega_max: std::f64::consts::FRAC_PI_2 };
    Robot { model: Model::Unicycle, limits, dt: 0.5, field: Field { x_min: 0.0, x_max: 100.0, y_min: 0.0, y_max: 100.0 } }
}

/// A person walking at constant speed and turn rate, seen perfectly: the
/// references of the next `h` steps.
#[derive(Clone, Copy)]
struct Walker {
    p: Vector2<f64>,
    heading: f64,
    speed: f64,
    turn: f64,
}

impl Walker {
    fn step(&self, dt: f64) -> Self {
        let h = self.heading + 0.5 * self.turn * dt;
        Self { p: self.p + Vector2::new(h.cos(), h.sin()) * self.speed * dt, heading: self.heading + self.turn * dt, ..*self }
    }
    fn refs(&self, h: usize, dt: f64) -> Vec<PersonRef> {
        let mut w = *self;
        (0..h)
            .map(|_| {
                w = w.step(dt);
                PersonRef { position: w.p, speed: w.speed }
            })
            .collect()
    }
}

#[test]
fn analytic_derivatives_match_differences() {
    let r = robot();
    let params = FollowParams::default();
    let refs = Walker { p: Vector2::new(50.0, 50.0), heading: 0.3, speed: 1.2, turn: 0.2 }.refs(5, 0.5);
    let obs = [Obstacle { shape: Shape::Rectangle { width: 4.0, height: 2.0 }, position: Vector2::new(49.0, 47.0), velocity: Vector2::zeros() }];
    let problem = Objective { robot: &r, start: RobotState { x: 47.0, y: 49.0, theta: 0.5, v: 1.0 }, refs: &refs, params: &params, obstacles: obs.iter().collect() };
    let u = [0.3, 0.5, -0.2, 0.1, 0.4, -1.0, 0.0, 0.3, -0.6, 0.8];
    let (mut g, mut gf) = ([0.0; 10], [0.0; 10]);
    problem.gradient(&u, &mut g);
    fd_gradient(&problem, &u, &mut gf);
    for j in 0..10 {
        assert!((g[j] - gf[j]).abs() < 1e-4 * (1.0 + gf[j].abs()), "gradient {j}: {} vs {}", g[j], gf[j]);
    }
    let m = problem.n_constraints();
    let mut c = Vec::new();
    problem.constraints(&u, &mut c);
    assert_eq!(c.len(), m);
    let (ja, jf) = (problem.jacobian(&u, m), fd_jacobian(&problem, &u, m));
    assert!((ja - jf).amax() < 1e-5);
}

/// Closed loop with a perfect prediction: returns (distance, speed
/// difference, solve time us, active obstacles) per step.
fn follow(seed: u64, walker: Walker, start: RobotState, obstacles: &[Obstacle], steps: usize) -> Vec<(f64, f64, u128, usize)> {
    let r = robot();
    let mut planner = FollowPlanner::new(r, FollowParams::default());
    let (mut w, mut s) = (walker, start);
    let mut out = Vec::new();
    let _ = seed;
    for _ in 0..steps {
        let refs = w.refs(5, 0.5);
        let fp = planner.plan(&s, &refs, obstacles, None);
        s = r.step(&s, fp.plan.input);
        w = w.step(0.5);
        out.push(((s.x - w.p.x).hypot(s.y - w.p.y), s.v - w.speed, fp.plan.solve_time.as_micros(), fp.active.len()));
        for o in obstacles {
            let c = clearance(&o.shape, &o.position, &Vector2::new(s.x, s.y));
            assert!(c > 0.0, "seed {seed}: inside an obstacle at ({}, {}) clearance {c}", s.x, s.y);
        }
    }
    out
}

/// Many random walks (straight or turning, 1-1.5 m/s) from random starts
/// 3-6 m away: never within the safe distance after the first step (the
/// first position is fixed by the start), and the distance settles near
/// the comfort distance with the person's speed.
#[test]
fn keeps_the_safe_distance_and_settles_at_the_comfort_distance() {
    let mut times = Vec::new();
    for seed in 0..30u64 {
        let mut rng = StdRng::seed_from_u64(seed);
        let walker = Walker {
            p: Vector2::new(50.0, 50.0),
            heading: rng.random_range(-3.0..3.0),
            speed: rng.random_range(1.0..1.5),
            turn: if seed % 3 == 0 { 0.0 } else { rng.random_range(-0.3..0.3) },
        };
        let bearing: f64 = rng.random_range(-3.0..3.0);
        let d = rng.random_range(3.0..6.0);
        let start = RobotState { x: 50.0 + d * bearing.cos(), y: 50.0 + d * bearing.sin(), theta: rng.random_range(-3.0..3.0), v: 0.0 };
        let run = follow(seed, walker, start, &[], 60);
        for (k, &(dist, _, _, _)) in run.iter().enumerate().skip(1) {
            assert!(dist >= 1.0 - 1e-6, "seed {seed} step {k}: {dist} m from the person");
        }
        let tail = &run[30..];
        let mean_d = tail.iter().map(|r| r.0).sum::<f64>() / tail.len() as f64;
        let mean_v = tail.iter().map(|r| r.1.abs()).sum::<f64>() / tail.len() as f64;
        assert!((mean_d - 2.8).abs() < 0.8, "seed {seed}: mean distance {mean_d}");
        assert!(mean_v < 0.3, "seed {seed}: mean speed difference {mean_v}");
        times.extend(run.iter().map(|r| r.2));
    }
    times.sort_unstable();
    let median = times[times.len() / 2];
    // The aim is 5 ms; the bound leaves room for a loaded machine.
    assert!(median < 20_000, "median solve {median} us");
    eprintln!("follow solve time: median {median} us, p99 {} us over {}", times[times.len() * 99 / 100], times.len());
}

/// An obstacle across the person's path: the robot goes around it
/// (never inside, checked every step), its constraint was activated on
/// some steps and not on most.
#[test]
fn goes_around_obstacles_activating_them_only_when_needed() {
    for seed in 0..10u64 {
        let mut rng = StdRng::seed_from_u64(seed);
        let offset = rng.random_range(-1.0..1.0);
        let walker = Walker { p: Vector2::new(30.0, 50.0 + offset), heading: 0.0, speed: 1.2, turn: 0.0 };
        // The robot starts behind and to the side; a box and a circle lie
        // on its way to the person's track.
        let start = RobotState { x: 25.0, y: 43.0 + offset, theta: 0.3, v: 1.0 };
        let obstacles = [
            Obstacle { shape: Shape::Rectangle { width: 6.0, height: 2.0 }, position: Vector2::new(33.0, 46.0 + offset), velocity: Vector2::zeros() },
            Obstacle { shape: Shape::Circle { radius: 1.5 }, position: Vector2::new(22.0, 40.0 + offset), velocity: Vector2::zeros() },
        ];
        let run = follow(seed, walker, start, &obstacles, 60);
        let activated = run.iter().filter(|r| r.3 > 0).count();
        assert!(activated > 0 && activated < run.len() / 2, "seed {seed}: obstacles active on {activated} of {} steps", run.len());
        for (k, r) in run.iter().enumerate().skip(1) {
            assert!(r.0 >= 1.0 - 1e-6, "seed {seed} step {k}: {} m", r.0);
        }
    }
}
