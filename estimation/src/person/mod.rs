//! Estimating and predicting a person's motion (chapter 5): the UKF of
//! section 2.2.2 ([`ukf`]), the coordinated-turn and uniform-motion
//! models ([`models`]), IMM mixing of section 2.2.5 ([`imm`]) and the
//! PIMM-UKF with its multi-step prediction ([`pimm`]), and several
//! robots' readings fused ([`shared`]). f64 throughout,
//! nalgebra only.

pub mod imm;
pub mod models;
pub mod pimm;
pub mod shared;
pub mod ukf;

pub use pimm::{Bank, PersonParams, Pimm, State, Which};

#[cfg(test)]
mod shared_tests;
#[cfg(test)]
mod tests;
