//! What a robot's sensor is, as every robot knows it of every other robot
//! (ALGORITHMS.md section 2a): the noise model and the sensing domain.

use serde::{Deserialize, Serialize};

/// The noise model. Angles in radians, lengths in metres; `cov` matrices are
/// 2x2 row-major.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum SensorModel {
    /// `z = |x_g - x_s| + w`, `w ~ N(0, sigma^2)`.
    Range { sigma: f64 },
    /// `z = atan2(dy, dx) + w`, wrapped to (-pi, pi].
    Bearing { sigma: f64 },
    /// `z = x_g - x_s + w`, `w ~ N(0, cov)`.
    RangeBearing { cov: [f64; 4] },
    /// `z = x_g + w` (C = I), `w ~ N(0, cov)`.
    LinearFov { cov: [f64; 4] },
    /// `P(z=1 | x) = peak * exp(-0.5 d' S^-1 d)`, `d = x_g - x_s`.
    Binary { det_cov: [f64; 4], peak: f64 },
}

impl SensorModel {
    /// The name used in configs and in `run.json`.
    pub fn kind(&self) -> &'static str {
        match self {
            SensorModel::Range { .. } => "range",
            SensorModel::Bearing { .. } => "bearing",
            SensorModel::RangeBearing { .. } => "range_bearing",
            SensorModel::LinearFov { .. } => "linear_fov",
            SensorModel::Binary { .. } => "binary",
        }
    }
}

/// Where the sensor can see. Outside it reports "not detected".
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorDomain {
    /// Metres from the robot; `None` = unlimited.
    pub max_range: Option<f64>,
    /// Full angle in radians, centred on the heading; `None` = 360 degrees.
    pub fov: Option<f64>,
    /// Probability of a detection inside the domain.
    pub p_detect: f64,
}

impl Default for SensorDomain {
    fn default() -> Self {
        Self { max_range: None, fov: None, p_detect: 1.0 }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorSpec {
    pub model: SensorModel,
    pub domain: SensorDomain,
}

/// One reading of one target. A miss is information too (ALGORITHMS.md section 2a).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Reading {
    /// Nothing detected: outside the domain, missed, or a binary 0.
    Miss,
    /// Range, bearing, or a binary detection (1.0).
    Scalar(f64),
    /// 2-D offset (range_bearing) or position (linear_fov).
    Planar(crate::Vec2),
}

impl Reading {
    pub fn is_finite(&self) -> bool {
        match self {
            Reading::Miss => true,
            Reading::Scalar(z) => z.is_finite(),
            Reading::Planar(v) => v.is_finite(),
        }
    }
}
