//! The grid (histogram) filter of ALGORITHMS.md section 2: the field as a grid of
//! cells, a PDF as the mass of each cell, Bayes updates by sets of readings
//! and the one shared prediction step.
//!
//! Every estimator in the project (the agents' LIFO filters and the
//! centralised and consensus baselines) is built from these pieces, so that
//! differences between estimators come from what they fuse, never from how.
//! The one deliberate exception is [`particle`], the SIR particle filter
//! that the `-pf` estimators run in place of the grid; [`BayesFilter`] is
//! the shape both take for the DBFs.

// The modules are public so that callers may name either path
// (`filter::Grid` or `filter::grid::Grid`); the re-exports below are the
// short form.
pub mod bayes;
pub mod erf;
pub mod error;
pub mod grid;
mod kernel;
mod log_sum;
mod map_cache;
pub mod particle;
pub mod pdf;
pub mod predict;
pub mod prior;
pub mod update;

pub use bayes::{BayesFilter, GridFilter};
pub use erf::{erf, erfc, normal_interval};
pub use error::{Divergence, GridError, PdfError, PredictError};
pub use grid::Grid;
pub use map_cache::DEFAULT_BYTES as REPLAY_SUMS_BYTES;
pub use particle::{ParticleFilter, ParticleParams, ParticleSet, DEFAULT_PARTICLES};
pub use pdf::Pdf;
pub use predict::Predictor;
pub use update::{update, Observation};
