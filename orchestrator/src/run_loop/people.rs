//! The people files of a step (`people.csv`, `person_estimates.csv`,
//! `person_predictions.csv`, `follow.csv`), and the follower's safety on
//! the record: a step closer to the person than the safe distance is a
//! `person_breach` event (the planned robots' obstacle collisions are
//! already `collision` events).

use protocol::planning::PlannerSpec;
use record::people::{EstimateRow, FollowRow, PeopleRecord, PersonRow, PredictionRow};
use record::{Record, RecordError};
use serde_json::json;

use super::observe::{Observer, StepView};

pub struct PeopleRows {
    pub file: PeopleRecord,
    /// Seconds between two sensor samples.
    pub sample_dt: f64,
    /// Seconds per step.
    pub dt: f64,
    /// The follow planner's safe distance, if robots follow.
    pub safe: Option<f64>,
    /// The previous step's person positions, for the speed at step 1.
    previous: Vec<Option<protocol::Vec2>>,
}

impl PeopleRows {
    pub fn new(file: PeopleRecord, scenario: &crate::scenario::Scenario) -> Option<Self> {
        let spec = scenario.people.as_ref()?;
        let safe = scenario.planning.and_then(|p| match p.planner {
            PlannerSpec::Follow(f) => Some(f.safe),
            _ => None,
        });
        Some(Self { file, sample_dt: spec.dt / f64::from(spec.samples.max(1)), dt: spec.dt, safe, previous: Vec::new() })
    }
}

impl Observer for PeopleRows {
    fn step(&mut self, v: &StepView<'_>, record: &mut Record) -> Result<(), RecordError> {
        let k = v.k;
        let mut truth = Vec::new();
        self.previous.resize(v.state.people.len(), None);
        for (p, samples) in v.state.people.iter().enumerate() {
            let Some(&last) = samples.last() else { continue };
            let before = if samples.len() >= 2 { Some(samples[samples.len() - 2]) } else { self.previous[p] };
            let (vx, vy) = before.map_or((0.0, 0.0), |b| {
                let t = if samples.len() >= 2 { self.sample_dt } else { self.dt };
                ((last.x - b.x) / t, (last.y - b.y) / t)
            });
            self.previous[p] = Some(last);
            let person = u16::try_from(p).unwrap_or(u16::MAX);
            self.file.person(&PersonRow { step: k, person, x: last.x, y: last.y, vx, vy })?;
            truth.push((last, vx.hypot(vy)));
        }
        for (&agent, report) in v.reports {
            for pr in &report.people {
                for e in &pr.estimates {
                    let [px, vx, py, vy, omega] = e.state;
                    let estimator = e.estimator.name().to_owned();
                    self.file.estimate(&EstimateRow {
                        step: k, agent, person: pr.person, estimator: estimator.clone(), px, vx, py, vy, omega,
                        turn_probability: e.turn_probability,
                    })?;
                    for (i, q) in e.predicted.iter().enumerate() {
                        self.file.prediction(&PredictionRow { step: k, agent, person: pr.person, estimator: estimator.clone(), i: i + 1, x: q.x, y: q.y })?;
                    }
                }
            }
        }
        if let Some(safe) = self.safe {
            for p in v.planned {
                // The follower's person is the one its report is about.
                let person = v.reports.get(&p.agent).and_then(|r| r.people.first()).map_or(0, |r| r.person);
                let Some(&(at, speed)) = truth.get(usize::from(person)) else { continue };
                let pose = v.state.robots[usize::from(p.agent)];
                let distance = pose.position().dist(at);
                // The speed the robot moved at this step is the one the
                // plan of the step before left it with; `plan.speed` is
                // the speed after this step's input.
                let row = FollowRow { step: k, agent: p.agent, person, distance, robot_speed: p.speed_now, person_speed: speed, clearance: p.clearance };
                self.file.follow(&row)?;
                if distance < safe {
                    record.event(k, "person_breach", json!({ "agent": p.agent, "person": person, "distance": distance, "safe_distance": safe }))?;
                }
            }
        }
        self.file.flush()
    }
}
