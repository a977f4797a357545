//! The model types both sides of every boundary share: which estimators a
//! robot runs, how the filters believe a target moves, and the FIFO options.
//! No message direction owns them; the wire modules and the filters import
//! them from here.

use serde::{Deserialize, Serialize};

use crate::Vec2;

/// Which distributed estimator an agent runs. Every agent of a swarm runs
/// the same list, so their buffers can be matched by kind.
///
/// Variant order is the wire format (postcard is positional): new kinds go
/// at the end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum EstimatorKind {
    /// Latest-In-and-Full-Out with the grid filter (ALGORITHMS.md section 3).
    Lifo,
    /// Full-In-and-Full-Out with track lists and the grid filter (section 4).
    Fifo,
    /// LIFO's buffers and fusion schedule with an SIR particle filter
    /// (dissertation Algorithm 1) in place of the grid filter.
    LifoPf,
    /// FIFO's buffers, track lists and fusion schedule with an SIR particle
    /// filter in place of the grid filter.
    FifoPf,
    /// Consensus on PDFs (ALGORITHMS.md section 5): each robot fuses only its own
    /// reading, then averages its PDF with its neighbours' for a number of
    /// rounds every step.
    Cbdf,
}

impl EstimatorKind {
    pub const ALL: [EstimatorKind; 5] =
        [EstimatorKind::Lifo, EstimatorKind::Fifo, EstimatorKind::LifoPf, EstimatorKind::FifoPf, EstimatorKind::Cbdf];

    /// The name in configs, `estimates.csv` and `pdf/`.
    pub fn name(&self) -> &'static str {
        match self {
            EstimatorKind::Lifo => "lifo",
            EstimatorKind::Fifo => "fifo",
            EstimatorKind::LifoPf => "lifo-pf",
            EstimatorKind::FifoPf => "fifo-pf",
            EstimatorKind::Cbdf => "cbdf",
        }
    }

    /// Whether it exchanges FIFO buffers and track lists (and so takes
    /// [`FifoOptions`]).
    pub fn is_fifo(&self) -> bool {
        matches!(self, EstimatorKind::Fifo | EstimatorKind::FifoPf)
    }

    /// Whether its Bayes filter is the particle filter rather than the grid.
    pub fn is_particle(&self) -> bool {
        matches!(self, EstimatorKind::LifoPf | EstimatorKind::FifoPf)
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// The filters' model of how a target moves from one step to the next:
/// `x(k+1) = x(k) + drift + w`, `w ~ N(0, sigma^2 I)`. A static target has
/// zero drift and zero sigma, which makes prediction the identity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TargetModel {
    pub drift: Vec2,
    pub sigma: f64,
}

impl TargetModel {
    pub const STATIC: TargetModel = TargetModel { drift: Vec2::new(0.0, 0.0), sigma: 0.0 };

    pub fn is_static(&self) -> bool {
        self.drift == Vec2::default() && self.sigma == 0.0
    }
}

/// FIFO options (ALGORITHMS.md section 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct FifoOptions {
    /// Remove pairs every robot holds or has fused (Algorithms 6-7).
    /// Theorem 3: the estimates are the same either way.
    pub trimming: bool,
    /// Remark 3: keep only pairs of the last `window` steps (off = `None`);
    /// dropped pairs are counted.
    pub window: Option<u32>,
}

impl Default for FifoOptions {
    fn default() -> Self {
        Self { trimming: true, window: None }
    }
}
