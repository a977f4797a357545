//! The simulated world: the ground truth of every step. Targets, obstacles
//! and scripted robots follow [`Motion`]s, so their state at step `k` is a
//! pure function of `k`; a planned robot is wherever its last accepted move
//! took it ([`World::drive`]). A target whose path depends on where it has
//! been (motion modes, process noise: [`truth`]) is simulated once, when
//! the world is made, from the scenario and its run seed.

mod motion;
pub mod obstacle;
pub mod people;
pub mod tasks;
pub mod truth;
pub mod web_person;

use protocol::{Pose, Step, Vec2};

pub use motion::{wrap_angle, Direction, Motion};
pub use truth::{Field, TruthNoise};

use crate::scenario::Scenario;

/// The true state of one step.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldState {
    pub step: Step,
    /// Robot `i`'s pose, used for that step's sensing (`robots.csv`).
    pub robots: Vec<Pose>,
    /// Target `t`'s position (`truth.csv`).
    pub targets: Vec<Vec2>,
    /// Obstacle `o`'s centre (`obstacles.csv`).
    pub obstacles: Vec<Vec2>,
    /// Person `p`'s positions at the step's sensor samples, the last at
    /// the step itself (`people.csv`).
    pub people: Vec<Vec<Vec2>>,
}

/// Every robot's and target's path.
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    robots: Vec<Motion>,
    targets: Vec<TargetPath>,
    obstacles: Vec<Motion>,
    people: Option<people::PeopleSpec>,
    /// The current pose of each planned robot (`None`: scripted).
    planned: Vec<Option<Pose>>,
}

/// A target's true path: its motion as a function of the step, or the
/// positions of steps `1..=steps` simulated in advance.
#[derive(Debug, Clone, PartialEq)]
enum TargetPath {
    Scripted(Motion),
    Simulated(Vec<Vec2>),
}

impl TargetPath {
    fn of(scenario: &Scenario, t: usize) -> Self {
        let spec = &scenario.targets[t];
        let field = Field::of(&scenario.grid);
        let steps = scenario.steps;
        match (&spec.motion, spec.noise) {
            (Motion::Modes { at, modes, field }, noise) => {
                let noise = |k| noise.map_or(Vec2::default(), |n| truth::noise_at(scenario.seed, t, n.sigma, k));
                Self::Simulated(truth::modes_track(field, *at, modes, steps, noise).into_iter().map(|(p, _)| p).collect())
            }
            (path, Some(n)) => Self::Simulated(truth::noisy_track(
                &field,
                steps,
                |k| path.position_at(k),
                |k| truth::noise_at(scenario.seed, t, n.sigma, k),
            )),
            (path, None) => Self::Scripted(path.clone()),
        }
    }

    /// Where it is at `step` (a simulated path holds its first position
    /// before step 1 and its last after the last step).
    fn at(&self, step: Step) -> Vec2 {
        match self {
            Self::Scripted(m) => m.position_at(step),
            Self::Simulated(track) => {
                let i = (step.max(1) as usize).min(track.len()).saturating_sub(1);
                track.get(i).copied().unwrap_or_default()
            }
        }
    }
}

impl World {
    pub fn new(scenario: &Scenario) -> Self {
        Self {
            robots: scenario.robots.iter().map(|r| r.motion.clone()).collect(),
            targets: (0..scenario.targets.len()).map(|t| TargetPath::of(scenario, t)).collect(),
            obstacles: scenario.obstacles.iter().map(|o| o.motion.clone()).collect(),
            people: scenario.people.clone(),
            planned: scenario.robots.iter().map(|r| r.planned.then(|| r.motion.pose_at(1))).collect(),
        }
    }

    /// Moves planned robot `i` to `pose` for the steps after this one.
    /// Scripted robots ignore it.
    pub fn drive(&mut self, i: usize, pose: Pose) {
        if let Some(Some(current)) = self.planned.get_mut(i) {
            *current = pose;
        }
    }

    pub fn is_planned(&self, i: usize) -> bool {
        matches!(self.planned.get(i), Some(Some(_)))
    }

    pub fn n_robots(&self) -> usize {
        self.robots.len()
    }

    pub fn n_targets(&self) -> usize {
        self.targets.len()
    }

    /// Robot `i`'s pose at `step`.
    ///
    /// # Panics
    /// If `i` is not a robot of the scenario.
    pub fn robot_pose(&self, i: usize, step: Step) -> Pose {
        self.planned[i].unwrap_or_else(|| self.robots[i].pose_at(step))
    }

    /// Target `t`'s position at `step`.
    ///
    /// # Panics
    /// If `t` is not a target of the scenario.
    pub fn target_position(&self, t: usize, step: Step) -> Vec2 {
        self.targets[t].at(step)
    }

    /// Everything true at `step`.
    pub fn state(&self, step: Step) -> WorldState {
        WorldState {
            step,
            robots: (0..self.robots.len()).map(|i| self.robot_pose(i, step)).collect(),
            targets: self.targets.iter().map(|p| p.at(step)).collect(),
            obstacles: self.obstacles.iter().map(|m| m.position_at(step)).collect(),
            people: self.people.iter().map(|p| people::samples_at(p, step)).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config;

    #[test]
    fn state_follows_the_scripts() {
        let s = config::parse(
            r#"
            [run]
            steps = 10
            [field]
            x = [0, 100]
            y = [0, 100]
            nx = 10
            ny = 10
            [network]
            topology = "ring"
            [[targets]]
            motion = { kind = "linear", start = [10, 10], velocity = [1, 2] }
            [[robots]]
            sensor = { kind = "range", sigma = 1 }
            motion = { kind = "static", at = [5, 5], heading = 0.5 }
            [[robots]]
            sensor = { kind = "bearing", sigma = 0.1 }
            motion = { kind = "circle", center = [50, 50], radius = 10, period = 4 }
            "#,
            std::path::Path::new("inline.toml"),
        )
        .unwrap();
        let w = World::new(&s);
        assert_eq!((w.n_robots(), w.n_targets()), (2, 1));
        let st = w.state(3);
        assert_eq!(st.step, 3);
        assert_eq!(st.targets, vec![Vec2::new(12.0, 14.0)]);
        assert_eq!(st.robots[0], Pose { x: 5.0, y: 5.0, theta: 0.5 });
        assert!(st.robots[1].position().dist(Vec2::new(40.0, 50.0)) < 1e-9);
        assert_eq!(w.state(3), st, "the same step gives the same state");
        assert_eq!(w.robot_pose(1, 3), st.robots[1]);
        assert_eq!(w.target_position(0, 3), st.targets[0]);
    }
}
