//! Distributed Bayesian filtering by measurement dissemination (DBF.md
//! sections 3, 4 and 6): robots exchange state-measurement pairs, not PDFs,
//! and every robot runs its own grid filter on what reached it.
//!
//! [`LifoBuffer`] is the LIFO exchange (Algorithm 2); [`LifoDbf`] the filter
//! on top of it (section 3.3.2 for static targets, Algorithm 3 for moving
//! ones), for fixed networks. [`FifoBuffer`] and [`TrackList`] are the FIFO
//! exchange (Algorithms 4, 6 and 7); [`FifoDbf`] the filter on top of them
//! (Algorithm 5), for switching directed networks.

mod chain;
pub mod error;
pub mod fifo;
pub mod fifo_dbf;
mod fifo_outcome;
mod history;
mod intake;
pub mod lifo;
pub mod lifo_dbf;
mod track;
pub mod track_list;

#[cfg(test)]
mod fifo_tests;
#[cfg(test)]
mod testkit;
#[cfg(test)]
mod tests;

pub use error::{BufferError, BuildError, StepError};
pub use fifo::FifoBuffer;
pub use fifo_dbf::{FifoDbf, FifoLosses, FifoOutcome, Incoming, DEFAULT_REPLAY_DEPTH};
pub use lifo::LifoBuffer;
pub use lifo_dbf::{LifoDbf, Losses, StepOutcome};
pub use track_list::{TrackList, TrackListError};
