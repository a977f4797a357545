//! The simulated world: the ground truth of every step. Targets, obstacles
//! and scripted robots follow [`Motion`]s, so their state at step `k` is a
//! pure function of `k`; a planned robot is wherever its last accepted move
//! took it ([`World::drive`]).

mod motion;
pub mod obstacle;

use protocol::{Pose, Step, Vec2};

pub use motion::{wrap_angle, Motion};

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
}

/// Every robot's and target's path.
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    robots: Vec<Motion>,
    targets: Vec<Motion>,
    obstacles: Vec<Motion>,
    /// The current pose of each planned robot (`None`: scripted).
    planned: Vec<Option<Pose>>,
}

impl World {
    pub fn new(scenario: &Scenario) -> Self {
        Self {
            robots: scenario.robots.iter().map(|r| r.motion).collect(),
            targets: scenario.targets.iter().map(|t| t.motion).collect(),
            obstacles: scenario.obstacles.iter().map(|o| o.motion).collect(),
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
        self.targets[t].position_at(step)
    }

    /// Everything true at `step`.
    pub fn state(&self, step: Step) -> WorldState {
        WorldState {
            step,
            robots: (0..self.robots.len()).map(|i| self.robot_pose(i, step)).collect(),
            targets: self.targets.iter().map(|m| m.position_at(step)).collect(),
            obstacles: self.obstacles.iter().map(|m| m.position_at(step)).collect(),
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
