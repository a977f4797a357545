use super::*;

/// min (u0-2)^2 + (u1-2)^2 subject to u0^2 + u1^2 <= 2: the solution is
/// the point of the circle nearest (2, 2), i.e. (1, 1).
struct Circle;

impl Problem for Circle {
    fn objective(&self, u: &[f64]) -> f64 {
        (u[0] - 2.0).powi(2) + (u[1] - 2.0).powi(2)
    }
    fn constraints(&self, u: &[f64], c: &mut Vec<f64>) {
        c.push(u[0] * u[0] + u[1] * u[1] - 2.0);
    }
}

/// Rosenbrock in a box that cuts off its minimum (1, 1): with u0 <= 0.5
/// the minimum is at u0 = 0.5, u1 = 0.25.
struct Rosenbrock;

impl Problem for Rosenbrock {
    fn objective(&self, u: &[f64]) -> f64 {
        (1.0 - u[0]).powi(2) + 100.0 * (u[1] - u[0] * u[0]).powi(2)
    }
    fn constraints(&self, _u: &[f64], _c: &mut Vec<f64>) {}
}

struct NanObjective;

impl Problem for NanObjective {
    fn objective(&self, _u: &[f64]) -> f64 {
        f64::NAN
    }
    fn constraints(&self, _u: &[f64], _c: &mut Vec<f64>) {}
}

fn opts() -> SqpOptions {
    SqpOptions { max_iterations: 100, tolerance: 1e-9, objective_tolerance: 0.0, qp_max_iter: 100, time_limit: None, hessian: HessianModel::Differenced }
}

#[test]
fn nonlinear_constraint_active_at_the_solution() {
    let r = solve(&Circle, &[-3.0, -3.0], &[3.0, 3.0], &[-1.0, 0.0], &opts());
    assert_eq!(r.status, SqpStatus::Converged, "{r:?}");
    assert!((r.inputs[0] - 1.0).abs() < 1e-4 && (r.inputs[1] - 1.0).abs() < 1e-4, "{r:?}");
    assert!(r.max_violation < 1e-6);
}

#[test]
fn box_bounds_hold_exactly() {
    let r = solve(&Rosenbrock, &[-2.0, -2.0], &[0.5, 2.0], &[-1.5, 1.5], &opts());
    assert_eq!(r.status, SqpStatus::Converged, "{r:?}");
    assert!(r.inputs[0] <= 0.5 && r.inputs[0] >= -2.0);
    assert!((r.inputs[0] - 0.5).abs() < 1e-4 && (r.inputs[1] - 0.25).abs() < 1e-3, "{r:?}");
}

#[test]
fn forced_failures_end_cleanly() {
    let zero_iter = SqpOptions { max_iterations: 0, ..opts() };
    let r = solve(&Circle, &[-3.0; 2], &[3.0; 2], &[10.0, f64::NAN], &zero_iter);
    assert_eq!(r.status, SqpStatus::MaxIterations);
    assert_eq!(r.inputs, vec![3.0, 0.0], "start clamped into the box, NaN replaced");

    let no_time = SqpOptions { time_limit: Some(Duration::ZERO), ..opts() };
    let r = solve(&Circle, &[-3.0; 2], &[3.0; 2], &[0.0, 0.0], &no_time);
    assert_eq!(r.status, SqpStatus::TimeLimit);

    let r = solve(&NanObjective, &[-3.0; 2], &[3.0; 2], &[0.0, 0.0], &opts());
    assert_eq!(r.status, SqpStatus::NonFinite);
}

#[test]
fn bfgs_model_also_converges() {
    let o = SqpOptions { hessian: HessianModel::Bfgs, ..opts() };
    let r = solve(&Circle, &[-3.0, -3.0], &[3.0, 3.0], &[-1.0, 0.0], &o);
    assert_eq!(r.status, SqpStatus::Converged, "{r:?}");
    assert!((r.inputs[0] - 1.0).abs() < 1e-4 && (r.inputs[1] - 1.0).abs() < 1e-4, "{r:?}");
    let r = solve(&Rosenbrock, &[-2.0, -2.0], &[0.5, 2.0], &[-1.5, 1.5], &o);
    assert!((r.inputs[0] - 0.5).abs() < 1e-4 && (r.inputs[1] - 0.25).abs() < 1e-3, "{r:?}");
}
