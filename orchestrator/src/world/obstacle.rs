//! Obstacle geometry for the safety checks: the true distance from a point
//! to an obstacle's boundary (negative inside).

use protocol::planning::ObstacleShape;
use protocol::Vec2;

pub fn clearance(shape: ObstacleShape, centre: Vec2, p: Vec2) -> f64 {
    match shape {
        ObstacleShape::Circle { radius } => p.dist(centre) - radius,
        ObstacleShape::Rectangle { width, height } => {
            // Signed distance to an axis-aligned box.
            let qx = (p.x - centre.x).abs() - width / 2.0;
            let qy = (p.y - centre.y).abs() - height / 2.0;
            let outside = qx.max(0.0).hypot(qy.max(0.0));
            outside + qx.max(qy).min(0.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_to_circles_and_boxes() {
        let c = Vec2::new(1.0, 1.0);
        assert!((clearance(ObstacleShape::Circle { radius: 1.0 }, c, Vec2::new(4.0, 5.0)) - 4.0).abs() < 1e-12);
        let rect = ObstacleShape::Rectangle { width: 4.0, height: 2.0 };
        assert!((clearance(rect, c, Vec2::new(6.0, 1.0)) - 3.0).abs() < 1e-12);
        assert!((clearance(rect, c, Vec2::new(6.0, 6.0)) - 5.0).abs() < 1e-12, "corner: 3-4-5");
        assert!((clearance(rect, c, c) + 1.0).abs() < 1e-12, "inside: minus the distance to the nearest side");
    }
}
