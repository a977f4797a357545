//! `[planning]` (how robots with `motion.kind = "planned"` move and plan),
//! `[[obstacles]]`, and the mixture prior. Defaults are the dissertation's
//! (section 4.2.4 for the robot, 4.3 for the search).

use protocol::model::{EstimatorKind, TargetModel};
use protocol::planning::{
    BarrierForm, Components, KalmanSpec, ObstacleShape, PlannerSpec, Prior, PriorComponent, RobotLimits, RobotModel,
    SearchSpec, SqpOptions, TerminalRule, TrackingSpec,
};
use protocol::people::{FollowSpec, PersonFilterSpec, PersonSensor};
use protocol::{GridSpec, Step};

use super::check::{self, Checked};
use super::key::Key;
use super::motion::{self, Role};
use super::raw::{RawComponents, RawKalman, RawObstacle, RawPlanning, RawPrior, RawSqp};
use crate::scenario::{Obstacle, Planning};

const PLANNERS: [&str; 3] = ["tracking", "search", "follow"];
const MODELS: [&str; 2] = ["unicycle", "simple_unicycle"];
/// Longest horizon: Planner B's closed form sums over 2^H subsets.
pub const MAX_HORIZON: i64 = 12;
/// Most mixture components Planner B fits.
pub const MAX_COMPONENTS: i64 = 8;

pub(crate) fn planning(
    key: &Key,
    raw: &RawPlanning,
    estimators: &[EstimatorKind],
    targets: &[TargetModel],
) -> Checked<Planning> {
    let kind = raw.planner.as_str();
    let what = "planner";
    let common = ["model", "dt", "speed", "accel", "omega_max", "horizon", "w1", "w2", "sqp"];
    let own: &[&str] = match kind {
        "tracking" => &["alpha1", "alpha2", "kalman", "lookahead", "kalman_misses"],
        "search" => &[
            "w3",
            "pnd_threshold",
            "safe_distance",
            "components",
            "max_components",
            "stop_cov_norm",
            "estimator",
            "terminal_rule",
            "barrier",
            "safety_layer",
        ],
        "follow" => &[
            "q1",
            "q2",
            "q3",
            "comfort",
            "safe_distance",
            "safe_margin",
            "obstacle_clearance",
            "prediction",
            "person",
            "person_sigma",
            "person_range",
            "person_filter",
        ],
        _ => return Err(check::unknown(&key.field("planner"), what, kind, &PLANNERS)),
    };
    let takes: Vec<&str> = common.iter().chain(own).copied().collect();
    check::only(
        key,
        what,
        kind,
        &[
            ("w3", raw.w3.is_some()),
            ("alpha1", raw.alpha1.is_some()),
            ("alpha2", raw.alpha2.is_some()),
            ("kalman", raw.kalman.is_some()),
            ("pnd_threshold", raw.pnd_threshold.is_some()),
            ("safe_distance", raw.safe_distance.is_some()),
            ("components", raw.components.is_some()),
            ("max_components", raw.max_components.is_some()),
            ("stop_cov_norm", raw.stop_cov_norm.is_some()),
            ("estimator", raw.estimator.is_some()),
            ("lookahead", raw.lookahead.is_some()),
            ("kalman_misses", raw.kalman_misses.is_some()),
            ("terminal_rule", raw.terminal_rule.is_some()),
            ("barrier", raw.barrier.is_some()),
            ("safety_layer", raw.safety_layer.is_some()),
            ("q1", raw.q1.is_some()),
            ("q2", raw.q2.is_some()),
            ("q3", raw.q3.is_some()),
            ("comfort", raw.comfort.is_some()),
            ("safe_margin", raw.safe_margin.is_some()),
            ("obstacle_clearance", raw.obstacle_clearance.is_some()),
            ("prediction", raw.prediction.is_some()),
            ("person", raw.person.is_some()),
            ("person_sigma", raw.person_sigma.is_some()),
            ("person_range", raw.person_range.is_some()),
            ("person_filter", raw.person_filter.is_some()),
        ],
        &takes,
    )?;
    let k = |name: &str| key.field(name);
    let model = match raw.model.as_deref() {
        None if kind == "tracking" || kind == "follow" => RobotModel::Unicycle,
        None => RobotModel::SimpleUnicycle,
        Some("unicycle") => RobotModel::Unicycle,
        Some("simple_unicycle") => RobotModel::SimpleUnicycle,
        Some(other) => return Err(check::unknown(&k("model"), "robot model", other, &MODELS)),
    };
    let dt = raw.dt.map_or(Ok(0.5), |v| check::positive(&k("dt"), v))?;
    let limits = limits(key, raw, kind == "follow")?;
    let default_horizon = match kind {
        "tracking" => 10,
        "follow" => 5,
        _ => 4,
    };
    let horizon = raw.horizon.map_or(Ok(default_horizon), |h| check::int_in(&k("horizon"), h, 1, MAX_HORIZON))?;
    let horizon = u32::try_from(horizon).unwrap_or(1);
    let weight = |name: &str, v: Option<f64>, default: f64| v.map_or(Ok(default), |w| check::non_negative(&k(name), w));
    let sqp = sqp(&k("sqp"), raw.sqp.as_ref())?;
    let planner = if kind == "follow" {
        PlannerSpec::Follow(follow(key, raw, horizon, dt)?)
    } else if kind == "tracking" {
        let kalman_key = k("kalman");
        let kalman = check::need(key, "kalman", what, kind, raw.kalman.as_ref())?;
        let target = targets.first().copied().unwrap_or(TargetModel::STATIC);
        PlannerSpec::Tracking(TrackingSpec {
            horizon,
            w1: weight("w1", raw.w1, 1.0)?,
            w2: weight("w2", raw.w2, 0.1)?,
            alpha1: raw.alpha1.map_or(Ok(1.0), |a| check::positive(&k("alpha1"), a))?,
            alpha2: raw.alpha2.map_or(Ok(10.0), |a| check::positive(&k("alpha2"), a))?,
            kalman: kalman_spec(&kalman_key, kalman, &target)?,
            lookahead: raw.lookahead.map_or(Ok(2.5), |l| check::non_negative(&k("lookahead"), l))?,
            kalman_misses: raw.kalman_misses.unwrap_or(true),
        })
    } else {
        let estimator = match raw.estimator.as_deref() {
            None => *estimators.first().unwrap_or(&EstimatorKind::Fifo),
            Some(name) => {
                let known: Vec<&str> = estimators.iter().map(EstimatorKind::name).collect();
                match EstimatorKind::from_name(name) {
                    Some(e) if estimators.contains(&e) && e != EstimatorKind::Cbdf => e,
                    _ => return Err(check::unknown(&k("estimator"), "estimator of this scenario (not cbdf)", name, &known)),
                }
            }
        };
        if estimator == EstimatorKind::Cbdf {
            return Err(k("estimator").problem("the search plans on a LIFO or FIFO posterior; list one in [estimation]"));
        }
        let max = raw.max_components.map_or(Ok(4), |m| check::int_in(&k("max_components"), m, 1, MAX_COMPONENTS))?;
        let max = u32::try_from(max).unwrap_or(1);
        let components = match &raw.components {
            None => Components::Auto { max },
            Some(RawComponents::Name(n)) if n == "auto" => Components::Auto { max },
            Some(RawComponents::Name(n)) => {
                return Err(k("components").problem(format!("must be a number of components or \"auto\", got \"{n}\"")))
            }
            Some(RawComponents::Count(n)) => {
                Components::Fixed(u32::try_from(check::int_in(&k("components"), *n, 1, MAX_COMPONENTS)?).unwrap_or(1))
            }
        };
        PlannerSpec::Search(SearchSpec {
            horizon,
            w1: weight("w1", raw.w1, 1.0)?,
            w2: weight("w2", raw.w2, 0.01)?,
            w3: weight("w3", raw.w3, 0.05)?,
            pnd_threshold: raw.pnd_threshold.map_or(Ok(0.9), |p| check::probability(&k("pnd_threshold"), p))?,
            safe_distance: raw.safe_distance.map_or(Ok(1.0), |d| check::non_negative(&k("safe_distance"), d))?,
            components,
            stop_cov_norm: raw.stop_cov_norm.map_or(Ok(1.0), |c| check::positive(&k("stop_cov_norm"), c))?,
            estimator,
            terminal_rule: match raw.terminal_rule.as_deref() {
                None | Some("project") => TerminalRule::Project,
                Some("literal") => TerminalRule::Literal,
                Some(other) => return Err(check::unknown(&k("terminal_rule"), "terminal rule", other, &["project", "literal"])),
            },
            barrier: match raw.barrier.as_deref() {
                None | Some("truncated") => BarrierForm::Truncated,
                Some("plain") => BarrierForm::Plain,
                Some(other) => return Err(check::unknown(&k("barrier"), "barrier", other, &["truncated", "plain"])),
            },
            safety_layer: raw.safety_layer.unwrap_or(true),
        })
    };
    Ok(Planning { model, limits, dt, planner, sqp })
}

/// `planner = "follow"`: section 5.4.1's values by default.
fn follow(key: &Key, raw: &RawPlanning, horizon: u32, dt: f64) -> Checked<FollowSpec> {
    let k = |name: &str| key.field(name);
    let pos = |name: &str, v: Option<f64>, d: f64| v.map_or(Ok(d), |x| check::positive(&k(name), x));
    let nonneg = |name: &str, v: Option<f64>, d: f64| v.map_or(Ok(d), |x| check::non_negative(&k(name), x));
    let sigma = pos("person_sigma", raw.person_sigma, 1.5f64.sqrt())?;
    let fk = k("person_filter");
    let f = raw.person_filter.as_ref();
    let fpos = |name: &str, v: Option<f64>, d: f64| v.map_or(Ok(d), |x| check::positive(&fk.field(name), x));
    let filter = PersonFilterSpec {
        accel: fpos("accel", f.and_then(|f| f.accel), 1.5e-2)?,
        turn: fpos("turn", f.and_then(|f| f.turn), 1.5e-2)?,
        mismatch: fpos("mismatch", f.and_then(|f| f.mismatch), 0.001)?,
        meas: fpos("meas", f.and_then(|f| f.meas), sigma * sigma)?,
        stay: f.and_then(|f| f.stay).map_or(Ok(0.98), |p| check::probability(&fk.field("stay"), p))?,
        alpha: 1e-3,
        beta: 2.0,
        kappa: 0.0,
    };
    let person = raw.person.map_or(Ok(0), |p| check::int_in(&k("person"), p, 0, 0))?;
    // The samples per step are `[people] samples`, set with it.
    let samples = 10;
    let _ = dt;
    Ok(FollowSpec {
        horizon,
        q1: nonneg("q1", raw.q1, 0.05)?,
        q2: nonneg("q2", raw.q2, 1.0)?,
        q3: nonneg("q3", raw.q3, 0.1)?,
        comfort: pos("comfort", raw.comfort, 2.8)?,
        safe: nonneg("safe_distance", raw.safe_distance, 1.0)?,
        safe_margin: nonneg("safe_margin", raw.safe_margin, 0.5)?,
        obstacle_clearance: nonneg("obstacle_clearance", raw.obstacle_clearance, 0.3)?,
        prediction: raw.prediction.unwrap_or(true),
        person: u16::try_from(person).unwrap_or(0),
        sensor: PersonSensor { sigma, max_range: raw.person_range.map(|r| check::positive(&k("person_range"), r)).transpose()?, samples },
        filter,
    })
}

/// `reverse`: the follower may back away from a person who turns back
/// (its safety layer needs it); Planners A and B drive forwards only.
fn limits(key: &Key, raw: &RawPlanning, reverse: bool) -> Checked<RobotLimits> {
    let d = RobotLimits::default();
    let interval = |name: &str, v: Option<[f64; 2]>, default: [f64; 2]| -> Checked<[f64; 2]> {
        let [lo, hi] = v.unwrap_or(default);
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(key.field(name).problem(format!("must be [low, high] with low <= high, got [{lo}, {hi}]")));
        }
        Ok([lo, hi])
    };
    let [v_min, v_max] = interval("speed", raw.speed, [d.v_min, d.v_max])?;
    if reverse && (v_min < -v_max || v_max <= 0.0) {
        return Err(key.field("speed").problem(format!("must have low >= -high and high > 0, got [{v_min}, {v_max}]")));
    }
    if !reverse && (v_min < 0.0 || v_max <= 0.0) {
        return Err(key.field("speed").problem(format!("must have low >= 0 and high > 0, got [{v_min}, {v_max}]")));
    }
    let [a_min, a_max] = interval("accel", raw.accel, [d.a_min, d.a_max])?;
    let omega_max = raw.omega_max.map_or(Ok(d.omega_max), |w| check::positive(&key.field("omega_max"), w))?;
    Ok(RobotLimits { v_min, v_max, a_min, a_max, omega_max })
}

fn sqp(key: &Key, raw: Option<&RawSqp>) -> Checked<SqpOptions> {
    let d = SqpOptions::default();
    let Some(raw) = raw else { return Ok(d) };
    let count = |name: &str, v: Option<i64>, default: u32, lo: i64| -> Checked<u32> {
        v.map_or(Ok(default), |n| check::int_in(&key.field(name), n, lo, 10_000).map(|n| u32::try_from(n).unwrap_or(default)))
    };
    Ok(SqpOptions {
        max_iterations: count("max_iterations", raw.max_iterations, d.max_iterations, 1)?,
        tolerance: raw.tolerance.map_or(Ok(d.tolerance), |t| check::positive(&key.field("tolerance"), t))?,
        time_limit_ms: count("time_limit_ms", raw.time_limit_ms, d.time_limit_ms, 0)?,
    })
}

fn kalman_spec(key: &Key, raw: &RawKalman, target: &TargetModel) -> Checked<KalmanSpec> {
    let identity = [1.0, 0.0, 0.0, 1.0];
    let a = raw.a.unwrap_or(identity);
    if !a.iter().all(|v| v.is_finite()) {
        return Err(key.field("a").problem("must hold finite numbers"));
    }
    let q_default = target.sigma.powi(2).max(1e-6);
    Ok(KalmanSpec {
        a,
        bu: raw.bu.map_or(Ok(target.drift), |b| check::point(&key.field("bu"), b))?,
        q: check::covariance(&key.field("q"), raw.q.unwrap_or([q_default, 0.0, 0.0, q_default]))?,
        mean: check::point(&key.field("mean"), raw.mean)?,
        cov: check::covariance(&key.field("cov"), raw.cov)?,
    })
}

pub(crate) fn obstacle(key: &Key, raw: &RawObstacle, steps: Step, grid: &GridSpec) -> Checked<Obstacle> {
    let kind = raw.shape.as_str();
    let what = "obstacle shape";
    let takes: &[&str] = match kind {
        "circle" => &["radius"],
        "rectangle" => &["size"],
        _ => return Err(check::unknown(&key.field("shape"), what, kind, &["circle", "rectangle"])),
    };
    check::only(key, what, kind, &[("radius", raw.radius.is_some()), ("size", raw.size.is_some())], takes)?;
    let shape = if kind == "circle" {
        ObstacleShape::Circle { radius: check::positive(&key.field("radius"), check::need(key, "radius", what, kind, raw.radius)?)? }
    } else {
        let [w, h] = check::need(key, "size", what, kind, raw.size)?;
        if !(w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0) {
            return Err(key.field("size").problem(format!("must be [width, height], both > 0, got [{w}, {h}]")));
        }
        ObstacleShape::Rectangle { width: w, height: h }
    };
    let motion_key = key.field("motion");
    let path = motion::motion(&motion_key, &raw.motion, Role::Obstacle, grid)?;
    motion::inside(&motion_key, &path, steps, grid)?;
    Ok(Obstacle { shape, motion: path })
}

pub(crate) fn prior(key: &Key, raw: Option<&RawPrior>) -> Checked<Prior> {
    match raw {
        None => Ok(Prior::Uniform),
        Some(RawPrior::Name(n)) if n == "uniform" => Ok(Prior::Uniform),
        Some(RawPrior::Name(n)) => Err(check::unknown(key, "prior", n, &["uniform", "{ mixture = [...] }"])),
        Some(RawPrior::Mixture(m)) => {
            let list = key.field("mixture");
            if m.mixture.is_empty() {
                return Err(list.problem("must list at least one component { weight, mean, cov }"));
            }
            let mut components = Vec::with_capacity(m.mixture.len());
            for (i, c) in m.mixture.iter().enumerate() {
                let k = list.index(i);
                components.push(PriorComponent {
                    weight: check::positive(&k.field("weight"), c.weight)?,
                    mean: check::point(&k.field("mean"), c.mean)?,
                    cov: check::covariance(&k.field("cov"), c.cov)?,
                });
            }
            let total: f64 = components.iter().map(|c| c.weight).sum();
            for c in &mut components {
                c.weight /= total;
            }
            Ok(Prior::Mixture(components))
        }
    }
}
