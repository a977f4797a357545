//! Small value types shared by every message.

use serde::{Deserialize, Serialize};

/// 0-based robot index, as in `run.json`.
pub type AgentId = u16;
/// 1-based step counter (0 = "before the first step").
pub type Step = u32;
/// 0-based target index.
pub type TargetId = u16;

/// Identifies one run; every service name and every message carries it, so
/// two swarms on one machine never hear each other.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct SwarmId(pub u64);

impl std::fmt::Display for SwarmId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:016x}", self.0)
    }
}

/// Who sent a message and for which step. `sender` is an [`AgentId`] or
/// [`Header::ORCHESTRATOR`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Header {
    pub swarm: SwarmId,
    pub sender: u16,
    pub step: Step,
}

impl Header {
    /// The sender id of the orchestrator (never a valid agent id).
    pub const ORCHESTRATOR: u16 = u16::MAX;
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vec2 {
    pub x: f64,
    pub y: f64,
}

impl Vec2 {
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
    pub fn dist(&self, other: Vec2) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }
}

/// A robot's position and heading (radians, counter-clockwise from +x).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

impl Pose {
    pub fn position(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }
}

/// The field and its histogram grid. Cell `(ix, iy)` spans
/// `[x_min + ix*dx, x_min + (ix+1)*dx)`; index `iy * nx + ix` in a PDF.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridSpec {
    pub x_min: f64,
    pub x_max: f64,
    pub y_min: f64,
    pub y_max: f64,
    pub nx: u32,
    pub ny: u32,
}

impl GridSpec {
    pub fn cells(&self) -> usize {
        self.nx as usize * self.ny as usize
    }
    pub fn dx(&self) -> f64 {
        (self.x_max - self.x_min) / f64::from(self.nx)
    }
    pub fn dy(&self) -> f64 {
        (self.y_max - self.y_min) / f64::from(self.ny)
    }
}
