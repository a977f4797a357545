//! The obstacles as a planner sees them: shapes known from the start,
//! positions from every tick, velocities estimated from the last two
//! (Eq. 4.11a).

use nalgebra::Vector2;
use protocol::planning::{ObstacleShape, ObstacleSpec};
use protocol::Vec2;

use planning::barrier::{Obstacle, Shape};

pub(super) struct Obstacles {
    specs: Vec<ObstacleSpec>,
    previous: Option<Vec<Vec2>>,
    dt: f64,
}

impl Obstacles {
    pub(super) fn new(specs: &[ObstacleSpec], dt: f64) -> Self {
        Self { specs: specs.to_vec(), previous: None, dt }
    }

    /// This step's obstacles; a tick with the wrong number of positions
    /// gives none rather than mismatched shapes.
    pub(super) fn update(&mut self, positions: &[Vec2]) -> Vec<Obstacle> {
        if positions.len() != self.specs.len() {
            return Vec::new();
        }
        let previous = self.previous.replace(positions.to_vec());
        self.specs
            .iter()
            .zip(positions)
            .enumerate()
            .map(|(o, (spec, p))| {
                let velocity = match (&previous, spec.moving) {
                    (Some(prev), true) => Vector2::new(p.x - prev[o].x, p.y - prev[o].y) / self.dt,
                    _ => Vector2::zeros(),
                };
                let shape = match spec.shape {
                    ObstacleShape::Circle { radius } => Shape::Circle { radius },
                    ObstacleShape::Rectangle { width, height } => Shape::Rectangle { width, height },
                };
                Obstacle { shape, position: Vector2::new(p.x, p.y), velocity }
            })
            .collect()
    }
}
