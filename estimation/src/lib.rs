//! What a robot believes and how it fuses what it hears: sensor models,
//! the grid and particle filters, LIFO- and FIFO-DBF with their buffers and
//! track lists, consensus on PDFs (CbDF), and the one summary of a PDF
//! every reporter uses. The centralised baseline runs the same code.
//!
//! This crate sees readings and what arrived, never the topology, the
//! transport or the truth (Cargo keeps it so: it depends on `protocol`
//! alone). docs/ALGORITHMS.md maps each piece to the dissertation.

pub mod belief;
pub mod central;
pub mod consensus;
pub mod dbf;
pub mod estimator;
mod fastmath;
pub mod filter;
pub mod kinds;
pub mod person;
pub mod sensor;
