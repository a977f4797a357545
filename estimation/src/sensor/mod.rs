//! Sensor models of ALGORITHMS.md section 2a: drawing a reading from the truth
//! ([`observe`]) and scoring a reading against a hypothesis
//! ([`likelihood`], [`log_likelihood`]).
//!
//! Both directions live here, side by side, so that the noise a simulated
//! sensor adds and the noise the filters assume are one and the same model.
//! Every robot evaluates every other robot's readings with that robot's
//! [`SensorSpec`](protocol::sensor::SensorSpec), so the densities are
//! normalised: likelihoods of different sensors must multiply correctly.

mod angle;
mod domain;
mod gaussian;
mod likelihood;
mod map;
mod observe;
mod rng;
mod validate;

pub use angle::wrap_angle;
pub use domain::in_domain;
pub use likelihood::{fits, likelihood, log_likelihood};
pub use map::{add_log_likelihood, log_likelihood_rows, LikelihoodRows};
pub use observe::observe;
pub use rng::agent_rng;
pub use validate::{validate, SensorError};
