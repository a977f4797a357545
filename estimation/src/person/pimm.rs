//! PIMM-UKF (sections 5.3.2-5.3.3): two IMM-UKFs on the same readings,
//! one on the state with the state estimator's noise (slow, smooth), one
//! on the mismatch-augmented state with large noise on the three mismatch
//! states (fast); the prediction runs each model forward from the state
//! estimator's estimate plus the mismatch estimator's correction
//! `h(d^j)` (Eq. 5.4b) and combines them by the mode probabilities
//! (Eq. 5.4a). Without the correction it is the IMM-UKF's prediction.
//!
//! [`Bank`] runs every estimator of Tables 5.1-5.2 side by side on the
//! same readings: UKF (uniform), UKF (turn), IMM-UKF and PIMM-UKF (whose
//! state estimator is that IMM-UKF).

use nalgebra::DVector;

use super::imm::{Imm, ImmParams};
use super::models::{self, Kind, Noise};
use super::ukf::UtParams;

/// Settings of the person filters (section 5.4.1's values by default).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PersonParams {
    /// Filter period, s (20 Hz).
    pub t: f64,
    /// Process noise of the state estimator (and of the mismatch
    /// estimator's original states): acceleration variance per axis.
    pub accel: f64,
    /// Turn-rate noise variance per filter step.
    pub turn: f64,
    /// The mismatch estimator's noise on the mismatch states (per second).
    pub mismatch: f64,
    /// The mismatch estimator's acceleration noise (faster tracking).
    pub mismatch_accel: f64,
    /// The mismatch estimator's noise on the turn-rate mismatch (per second).
    pub mismatch_turn: f64,
    /// Measurement noise variance per axis, m^2.
    pub meas: f64,
    pub stay: f64,
    pub ut: UtParams,
}

impl Default for PersonParams {
    fn default() -> Self {
        Self {
            t: 0.05,
            accel: 1.5e-2,
            turn: 1.5e-2,
            mismatch: 0.02,
            mismatch_accel: 1.5e-2,
            mismatch_turn: 1e-4,
            meas: 1.5,
            stay: 0.98,
            ut: UtParams::default(),
        }
    }
}

impl PersonParams {
    /// A uniform-motion UKF with acceleration noise `accel` instead of
    /// the state estimator's: with a large one it turns with the person
    /// within a few readings, noisier on straight runs (the follower's
    /// safety layer uses one beside the PIMM-UKF).
    pub fn uniform_ukf(&self, accel: f64, z: [f64; 2]) -> Imm {
        Imm::new(Self { accel, ..*self }.imm(&[Kind::Uniform], false), z)
    }

    fn imm(&self, kinds: &[Kind], augmented: bool) -> ImmParams {
        let accel = if augmented { self.mismatch_accel } else { self.accel };
        let noise = Noise { accel, turn: self.turn, mismatch: self.mismatch, mismatch_turn: self.mismatch_turn };
        ImmParams {
            t: self.t,
            kinds: kinds.to_vec(),
            augmented,
            noise: vec![noise; kinds.len()],
            stay: self.stay,
            r: [self.meas, 0.0, 0.0, self.meas],
            ut: self.ut,
            init_speed_sd: 1.5,
            init_turn_sd: 0.5,
            init_mismatch_sd: 0.3,
            floor: 1e-4,
        }
    }
}

/// A person's state `(px, vx, py, vy, omega)` at one future time.
pub type State = [f64; 5];

fn state(x: &DVector<f64>) -> State {
    [x[0], x[1], x[2], x[3], x[4]]
}

/// The PIMM-UKF.
#[derive(Clone, Debug)]
pub struct Pimm {
    /// The state estimator: the IMM-UKF.
    pub state: Imm,
    /// The mismatch estimator.
    pub mismatch: Imm,
}

impl Pimm {
    pub fn new(p: &PersonParams, z: [f64; 2]) -> Self {
        let kinds = [Kind::Turn, Kind::Uniform];
        Self { state: Imm::new(p.imm(&kinds, false), z), mismatch: Imm::new(p.imm(&kinds, true), z) }
    }

    pub fn step(&mut self, z: [f64; 2]) {
        self.state.step(z);
        self.mismatch.step(z);
    }

    /// One filter period with several readings ([`Imm::step_many`]).
    pub fn step_many(&mut self, zs: &[[f64; 2]]) {
        self.state.step_many(zs);
        self.mismatch.step_many(zs);
    }

    /// A filter period without a reading.
    pub fn predict_only(&mut self) {
        self.state.predict_only();
        self.mismatch.predict_only();
    }

    /// The combined mismatch estimate `(d1, d2, d3)`.
    pub fn mismatch_estimate(&self) -> [f64; 3] {
        let (x, _) = self.mismatch.estimate();
        [x[models::D1], x[models::D2], x[models::D3]]
    }

    /// Eq. 5.4 with the mismatch correction (`corrected`) or without (the
    /// IMM-UKF's prediction): the combined state now and after every
    /// `substeps` filter periods, `steps` times (so `steps + 1` states).
    pub fn predict(&self, steps: usize, substeps: usize, corrected: bool) -> Vec<State> {
        predict(&self.state, corrected.then_some(&self.mismatch), steps, substeps)
    }
}

/// Eq. 5.4 on `imm`'s modes, corrected by the mismatch of `mismatch`'s
/// mode of the same kind (none: uncorrected).
pub fn predict(imm: &Imm, mismatch: Option<&Imm>, steps: usize, substeps: usize) -> Vec<State> {
    let t = imm.params.t;
    let mut xs: Vec<DVector<f64>> = imm.modes.iter().map(|m| m.ukf.x.clone()).collect();
    let ds: Vec<[f64; 3]> = imm
        .modes
        .iter()
        .map(|m| {
            mismatch
                .and_then(|mm| mm.modes.iter().find(|n| n.kind == m.kind))
                .map_or([0.0; 3], |n| [n.ukf.x[models::D1], n.ukf.x[models::D2], n.ukf.x[models::D3]])
        })
        .collect();
    let combined = |xs: &[DVector<f64>]| {
        let mut s = [0.0; 5];
        for (x, mu) in xs.iter().zip(&imm.mu) {
            for (k, v) in s.iter_mut().enumerate() {
                *v += mu * x[k];
            }
        }
        s
    };
    let mut out = Vec::with_capacity(steps + 1);
    out.push(state(&imm.estimate().0));
    for _ in 0..steps {
        for _ in 0..substeps {
            for ((x, m), d) in xs.iter_mut().zip(&imm.modes).zip(&ds) {
                let mut y = models::step(m.kind, x, t);
                // h_s(d) of Eq. 5.4b.
                y[models::PX] += 0.5 * t * t * d[0];
                y[models::VX] += t * d[0];
                y[models::PY] += 0.5 * t * t * d[1];
                y[models::VY] += t * d[1];
                y[models::OMEGA] += t * d[2];
                *x = y;
            }
        }
        out.push(combined(&xs));
    }
    out
}

/// Every estimator of Tables 5.1-5.2 on the same readings.
#[derive(Clone, Debug)]
pub struct Bank {
    pub uniform: Imm,
    pub turn: Imm,
    pub pimm: Pimm,
}

/// The estimators, as named in the record.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Which {
    UkfUniform,
    UkfTurn,
    ImmUkf,
    PimmUkf,
}

impl Which {
    pub const ALL: [Which; 4] = [Which::UkfUniform, Which::UkfTurn, Which::ImmUkf, Which::PimmUkf];

    pub fn name(&self) -> &'static str {
        match self {
            Which::UkfUniform => "ukf-uniform",
            Which::UkfTurn => "ukf-turn",
            Which::ImmUkf => "imm-ukf",
            Which::PimmUkf => "pimm-ukf",
        }
    }
}

impl Bank {
    pub fn new(p: &PersonParams, z: [f64; 2]) -> Self {
        Self { uniform: Imm::new(p.imm(&[Kind::Uniform], false), z), turn: Imm::new(p.imm(&[Kind::Turn], false), z), pimm: Pimm::new(p, z) }
    }

    pub fn step(&mut self, z: [f64; 2]) {
        self.uniform.step(z);
        self.turn.step(z);
        self.pimm.step(z);
    }

    /// One filter period with several readings ([`Imm::step_many`]).
    pub fn step_many(&mut self, zs: &[[f64; 2]]) {
        self.uniform.step_many(zs);
        self.turn.step_many(zs);
        self.pimm.step_many(zs);
    }

    /// A filter period without a reading (the person out of range).
    pub fn predict_only(&mut self) {
        self.uniform.predict_only();
        self.turn.predict_only();
        self.pimm.predict_only();
    }

    /// Probability of the turn mode in one estimator (1 or 0 for the
    /// single models).
    pub fn turn_probability(&self, w: Which) -> f64 {
        match w {
            Which::UkfUniform => 0.0,
            Which::UkfTurn => 1.0,
            Which::ImmUkf | Which::PimmUkf => self.pimm.state.probability(Kind::Turn),
        }
    }

    /// The estimate of one estimator now (PIMM-UKF's is its state
    /// estimator's, the IMM-UKF's: the mismatch only enters predictions).
    pub fn estimate(&self, w: Which) -> State {
        let imm = match w {
            Which::UkfUniform => &self.uniform,
            Which::UkfTurn => &self.turn,
            Which::ImmUkf | Which::PimmUkf => &self.pimm.state,
        };
        state(&imm.estimate().0)
    }

    pub fn predict(&self, w: Which, steps: usize, substeps: usize) -> Vec<State> {
        match w {
            Which::UkfUniform => predict(&self.uniform, None, steps, substeps),
            Which::UkfTurn => predict(&self.turn, None, steps, substeps),
            Which::ImmUkf => self.pimm.predict(steps, substeps, false),
            Which::PimmUkf => self.pimm.predict(steps, substeps, true),
        }
    }
}
