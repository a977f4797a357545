//! The follow mission (chapter 5): the robot's own noisy readings of the
//! person at the sensor's rate, every estimator of Tables 5.1-5.2 on them
//! side by side (UKF-uniform, UKF-turn, IMM-UKF, PIMM-UKF), and the
//! human-following NMPC on the PIMM-UKF's prediction, or, without
//! prediction, on its current estimate held over the horizon. With
//! several robots on one person, each fuses the readings its in-neighbours
//! sent with its own (`estimation::person::shared`).

use nalgebra::Vector2;
use protocol::orchestrator_to_agent::Tick;
use protocol::people::{FollowSpec, PersonEstimate, PersonEstimator, PersonPair, PersonReport};
use protocol::planning::{ObstacleSpec, SqpOptions};
use protocol::Vec2;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};

use super::obstacles::Obstacles;
use super::{Decided, Extra};
use estimation::person::ukf::UtParams;
use estimation::person::shared::{Samples, Shared};
use estimation::person::{PersonParams, State, Which};
use planning::follow::{FollowParams, FollowPlanner, PersonRef};
use planning::follow_safety::Reach;
use planning::{Robot, RobotState};

/// Acceleration noise of the fast tracker beside the bank: large enough
/// that it turns with a person who walks back within a second, where the
/// bank's estimate (1.5e-2) runs on past them by more than a metre.
const FAST_ACCEL: f64 = 2.0;

/// Keeps the mission's sensor draws apart from the target sensor's.
const PERSON_STREAM: u64 = 0x5045_5253_4f4e_0001;

pub(super) struct Follow {
    planner: FollowPlanner,
    spec: FollowSpec,
    /// The bank and the fast tracker (the safety layer's second centre),
    /// on the own readings and the in-neighbours'.
    filters: Shared,
    agent: u16,
    rng: StdRng,
    obstacles: Obstacles,
}

fn which(e: PersonEstimator) -> Which {
    match e {
        PersonEstimator::UkfUniform => Which::UkfUniform,
        PersonEstimator::UkfTurn => Which::UkfTurn,
        PersonEstimator::ImmUkf => Which::ImmUkf,
        PersonEstimator::PimmUkf => Which::PimmUkf,
    }
}

fn reference(s: &State) -> PersonRef {
    PersonRef { position: Vector2::new(s[0], s[2]), speed: s[1].hypot(s[3]) }
}

impl Follow {
    pub(super) fn new(robot: Robot, spec: &FollowSpec, sqp: &SqpOptions, obstacles: &[ObstacleSpec], seed: u64, agent: u16) -> Self {
        let f = spec.filter;
        let samples = spec.sensor.samples.max(1);
        let params = PersonParams {
            t: robot.dt / f64::from(samples),
            accel: f.accel,
            turn: f.turn,
            mismatch: f.mismatch,
            mismatch_accel: f.accel,
            mismatch_turn: PersonParams::default().mismatch_turn,
            meas: f.meas,
            stay: f.stay,
            ut: UtParams { alpha: f.alpha, beta: f.beta, kappa: f.kappa },
        };
        let follow = FollowParams {
            horizon: usize::try_from(spec.horizon).unwrap_or(5).max(1),
            q1: spec.q1,
            q2: spec.q2,
            q3: spec.q3,
            comfort: spec.comfort,
            safe: spec.safe + spec.safe_margin,
            obstacle_clearance: spec.obstacle_clearance,
            sqp: super::sqp(sqp),
            ..FollowParams::default()
        };
        Self {
            planner: FollowPlanner::new(robot, follow),
            spec: *spec,
            filters: Shared::new(params, FAST_ACCEL, agent),
            agent,
            rng: estimation::sensor::agent_rng(seed ^ PERSON_STREAM, agent),
            obstacles: Obstacles::new(obstacles, robot.dt),
        }
    }

    /// The robot's readings of the person this step: each sample within
    /// range, with the sensor's noise.
    fn read(&mut self, tick: &Tick, state: &RobotState) -> Vec<Option<Vec2>> {
        let Some(samples) = tick.people.get(usize::from(self.spec.person)) else { return Vec::new() };
        let s = self.spec.sensor;
        samples
            .iter()
            .map(|p| {
                let in_range = s.max_range.is_none_or(|r| (p.x - state.x).hypot(p.y - state.y) <= r);
                in_range.then(|| {
                    let (a, b): (f64, f64) = (StandardNormal.sample(&mut self.rng), StandardNormal.sample(&mut self.rng));
                    Vec2::new(p.x + s.sigma * a, p.y + s.sigma * b)
                })
            })
            .collect()
    }

    /// Plans step `k` on the own readings of the step and `heard`, the
    /// in-neighbours' person pairs of step `k - 1`; returns the plan, the
    /// report and the own pair for the neighbours.
    pub(super) fn step(&mut self, state: &RobotState, tick: &Tick, heard: &[PersonPair]) -> (Decided, PersonReport, PersonPair) {
        let k = tick.header.step;
        let readings = self.read(tick, state);
        let samples = |s: &[Option<Vec2>]| -> Samples { s.iter().map(|z| z.map(|z| [z.x, z.y])).collect() };
        let heard: Vec<(u16, Samples)> = heard
            .iter()
            .filter(|p| p.person == self.spec.person && p.step + 1 == k && p.agent != self.agent)
            .map(|p| (p.agent, samples(&p.samples)))
            .collect();
        let filters = self.filters.step(&heard, samples(&readings));
        let bank = filters.as_ref().map(|f| &f.bank);
        let fast = filters.as_ref().map(|f| &f.fast);
        let h = self.planner.params().horizon;
        let substeps = usize::try_from(self.spec.sensor.samples.max(1)).unwrap_or(1);
        let mut estimates = Vec::new();
        let mut refs = Vec::new();
        let mut reach = None;
        if let Some(bank) = bank {
            // The safety layer's set: around the estimate it plans on and
            // the fast tracker's, grown by the safe distance and the margin
            // for their error.
            let now = bank.estimate(Which::PimmUkf);
            let mut centres = vec![Vector2::new(now[0], now[2])];
            centres.extend(fast.map(|f| {
                let x = f.estimate().0;
                Vector2::new(x[0], x[2])
            }));
            let p = self.planner.params();
            reach = Some(Reach { centres, radius: p.safe, speed: p.person_speed });
            for e in PersonEstimator::ALL {
                let w = which(e);
                let pred = bank.predict(w, h, substeps);
                estimates.push(PersonEstimate {
                    estimator: e,
                    state: bank.estimate(w),
                    turn_probability: bank.turn_probability(w),
                    predicted: pred.iter().skip(1).map(|s| Vec2::new(s[0], s[2])).collect(),
                });
                if e == PersonEstimator::PimmUkf {
                    refs = if self.spec.prediction {
                        pred.iter().skip(1).map(reference).collect()
                    } else {
                        vec![reference(&bank.estimate(w)); h]
                    };
                }
            }
        }
        let obstacles = self.obstacles.update(&tick.obstacles);
        let fp = self.planner.plan(state, &refs, &obstacles, reach.as_ref());
        let own = PersonPair { agent: self.agent, step: k, person: self.spec.person, samples: readings.clone() };
        let report = PersonReport { person: self.spec.person, readings: readings.into_iter().flatten().collect(), estimates };
        (Decided { plan: fp.plan, extra: Extra::default() }, report, own)
    }
}
