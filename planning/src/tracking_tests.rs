use super::*;
use nalgebra::Vector2;
use crate::fov::Sector;
use crate::kinematics::{Field, Limits, Model};
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

/// Section 4.2.4 set-up: 50 m x 50 m field, unicycle with the default
/// bounds, dt = 0.5 s (half the time constant of the fastest braking, so
/// one step never overshoots the sector by more than 1.5 m), r = 5 m, 60
/// degrees, A = C = I, R = I, Q = 0.01 I.
fn robot() -> Robot {
    Robot {
        model: Model::Unicycle,
        limits: Limits::default(),
        dt: 0.5,
        field: Field { x_min: 0.0, x_max: 50.0, y_min: 0.0, y_max: 50.0 },
    }
}

fn kf_model(bu: Vector2<f64>) -> KfModel {
    KfModel {
        a: Matrix2::identity(),
        bu,
        q: Matrix2::identity() * 0.01,
        c: Matrix2::identity(),
        r: Matrix2::identity(),
    }
}

struct Run {
    first_seen: Option<usize>,
    seen_after: usize,
    steps_after: usize,
    fallbacks: u64,
}

fn closed_loop(start: RobotState, target: Vector2<f64>, bu: Vector2<f64>, steps: usize, seed: u64) -> Run {
    let robot = robot();
    let params = TrackingParams::default();
    let sector = Sector { range: params.range, half_angle: params.half_angle };
    let model = kf_model(bu);
    let mut planner = TrackingPlanner::new(robot, params);
    let mut rng = StdRng::seed_from_u64(seed);
    let mut noise = |s: f64| Vector2::new(StandardNormal.sample(&mut rng), StandardNormal.sample(&mut rng)) * s;
    let (mut state, mut truth) = (start, target);
    // Initial estimate at the truth with a large uncertainty, as in 4.2.4.
    let mut kf = Kf { mean: target, cov: Matrix2::identity() * 25.0 };
    let mut run = Run { first_seen: None, seen_after: 0, steps_after: 0, fallbacks: 0 };
    for k in 0..steps {
        let plan = planner.plan(&state, &kf, &model);
        assert!(plan.input.iter().all(|v| v.is_finite()));
        state = robot.step(&state, plan.input);
        truth += bu + noise(0.1);
        kf.predict(&model);
        let seen = sector.contains(Vector2::new(state.x, state.y), state.theta, truth);
        kf.update(&model, seen.then(|| truth + noise(1.0)));
        if run.first_seen.is_some() {
            run.steps_after += 1;
            run.seen_after += usize::from(seen);
        } else if seen {
            run.first_seen = Some(k);
        }
    }
    run.fallbacks = planner.fallbacks();
    run
}

#[test]
fn finds_a_moving_target_and_keeps_it_in_view() {
    let cases = [
        (RobotState { x: 5.0, y: 5.0, theta: 0.0, v: 0.0 }, Vector2::new(30.0, 35.0), Vector2::new(0.1, -0.05)),
        (RobotState { x: 45.0, y: 5.0, theta: 1.5, v: 0.0 }, Vector2::new(10.0, 20.0), Vector2::new(0.0, 0.15)),
    ];
    for (i, (start, target, bu)) in cases.into_iter().enumerate() {
        let run = closed_loop(start, target, bu, 120, 7 + i as u64);
        let first = run.first_seen.unwrap_or(usize::MAX);
        assert!(first < 60, "case {i}: first detection at step {first}");
        let frac = run.seen_after as f64 / run.steps_after as f64;
        assert!(frac >= 0.8, "case {i}: in view {:.2} of steps after detection", frac);
        assert!(run.fallbacks <= 6, "case {i}: {} fallbacks", run.fallbacks);
    }
}

#[test]
fn plan_respects_bounds_and_matches_resimulation() {
    let robot = robot();
    let mut planner = TrackingPlanner::new(robot, TrackingParams::default());
    let kf = Kf { mean: Vector2::new(20.0, 10.0), cov: Matrix2::identity() * 4.0 };
    let model = kf_model(Vector2::new(0.1, 0.0));
    let state = RobotState { x: 2.0, y: 3.0, theta: 0.3, v: 2.5 };
    let plan = planner.plan(&state, &kf, &model);
    assert_eq!(plan.outcome, Outcome::Solved);
    let u = planner.warm.last.clone().unwrap();
    let (lo, hi) = warm::bounds(&robot, u.len());
    assert!(u.iter().zip(lo.iter().zip(&hi)).all(|(v, (l, h))| l <= v && v <= h), "input box holds exactly");
    let mut raw = Vec::new();
    robot.rollout_raw(&state, &u, &mut raw);
    assert_eq!(robot.rollout(&state, &u), plan.states, "re-simulation matches exactly");
    for (a, b) in raw.iter().zip(&plan.states) {
        assert!((a.x - b.x).abs() < 1e-9 && (a.y - b.y).abs() < 1e-9 && (a.v - b.v).abs() < 1e-9);
        assert!(a.v <= robot.limits.v_max + warm::FEASIBILITY_TOL && a.v >= -warm::FEASIBILITY_TOL);
    }
    assert_eq!(plan.states.len(), TrackingParams::default().horizon);
}

#[test]
fn forced_failures_fall_back_and_count() {
    let robot = robot();
    let model = kf_model(Vector2::zeros());
    let kf = Kf { mean: Vector2::new(20.0, 10.0), cov: Matrix2::identity() };
    let state = RobotState { x: 2.0, y: 3.0, theta: 0.3, v: 1.0 };
    let zero = |sqp: SqpOptions| TrackingParams { sqp, ..TrackingParams::default() };
    let mut p = TrackingPlanner::new(robot, zero(SqpOptions { time_limit: Some(std::time::Duration::ZERO), ..SqpOptions::default() }));
    let plan = p.plan(&state, &kf, &model);
    assert_eq!(plan.outcome, Outcome::Fallback(FallbackReason::TimeLimit));
    assert!(plan.states.iter().all(|s| s.v <= state.v), "safe stop: the robot brakes");
    let mut p = TrackingPlanner::new(robot, zero(SqpOptions { max_iterations: 0, ..SqpOptions::default() }));
    let plan = p.plan(&state, &kf, &model);
    assert_eq!(plan.outcome, Outcome::Fallback(FallbackReason::MaxIterationsNoProgress));
    let mut p = TrackingPlanner::new(robot, TrackingParams::default());
    let bad = Kf { mean: Vector2::new(f64::NAN, 0.0), ..kf };
    let plan = p.plan(&state, &bad, &model);
    assert_eq!(plan.outcome, Outcome::Fallback(FallbackReason::NonFinite));
    assert!(plan.input.iter().all(|v| v.is_finite()));
    assert_eq!(p.fallbacks(), 1);
}
