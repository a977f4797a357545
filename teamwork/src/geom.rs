//! A point in the plane.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct P2 {
    pub x: f64,
    pub y: f64,
}

impl P2 {
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    pub fn dist(self, o: P2) -> f64 {
        (self.x - o.x).hypot(self.y - o.y)
    }

    /// One step of length at most `step` from `self` towards `to`: `to`
    /// itself when it is that close.
    pub fn toward(self, to: P2, step: f64) -> P2 {
        let d = self.dist(to);
        if d <= step {
            return to;
        }
        let f = step / d;
        P2::new(self.x + (to.x - self.x) * f, self.y + (to.y - self.y) * f)
    }

    pub fn lerp(self, o: P2, f: f64) -> P2 {
        P2::new(self.x + (o.x - self.x) * f, self.y + (o.y - self.y) * f)
    }
}
