//! Stage two: from the file as written ([`RawConfig`]) to a [`Scenario`]
//! with every value checked and every default filled in. The first problem
//! found is reported, in file order as far as the checks allow.

use std::collections::BTreeSet;

use protocol::model::{EstimatorKind, FifoOptions};

use protocol::orchestrator_to_agent::ClockMode;
use protocol::{GridSpec, Step};

use super::actions::actions;
use super::check::{self, Checked};
use super::key::Key;
use super::motion::{self, Role};
use super::network::{network, Team};
use super::raw::{RawConfig, RawEstimation, RawField, RawRecord, RawRun};
use super::sensor::sensor;
use super::supervision::supervision;
use super::{Overrides, MAX_CELLS_PER_AXIS, MAX_ROBOTS, MAX_STEPS, MAX_TARGETS};
use super::planning;
use crate::scenario::{Planning, Prior, RobotSpec, Scenario, TargetSpec};
use protocol::planning::PlannerSpec;
use protocol::sensor::SensorModel;

/// Lockstep's default patience for a step's reports.
pub const DEFAULT_STEP_TIMEOUT_MS: u64 = 5000;
/// An hour: past this a "timeout" is a hang.
const MAX_STEP_TIMEOUT_MS: i64 = 3_600_000;
/// Fastest `run.rate`, steps per second: far beyond what processes that
/// exchange PDFs can keep up with, so a larger number is a typo.
pub const MAX_RATE: f64 = 10_000.0;

/// A pace out of bounds: `run.rate` or `--rate`.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("must be a number in (0, {MAX_RATE}] (steps per second), got {0}")]
pub struct RateError(pub f64);

/// The bounds of a rate in steps per second, `(0, MAX_RATE]`, the same for
/// the config's `run.rate` and the command line's `--rate`. NaN fails.
pub fn check_rate(rate: f64) -> Result<f64, RateError> {
    if rate > 0.0 && rate <= MAX_RATE {
        Ok(rate)
    } else {
        Err(RateError(rate))
    }
}

pub(crate) fn scenario(
    raw: &RawConfig,
    file_stem: Option<&str>,
    over: &Overrides,
) -> Checked<Scenario> {
    let top = Key::root();
    let name = name(&top, raw.name.as_deref(), file_stem)?;
    let run = run(&top.field("run"), &raw.run, over)?;
    let grid = field(&top.field("field"), &raw.field)?;
    let (estimators, fifo, prior) = estimation(&top.field("estimation"), raw.estimation.as_ref())?;
    let cbdf_rounds = cbdf_rounds(&top.field("estimation"), raw.estimation.as_ref(), &estimators)?;

    let robots_key = top.field("robots");
    if raw.robots.is_empty() {
        return Err(robots_key.problem("at least one robot is required (a [[robots]] table)"));
    }
    check_count(&robots_key, raw.robots.len(), MAX_ROBOTS, "robots")?;
    let mut robots = Vec::with_capacity(raw.robots.len());
    for (i, r) in raw.robots.iter().enumerate() {
        let key = robots_key.index(i);
        let sensor = sensor(&key.field("sensor"), &r.sensor)?;
        let motion_key = key.field("motion");
        // A planned robot's motion gives where it starts; it is a static
        // one's table (`at`, `heading`) until its planner moves it.
        let planned = r.motion.kind == "planned";
        let mut raw_motion = r.motion.clone();
        if planned {
            raw_motion.kind = "static".into();
        }
        let motion = motion::motion(&motion_key, &raw_motion, Role::Robot, &grid)?;
        motion::inside(&motion_key, &motion, run.steps, &grid)?;
        robots.push(RobotSpec { sensor, motion, planned });
    }

    let targets_key = top.field("targets");
    if raw.targets.is_empty() {
        return Err(targets_key.problem("at least one target is required (a [[targets]] table)"));
    }
    check_count(&targets_key, raw.targets.len(), MAX_TARGETS, "targets")?;
    let mut targets = Vec::with_capacity(raw.targets.len());
    for (i, t) in raw.targets.iter().enumerate() {
        let key = targets_key.index(i);
        let motion_key = key.field("motion");
        let path = motion::motion(&motion_key, &t.motion, Role::Target, &grid)?;
        let noise = motion::noise(&motion_key, &t.motion)?;
        motion::inside(&motion_key, &path, run.steps, &grid)?;
        let model = motion::model(&key.field("model"), t.model.as_ref(), &path, noise, run.steps)?;
        targets.push(TargetSpec { motion: path, noise, model });
    }

    let mut planning = match &raw.planning {
        None => None,
        Some(p) => {
            let models: Vec<_> = targets.iter().map(|t| t.model).collect();
            Some(planning::planning(&top.field("planning"), p, &estimators, &models)?)
        }
    };
    let people = people(&top.field("people"), raw.people.as_ref(), planning.as_ref().map_or(0.5, |p| p.dt))?;
    if let Some(p) = planning.as_mut() {
        if let protocol::planning::PlannerSpec::Follow(f) = &mut p.planner {
            let Some(spec) = &people else {
                return Err(top.field("planning").field("planner").problem("\"follow\" needs a [people] table"));
            };
            f.sensor.samples = spec.samples;
        }
    }
    check_planned(&robots_key, &top.field("planning"), &robots, planning.as_ref())?;
    let obstacles_key = top.field("obstacles");
    check_count(&obstacles_key, raw.obstacles.len(), protocol::validate::MAX_OBSTACLES, "obstacles")?;
    let obstacles = raw
        .obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| planning::obstacle(&obstacles_key.index(i), o, run.steps, &grid))
        .collect::<Checked<Vec<_>>>()?;

    let team = Team {
        n: robots.len(),
        steps: run.steps,
        steps_overridden: over.steps.is_some(),
        run_seed: run.seed,
    };
    let network = network(&top.field("network"), &raw.network, &team)?;
    let possible = network.topology.possible_links(team.n);
    let actions = actions(&top.field("actions"), &raw.actions, &team, possible.as_ref())?;
    let pdf_steps =
        pdf_steps(&top.field("record"), raw.record.as_ref(), run.steps, over.steps.is_some())?;
    let mut supervision =
        supervision(&top.field("supervision"), raw.supervision.as_ref(), &robots_key, &raw.robots)?;
    supervision.hosts = super::hosts::hosts(&top.field("zenoh"), raw.zenoh.as_ref(), &top.field("hosts"), &raw.hosts, robots.len())?;
    let tasks = raw.tasks.as_ref().map(|t| super::tasks::tasks(&top.field("tasks"), t, &mut robots, &grid)).transpose()?;

    Ok(Scenario {
        name,
        seed: run.seed,
        steps: run.steps,
        clock: run.clock,
        rate: run.rate,
        step_timeout_ms: run.step_timeout_ms,
        grid,
        estimators,
        fifo,
        cbdf_rounds,
        robots,
        targets,
        network,
        actions,
        pdf_steps,
        prior,
        planning,
        obstacles,
        supervision,
        people,
        tasks,
    })
}

/// `[people]`: section 5.4.1's generation (defaults: 7 obstacles, 5
/// destinations, 1-1.5 m/s, 10 samples per step).
fn people(key: &Key, raw: Option<&super::raw::RawPeople>, dt: f64) -> Checked<Option<crate::world::people::PeopleSpec>> {
    let Some(raw) = raw else { return Ok(None) };
    let count = |name: &str, v: Option<i64>, d: i64, lo: i64, hi: i64| -> Checked<u32> {
        v.map_or(Ok(d), |n| super::check::int_in(&key.field(name), n, lo, hi)).map(|n| u32::try_from(n).unwrap_or(0))
    };
    let [lo, hi] = raw.speed.unwrap_or([1.0, 1.5]);
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi && hi <= 5.0) {
        return Err(key.field("speed").problem(format!("must be [low, high] with 0 < low <= high <= 5, got [{lo}, {hi}]")));
    }
    Ok(Some(crate::world::people::PeopleSpec {
        obstacles: count("obstacles", raw.obstacles, 7, 0, 50)?,
        destinations: count("destinations", raw.destinations, 5, 1, 50)?,
        speed: [lo, hi],
        samples: count("samples", raw.samples, 10, 1, 100)?,
        dt,
        track: Vec::new(),
        goals: Vec::new(),
    }))
}

/// Planned robots need `[planning]` and the sensor their planner is made
/// for; `[planning]` needs a planned robot.
fn check_planned(robots_key: &Key, planning_key: &Key, robots: &[RobotSpec], planning: Option<&Planning>) -> Checked<()> {
    let Some(planning) = planning else {
        return match robots.iter().position(|r| r.planned) {
            Some(i) => Err(robots_key.index(i).field("motion").field("kind").problem("\"planned\" needs a [planning] table")),
            None => Ok(()),
        };
    };
    if !robots.iter().any(|r| r.planned) {
        return Err(planning_key.problem("is set, but no robot has motion.kind = \"planned\""));
    }
    for (i, r) in robots.iter().enumerate().filter(|(_, r)| r.planned) {
        let key = robots_key.index(i).field("sensor").field("kind");
        match (&planning.planner, r.sensor.model) {
            (PlannerSpec::Tracking(_), SensorModel::LinearFov { .. }) => {
                if r.sensor.domain.max_range.is_none() || r.sensor.domain.fov.is_none() {
                    return Err(robots_key.index(i).field("sensor").problem(
                        "the tracking planner needs a sector domain: set max_range and fov",
                    ));
                }
            }
            (PlannerSpec::Search(_), SensorModel::Binary { .. }) => {}
            // The person sensor is the planner's own.
            (PlannerSpec::Follow(_), _) => {}
            (PlannerSpec::Tracking(_), _) => return Err(key.problem("the tracking planner needs a \"linear_fov\" sensor")),
            (PlannerSpec::Search(_), _) => return Err(key.problem("the search planner needs a \"binary\" sensor")),
        }
    }
    Ok(())
}

/// Names end up in folder names and reports: keep them to safe
/// characters.
fn name(top: &Key, given: Option<&str>, file_stem: Option<&str>) -> Checked<String> {
    let key = top.field("name");
    let ok = |s: &str| {
        !s.is_empty()
            && s.len() <= 100
            && !s.starts_with('.')
            && s.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
    };
    let rule = "letters, digits, '-', '_' and '.' only, at most 100, not starting with '.'";
    match (given, file_stem) {
        (Some(n), _) if ok(n) => Ok(n.to_owned()),
        (Some(n), _) => Err(key.problem(format!("must be {rule}, got \"{n}\""))),
        (None, Some(stem)) if ok(stem) => Ok(stem.to_owned()),
        (None, stem) => Err(key.problem(format!(
            "is required: the file name {:?} cannot serve as the scenario's name ({rule})",
            stem.unwrap_or("")
        ))),
    }
}

struct Run {
    steps: Step,
    seed: u64,
    clock: ClockMode,
    rate: Option<f64>,
    step_timeout_ms: u64,
}

fn run(key: &Key, raw: &RawRun, over: &Overrides) -> Checked<Run> {
    let steps = match over.steps {
        Some(s) => check::int_in(&key.field("steps"), i64::from(s), 1, i64::from(MAX_STEPS))
            .map_err(|p| p.key.problem(format!("{} (from the command line)", p.reason)))?,
        None => check::int_in(&key.field("steps"), raw.steps, 1, i64::from(MAX_STEPS))?,
    };
    let clock = match raw.clock.as_deref() {
        None | Some("lockstep") => ClockMode::Lockstep,
        Some("realtime") => ClockMode::Realtime,
        Some(other) => {
            return Err(check::unknown(
                &key.field("clock"),
                "clock",
                other,
                &["lockstep", "realtime"],
            ))
        }
    };
    let rate_key = key.field("rate");
    // `--rate` replaces the file's, as `--steps` does.
    let rate = match (over.rate, raw.rate) {
        (Some(r), _) => Some(
            check_rate(r).map_err(|e| rate_key.problem(format!("{e} (from the command line)")))?,
        ),
        (None, Some(r)) => Some(check_rate(r).map_err(|e| rate_key.problem(e.to_string()))?),
        (None, None) => None,
    };
    if clock == ClockMode::Realtime && rate.is_none() {
        return Err(rate_key
            .problem("is required for clock \"realtime\" (steps per second, e.g. rate = 10)"));
    }
    let step_timeout_ms = match raw.step_timeout_ms {
        None => DEFAULT_STEP_TIMEOUT_MS,
        Some(ms) => {
            to_u64(check::int_in(&key.field("step_timeout_ms"), ms, 1, MAX_STEP_TIMEOUT_MS)?)
        }
    };
    Ok(Run {
        steps: to_u32(steps),
        seed: over.seed.or(raw.seed).unwrap_or(0),
        clock,
        rate,
        step_timeout_ms,
    })
}

fn field(key: &Key, raw: &RawField) -> Checked<GridSpec> {
    let extent = |name: &str, [lo, hi]: [f64; 2]| -> Checked<()> {
        let k = key.field(name);
        check::point(&k, [lo, hi])?;
        if lo < hi {
            Ok(())
        } else {
            Err(k.problem(format!("must be [min, max] with min < max, got [{lo}, {hi}]")))
        }
    };
    extent("x", raw.x)?;
    extent("y", raw.y)?;
    let cap = i64::from(MAX_CELLS_PER_AXIS);
    let nx = check::int_in(&key.field("nx"), raw.nx, 1, cap)?;
    let ny = check::int_in(&key.field("ny"), raw.ny, 1, cap)?;
    Ok(GridSpec {
        x_min: raw.x[0],
        x_max: raw.x[1],
        y_min: raw.y[0],
        y_max: raw.y[1],
        nx: to_u32(nx),
        ny: to_u32(ny),
    })
}

fn estimation(
    key: &Key,
    raw: Option<&RawEstimation>,
) -> Checked<(Vec<EstimatorKind>, FifoOptions, Prior)> {
    let known: Vec<&str> = EstimatorKind::ALL.iter().map(EstimatorKind::name).collect();
    let estimators = match raw.and_then(|r| r.estimators.as_ref()) {
        None => vec![EstimatorKind::Lifo],
        Some(names) => {
            let list_key = key.field("estimators");
            if names.is_empty() {
                return Err(list_key.problem(format!(
                    "must list at least one estimator (known: {})",
                    known.join(", ")
                )));
            }
            let mut kinds = Vec::with_capacity(names.len());
            for (i, n) in names.iter().enumerate() {
                let k = list_key.index(i);
                let kind = EstimatorKind::from_name(n)
                    .ok_or_else(|| check::unknown(&k, "estimator", n, &known))?;
                if kinds.contains(&kind) {
                    return Err(k.problem(format!("\"{n}\" is listed twice")));
                }
                kinds.push(kind);
            }
            kinds
        }
    };
    let prior = planning::prior(&key.field("prior"), raw.and_then(|r| r.prior.as_ref()))?;
    let fifo = match raw.and_then(|r| r.fifo.as_ref()) {
        None => FifoOptions::default(),
        Some(_) if !estimators.iter().any(EstimatorKind::is_fifo) => {
            return Err(key.field("fifo").problem(
                "sets FIFO options, but `estimators` does not list \"fifo\" or \"fifo-pf\"",
            ))
        }
        Some(f) => FifoOptions {
            trimming: f.trimming.unwrap_or(FifoOptions::default().trimming),
            window: f
                .window
                .map(|w| {
                    check::int_in(&key.field("fifo").field("window"), w, 1, i64::from(MAX_STEPS))
                })
                .transpose()?
                .map(to_u32),
        },
    };
    Ok((estimators, fifo, prior))
}

/// `[estimation] cbdf = { rounds = R }`: consensus rounds per step
/// (ALGORITHMS.md section 5, default 10); only with "cbdf" listed.
fn cbdf_rounds(key: &Key, raw: Option<&RawEstimation>, estimators: &[EstimatorKind]) -> Checked<u32> {
    match raw.and_then(|r| r.cbdf.as_ref()) {
        None => Ok(DEFAULT_CBDF_ROUNDS),
        Some(_) if !estimators.contains(&EstimatorKind::Cbdf) => {
            Err(key.field("cbdf").problem("sets CbDF options, but `estimators` does not list \"cbdf\""))
        }
        Some(c) => match c.rounds {
            None => Ok(DEFAULT_CBDF_ROUNDS),
            Some(r) => check::int_in(&key.field("cbdf").field("rounds"), r, 1, i64::from(protocol::validate::MAX_ROUNDS)).map(to_u32),
        },
    }
}

/// ALGORITHMS.md section 5.
pub const DEFAULT_CBDF_ROUNDS: u32 = 10;

/// With `--steps` given, listed steps past the new end are dropped rather
/// than refused, so a shorter trial run of a config needs no edit.
fn pdf_steps(
    key: &Key,
    raw: Option<&RawRecord>,
    steps: Step,
    steps_overridden: bool,
) -> Checked<Vec<Step>> {
    let Some(list) = raw.and_then(|r| r.pdf_steps.as_ref()) else {
        return Ok(vec![steps]);
    };
    let list_key = key.field("pdf_steps");
    let mut out = BTreeSet::new();
    for (i, &s) in list.iter().enumerate() {
        if steps_overridden && s > i64::from(steps) {
            continue;
        }
        out.insert(to_u32(check::int_in(&list_key.index(i), s, 1, i64::from(steps))?));
    }
    Ok(out.into_iter().collect())
}

fn check_count(key: &Key, n: usize, max: usize, what: &str) -> Checked<()> {
    if n <= max {
        Ok(())
    } else {
        Err(key.problem(format!("{n} {what}; at most {max} are supported")))
    }
}

// Conversions of values already range-checked to fit.
fn to_u32(v: i64) -> u32 {
    u32::try_from(v).expect("range-checked to fit u32")
}
fn to_u64(v: i64) -> u64 {
    u64::try_from(v).expect("range-checked to be non-negative")
}
