//! Distributed Bayesian filtering by measurement dissemination (DBF.md
//! sections 3 and 6): robots exchange state-measurement pairs, not PDFs,
//! and every robot runs its own grid filter on what reached it.
//!
//! [`LifoBuffer`] is the exchange (Algorithm 2); [`LifoDbf`] the filter on
//! top of it (section 3.3.2 for static targets, Algorithm 3 for moving
//! ones).

pub mod error;
mod history;
mod intake;
pub mod lifo;
pub mod lifo_dbf;
mod track;

#[cfg(test)]
mod tests;

pub use error::{BuildError, StepError};
pub use lifo::{BufferError, LifoBuffer};
pub use lifo_dbf::{LifoDbf, Losses, StepOutcome};
