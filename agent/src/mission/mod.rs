//! A planning robot's mission (ALGORITHMS.md section 8): its own kinematics and its
//! planner, run every step on what the robot itself believes. The
//! orchestrator sends the true pose each step and checks every move; the
//! robot keeps only what the orchestrator cannot know (its speed, its
//! planner's warm start, the obstacles' previous positions).

mod follow;
mod obstacles;
mod search;
pub mod teamwork;
mod tracking;

use std::time::Duration;

use protocol::agent_to_agent::TargetReading;
use protocol::orchestrator_to_agent::{AgentSpec, Tick};
use protocol::people::{PersonPair, PersonReport};
use protocol::planning::{Mission as MissionSpec, PlanReport, PlannerSpec, RobotModel, SqpOptions as SqpSpec};
use protocol::sensor::SensorModel;
use protocol::{Pose, Vec2};

use estimation::estimator::Estimator;
use estimation::filter::grid::Grid;
use planning::{Field, Limits, Model, Outcome, Plan, Robot, RobotState};

/// Why a mission cannot start.
#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    #[error("the {planner} planner needs a {needs} sensor, this robot has {has}")]
    Sensor { planner: &'static str, needs: &'static str, has: &'static str },
    #[error("the search plans on estimator {0:?}, which this agent does not run")]
    NoEstimator(protocol::model::EstimatorKind),
}

pub struct Mission {
    robot: Robot,
    speed: f64,
    planner: Planner,
    fallbacks: u32,
}

enum Planner {
    Tracking(tracking::Tracking),
    Search(search::Search),
    Follow(Box<follow::Follow>),
}

impl Mission {
    /// The mission of `spec`'s robot, if it has one.
    pub fn new(spec: &AgentSpec, grid: &Grid) -> Result<Option<Self>, MissionError> {
        let Some(m) = &spec.mission else { return Ok(None) };
        let robot = robot(m, grid);
        let sensor = spec.sensors[usize::from(spec.agent)];
        let planner = match (&m.planner, sensor.model) {
            (PlannerSpec::Tracking(t), SensorModel::LinearFov { cov }) => {
                Planner::Tracking(tracking::Tracking::new(robot, t, &m.sqp, cov, &sensor.domain))
            }
            (PlannerSpec::Search(s), SensorModel::Binary { det_cov, peak }) => {
                if !spec.estimators.contains(&s.estimator) {
                    return Err(MissionError::NoEstimator(s.estimator));
                }
                Planner::Search(search::Search::new(robot, s, &m.sqp, det_cov, peak, &m.obstacles))
            }
            // The person sensor is the mission's own; the target sensor stays.
            (PlannerSpec::Follow(f), _) => {
                Planner::Follow(Box::new(follow::Follow::new(robot, f, &m.sqp, &m.obstacles, spec.seed, spec.agent)))
            }
            (p, model) => {
                let needs = if matches!(p, PlannerSpec::Tracking(_)) { "linear_fov" } else { "binary" };
                return Err(MissionError::Sensor { planner: p.name(), needs, has: model.kind() });
            }
        };
        Ok(Some(Self { robot, speed: 0.0, planner, fallbacks: 0 }))
    }

    /// Plans step `tick.header.step` from the true pose of the tick and
    /// drives one step: the report says where to, what the robot
    /// believes of people, and its own readings of them for the
    /// neighbours (`heard`: theirs of the step before).
    pub fn step(
        &mut self,
        tick: &Tick,
        readings: &[TargetReading],
        estimators: &[Box<dyn Estimator>],
        grid: &Grid,
        heard: &[PersonPair],
    ) -> (PlanReport, Vec<PersonReport>, Vec<PersonPair>) {
        let state = RobotState { x: tick.pose.x, y: tick.pose.y, theta: tick.pose.theta, v: self.speed };
        let mut people = Vec::new();
        let mut own = Vec::new();
        let decided = match &mut self.planner {
            Planner::Tracking(t) => t.step(&state, readings),
            Planner::Search(s) => s.step(&state, tick, estimators, grid),
            Planner::Follow(f) => {
                let (decided, person, pair) = f.step(&state, tick, heard);
                people.push(person);
                own.push(pair);
                decided
            }
        };
        let next = self.robot.step(&state, decided.plan.input);
        self.speed = next.v;
        if !decided.plan.outcome.is_solved() {
            self.fallbacks += 1;
        }
        (report(&decided.plan, next, self.fallbacks, decided.extra), people, own)
    }
}

/// What a planner adds to the report besides its plan.
#[derive(Debug, Default)]
struct Extra {
    kalman: Option<protocol::planning::KalmanState>,
    pnd: Option<f64>,
    components: u32,
    localised: bool,
}

struct Decided {
    plan: Plan,
    extra: Extra,
}

fn report(plan: &Plan, next: RobotState, fallbacks: u32, extra: Extra) -> PlanReport {
    PlanReport {
        next: Pose { x: next.x, y: next.y, theta: estimation::sensor::wrap_angle(next.theta) },
        speed: next.v,
        input: plan.input,
        planned: plan.states.iter().map(|s| Vec2::new(s.x, s.y)).collect(),
        objective: plan.objective,
        fallback: match &plan.outcome {
            Outcome::Solved => None,
            Outcome::Fallback(reason) => Some(format!("{reason:?}")),
        },
        iterations: plan.iterations,
        solve_us: u32::try_from(plan.solve_time.as_micros()).unwrap_or(u32::MAX),
        fallbacks,
        kalman: extra.kalman,
        pnd: extra.pnd,
        components: extra.components,
        localised: extra.localised,
    }
}

fn robot(m: &MissionSpec, grid: &Grid) -> Robot {
    let k = m.kinematics;
    let l = k.limits;
    let g = grid.spec();
    Robot {
        model: match k.model {
            RobotModel::Unicycle => Model::Unicycle,
            RobotModel::SimpleUnicycle => Model::SimpleUnicycle,
        },
        limits: Limits { v_min: l.v_min, v_max: l.v_max, a_min: l.a_min, a_max: l.a_max, omega_max: l.omega_max },
        dt: k.dt,
        field: Field { x_min: g.x_min, x_max: g.x_max, y_min: g.y_min, y_max: g.y_max },
    }
}

fn sqp(s: &SqpSpec) -> planning::SqpOptions {
    planning::SqpOptions {
        max_iterations: s.max_iterations,
        tolerance: s.tolerance,
        time_limit: (s.time_limit_ms > 0).then(|| Duration::from_millis(u64::from(s.time_limit_ms))),
        ..planning::SqpOptions::default()
    }
}
