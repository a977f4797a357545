//! `[tasks]`: a task run of chapter 6 (issue 16). One robot (the config's
//! only `[[robots]]` entry, `motion.kind = "static"` at its start) works
//! with a simulated person through one-agent and joint tasks in the field,
//! which must be the square `[0, side]^2`.

use protocol::teamwork::{AllocSolver, InferenceSpec, RobotKind, TaskKind, TaskSpec};
use protocol::{GridSpec, Vec2};
use serde::Deserialize;
use teamwork::person::{Choice, Motion as PersonMotion, PersonModel};
use teamwork::value::ValueModel;

use super::check::{self, Checked};
use super::key::Key;
use super::raw::RawPoint;
use crate::scenario::RobotSpec;
use crate::world::tasks::{Player, TaskRun};
use crate::world::Motion;

const ROBOTS: [&str; 4] = ["fixed", "reactive", "bayesian_predictive", "oracle_predictive"];
const SOLVERS: [&str; 2] = ["milp", "exhaustive"];
const CHOICES: [&str; 2] = ["team", "distance"];
const MOTIONS: [&str; 3] = ["bezier", "straight", "boltzmann"];
const PLAYERS: [&str; 3] = ["simulated", "web", "replay"];

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawTasks {
    pub robot: String,
    pub solver: Option<String>,
    /// Both agents' speed, m/s (default 1).
    pub speed: Option<f64>,
    /// Seconds per step (default 0.1).
    pub dt: Option<f64>,
    pub person: RawPoint,
    #[serde(default)]
    pub one_agent: Vec<RawPoint>,
    #[serde(default)]
    pub joint: Vec<RawPoint>,
    pub inference: Option<RawInference>,
    pub person_model: Option<RawPersonModel>,
    /// Who picks the person's next task: "simulated" (default), "web" (a
    /// person clicking in the live page; needs `--live`), "replay".
    pub player: Option<String>,
    /// replay: `[step, task]` pairs, as `tasks_choices.csv` has them.
    /// (A list, not `[i64; 2]`: serde's arrays take a longer list's head.)
    pub choices: Option<Vec<Vec<i64>>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawInference {
    pub beta: Option<f64>,
    pub gamma: Option<f64>,
    pub reward: Option<f64>,
    pub cost: Option<f64>,
    pub headings: Option<i64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPersonModel {
    /// "team" (default) or "distance"
    pub choice: Option<String>,
    /// The choice's rationality (default 1 per second, team; 1.05 per
    /// metre, distance).
    pub beta: Option<f64>,
    /// "bezier" (default), "straight" or "boltzmann"
    pub motion: Option<String>,
    /// bezier (default 0.5)
    pub bend: Option<f64>,
    /// boltzmann: the step's rationality (default 10)
    pub motion_beta: Option<f64>,
}

/// Validates `[tasks]` against the robots and the field; marks the robot as
/// moved by the run (not by its script).
pub(crate) fn tasks(key: &Key, raw: &RawTasks, robots: &mut [RobotSpec], grid: &GridSpec) -> Checked<TaskRun> {
    let robots_key = Key::root().field("robots");
    if robots.len() != 1 {
        return Err(robots_key.problem(format!("a task run has exactly one robot, got {}", robots.len())));
    }
    let Motion::Static { at, .. } = robots[0].motion.clone() else {
        return Err(robots_key.index(0).field("motion").field("kind").problem("a task run's robot is \"static\" at its start"));
    };
    let side = grid.x_max;
    if grid.x_min != 0.0 || grid.y_min != 0.0 || grid.y_max != side {
        return Err(Key::root().field("field").problem("a task run's field is a square [0, side] x [0, side]"));
    }
    let robot = match raw.robot.as_str() {
        "fixed" => RobotKind::Fixed,
        "reactive" => RobotKind::Reactive,
        "bayesian_predictive" => RobotKind::BayesianPredictive,
        "oracle_predictive" => RobotKind::OraclePredictive,
        other => return Err(check::unknown(&key.field("robot"), "robot", other, &ROBOTS)),
    };
    let solver = match raw.solver.as_deref().unwrap_or("milp") {
        "milp" => AllocSolver::Milp,
        "exhaustive" => AllocSolver::Exhaustive,
        other => return Err(check::unknown(&key.field("solver"), "solver", other, &SOLVERS)),
    };
    let speed = check::positive(&key.field("speed"), raw.speed.unwrap_or(1.0))?;
    let dt = check::positive(&key.field("dt"), raw.dt.unwrap_or(0.1))?;
    let inside = |k: &Key, p: RawPoint| -> Checked<Vec2> {
        let v = check::point(k, p)?;
        if (0.0..=side).contains(&v.x) && (0.0..=side).contains(&v.y) {
            Ok(v)
        } else {
            Err(k.problem(format!("({}, {}) is outside the field", v.x, v.y)))
        }
    };
    let person_start = inside(&key.field("person"), raw.person)?;
    let mut tasks = Vec::new();
    for (name, kind, list) in [("one_agent", TaskKind::One, &raw.one_agent), ("joint", TaskKind::Joint, &raw.joint)] {
        for (i, &p) in list.iter().enumerate() {
            tasks.push(TaskSpec { at: inside(&key.field(name).index(i), p)?, kind });
        }
    }
    if tasks.is_empty() || tasks.len() > protocol::teamwork::MAX_TASKS {
        return Err(key.problem(format!("1 to {} tasks (one_agent and joint), got {}", protocol::teamwork::MAX_TASKS, tasks.len())));
    }
    if solver == AllocSolver::Exhaustive && tasks.len() > 8 {
        return Err(key.field("solver").problem("exhaustive search takes at most 8 tasks"));
    }
    for i in 0..tasks.len() {
        for j in 0..i {
            if tasks[i].at.dist(tasks[j].at) < 1e-3 {
                return Err(key.problem(format!("tasks {j} and {i} are at the same place")));
            }
        }
    }
    let inference = inference(&key.field("inference"), raw.inference.as_ref())?;
    let person = person_model(&key.field("person_model"), raw.person_model.as_ref())?;
    let player = player(key, raw, tasks.len())?;
    robots[0].planned = true;
    Ok(TaskRun {
        robot,
        solver,
        inference,
        speed,
        dt,
        person_start,
        robot_start: at,
        side,
        tasks,
        person,
        player,
    })
}

fn player(key: &Key, raw: &RawTasks, tasks: usize) -> Checked<Player> {
    let kind = raw.player.as_deref().unwrap_or("simulated");
    if !PLAYERS.contains(&kind) {
        return Err(check::unknown(&key.field("player"), "player", kind, &PLAYERS));
    }
    check::only(key, "player", kind, &[("choices", raw.choices.is_some())], if kind == "replay" { &["choices"] } else { &[] })?;
    match kind {
        "web" => Ok(Player::Web),
        "replay" => {
            let list = raw.choices.as_ref().ok_or_else(|| key.field("choices").problem("a replay needs the person's choices"))?;
            let mut out = Vec::with_capacity(list.len());
            for (i, pair) in list.iter().enumerate() {
                let k = key.field("choices").index(i);
                let &[step, task] = pair.as_slice() else {
                    return Err(k.problem(format!("a choice is [step, task], got {} numbers", pair.len())));
                };
                let step = check::int_in(&k, step, 1, i64::from(u32::MAX))? as u32;
                let task = check::int_in(&k, task, 0, tasks as i64 - 1)? as usize;
                if out.last().is_some_and(|&(s, _)| s >= step) {
                    return Err(k.problem(format!("steps rise from choice to choice, got step {step} after {}", out.last().map_or(0, |c: &(u32, usize)| c.0))));
                }
                out.push((step, task));
            }
            Ok(Player::Replay(out))
        }
        _ => Ok(Player::Simulated),
    }
}

fn inference(key: &Key, raw: Option<&RawInference>) -> Checked<InferenceSpec> {
    let d = teamwork::value::InferenceModel::default();
    let Some(r) = raw else {
        return Ok(InferenceSpec { beta: d.beta, gamma: d.value.gamma, reward: d.value.reward, cost: d.value.cost, headings: d.headings as u32 });
    };
    let beta = check::non_negative(&key.field("beta"), r.beta.unwrap_or(d.beta))?;
    let gamma = check::in_left_open(&key.field("gamma"), r.gamma.unwrap_or(d.value.gamma), 0.0, 0.999_999, "(0, 0.999999]")?;
    let reward = check::finite(&key.field("reward"), r.reward.unwrap_or(d.value.reward))?;
    let cost = check::finite(&key.field("cost"), r.cost.unwrap_or(d.value.cost))?;
    let headings = check::int_in(&key.field("headings"), r.headings.unwrap_or(d.headings as i64), 4, 360)?;
    Ok(InferenceSpec { beta, gamma, reward, cost, headings: headings as u32 })
}

fn person_model(key: &Key, raw: Option<&RawPersonModel>) -> Checked<PersonModel> {
    let Some(r) = raw else { return Ok(PersonModel::default()) };
    let choice = match r.choice.as_deref().unwrap_or("team") {
        "team" => Choice::Team { beta: check::non_negative(&key.field("beta"), r.beta.unwrap_or(1.0))? },
        "distance" => Choice::Distance { beta: check::non_negative(&key.field("beta"), r.beta.unwrap_or(1.05))? },
        other => return Err(check::unknown(&key.field("choice"), "choice", other, &CHOICES)),
    };
    let motion = r.motion.as_deref().unwrap_or("bezier");
    check::only(key, "motion", motion, &[("bend", r.bend.is_some()), ("motion_beta", r.motion_beta.is_some())], match motion {
        "bezier" => &["bend"],
        "boltzmann" => &["motion_beta"],
        _ => &[],
    })?;
    let motion = match motion {
        "bezier" => PersonMotion::Bezier { bend: check::non_negative(&key.field("bend"), r.bend.unwrap_or(0.5))? },
        "straight" => PersonMotion::Straight,
        "boltzmann" => PersonMotion::Boltzmann {
            beta: check::non_negative(&key.field("motion_beta"), r.motion_beta.unwrap_or(10.0))?,
            headings: 32,
            value: ValueModel::default(),
        },
        other => return Err(check::unknown(&key.field("motion"), "person motion", other, &MOTIONS)),
    };
    Ok(PersonModel { choice, motion })
}
