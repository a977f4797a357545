//! The person's motion models of section 5.3.2: the coordinated turn
//! (Eq. 5.1) and uniform motion (Eq. 5.2) on the state
//! `(px, vx, py, vy, omega)`, and their mismatch-augmented forms on
//! `(px, vx, py, vy, omega, d1, d2, d3)`.

use nalgebra::{DMatrix, DVector};

pub const PX: usize = 0;
pub const VX: usize = 1;
pub const PY: usize = 2;
pub const VY: usize = 3;
pub const OMEGA: usize = 4;
/// Mismatch states of the augmented models.
pub const D1: usize = 5;
pub const D2: usize = 6;
pub const D3: usize = 7;

/// The fastest turn the models allow, rad/s. At 20 Hz a turn rate and
/// the same plus `2 pi / T` (126 rad/s) move a point alike, so an
/// unbounded rate can alias away and never come back; half a turn per
/// second is more than a walking person turns.
pub const MAX_TURN: f64 = std::f64::consts::PI;

/// Which of the two kinematic models.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Eq. 5.1.
    Turn,
    /// Eq. 5.2.
    Uniform,
}

/// `sin(w T) / w` and `(1 - cos(w T)) / w`, by their series near `w = 0`
/// (the sigma points straddle zero by about 1e-3 standard deviations, so
/// the two branches must meet smoothly).
pub fn turn_terms(w: f64, t: f64) -> (f64, f64) {
    let wt = w * t;
    if wt.abs() < 1e-4 {
        let w2 = wt * wt;
        (t * (1.0 - w2 / 6.0), w * t * t * 0.5 * (1.0 - w2 / 12.0))
    } else {
        (wt.sin() / w, (1.0 - wt.cos()) / w)
    }
}

/// The deterministic part of the model on the first five states of `x`
/// (the rest are copied): Eq. 5.1b or 5.2b.
pub fn step(kind: Kind, x: &DVector<f64>, t: f64) -> DVector<f64> {
    let mut y = x.clone();
    let (vx, vy) = (x[VX], x[VY]);
    match kind {
        Kind::Turn => {
            let w = x[OMEGA].clamp(-MAX_TURN, MAX_TURN);
            y[OMEGA] = w;
            let (s, c) = turn_terms(w, t);
            let (sn, cs) = ((w * t).sin(), (w * t).cos());
            y[PX] = x[PX] + s * vx - c * vy;
            y[VX] = cs * vx - sn * vy;
            y[PY] = x[PY] + c * vx + s * vy;
            y[VY] = sn * vx + cs * vy;
        }
        Kind::Uniform => {
            y[PX] = x[PX] + t * vx;
            y[PY] = x[PY] + t * vy;
            // Eq. 5.2b: the uniform model's turn rate is zero.
            y[OMEGA] = 0.0;
        }
    }
    y
}

/// The augmented model: `step` on the first five states plus the mismatch
/// `d` as accelerations and a turn-rate change (section 5.3.2's augmented
/// coordinated turn and uniform motion); the mismatch itself is a random
/// walk. The augmented uniform model keeps its turn rate and turn-rate
/// mismatch at zero (see below).
pub fn step_augmented(kind: Kind, x: &DVector<f64>, t: f64) -> DVector<f64> {
    let mut y = step(kind, x, t);
    let (d1, d2, d3) = (x[D1], x[D2], x[D3]);
    y[PX] += 0.5 * t * t * d1;
    y[VX] += t * d1;
    y[PY] += 0.5 * t * t * d2;
    y[VY] += t * d2;
    match kind {
        Kind::Turn => y[OMEGA] = x[OMEGA] + t * d3,
        // Uniform motion has no turn rate (Eq. 5.2b) and so no turn-rate
        // mismatch: the dissertation's `omega + T d3` here would leave both
        // unobserved random walks that the mixing hands to the turn model,
        // where they diverge (measured: omega past -100 rad/s at 1.5 m^2).
        Kind::Uniform => {
            y[OMEGA] = 0.0;
            y[D3] = 0.0;
        }
    }
    y
}

/// `G_s` of Eq. 5.1c (5 x 3).
pub fn g_s(t: f64) -> DMatrix<f64> {
    let h = 0.5 * t * t;
    DMatrix::from_row_slice(5, 3, &[h, 0.0, 0.0, t, 0.0, 0.0, 0.0, h, 0.0, 0.0, t, 0.0, 0.0, 0.0, 1.0])
}

/// Noise intensities of one model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Noise {
    /// Variance of the acceleration noise, each axis, (m/s^2)^2.
    pub accel: f64,
    /// Variance of the turn-rate noise per step, (rad/s)^2.
    pub turn: f64,
    /// Variance of the acceleration mismatch states' random-walk
    /// increment per second (augmented models only).
    pub mismatch: f64,
    /// The same for the turn-rate mismatch, (rad/s^2)^2 per second.
    pub mismatch_turn: f64,
}

/// `G Q G'` in the model's state space (5 or 8 states).
pub fn process_noise(n: usize, noise: &Noise, t: f64) -> DMatrix<f64> {
    let g = g_s(t);
    let q = DMatrix::from_diagonal(&DVector::from_row_slice(&[noise.accel, noise.accel, noise.turn]));
    let q5 = &g * q * g.transpose();
    let mut out = DMatrix::zeros(n, n);
    out.view_mut((0, 0), (5, 5)).copy_from(&q5);
    for i in 5..n {
        out[(i, i)] = if i == D3 { noise.mismatch_turn } else { noise.mismatch } * t;
    }
    out
}

/// `C_s` / `C_d`: the position is measured.
pub fn measure(x: &DVector<f64>) -> DVector<f64> {
    DVector::from_row_slice(&[x[PX], x[PY]])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turn_conserves_speed_and_meets_uniform_at_zero_rate() {
        let x = DVector::from_row_slice(&[1.0, 1.2, -2.0, 0.5, 0.7]);
        let y = step(Kind::Turn, &x, 0.05);
        assert!(((y[VX].hypot(y[VY])) - 1.2f64.hypot(0.5)).abs() < 1e-12);
        // A quarter circle at 0.7 rad/s: the velocity turns by omega T.
        let heading = |v: &DVector<f64>| v[VY].atan2(v[VX]);
        assert!((heading(&y) - heading(&x) - 0.035).abs() < 1e-12);
        let mut z = x.clone();
        for w in [1e-6, -1e-6, 1e-5] {
            z[OMEGA] = w;
            let a = step(Kind::Turn, &z, 0.05);
            let mut u = step(Kind::Uniform, &z, 0.05);
            u[OMEGA] = w;
            assert!((a.clone() - u).amax() < 1e-6, "{a}");
        }
        // The two branches of the turn terms meet.
        let w = 0.99999e-4 / 0.05;
        let (s0, c0) = turn_terms(w, 0.05);
        let (s1, c1) = ((w * 0.05).sin() / w, (1.0 - (w * 0.05).cos()) / w);
        assert!((s0 - s1).abs() < 1e-15 && (c0 - c1).abs() < 1e-12, "{s0} {s1} {c0} {c1}");
    }

    #[test]
    fn composing_turn_steps_is_one_longer_step() {
        let x = DVector::from_row_slice(&[3.0, 1.0, 4.0, -0.3, -0.4]);
        let mut y = x.clone();
        for _ in 0..10 {
            y = step(Kind::Turn, &y, 0.05);
        }
        assert!((y - step(Kind::Turn, &x, 0.5)).amax() < 1e-12);
    }

    #[test]
    fn mismatch_is_an_acceleration() {
        let x = DVector::from_row_slice(&[0.0, 1.0, 0.0, 0.0, 0.0, 0.2, -0.1, 0.05]);
        let y = step_augmented(Kind::Uniform, &x, 0.5);
        assert!((y[PX] - (0.5 + 0.125 * 0.2)).abs() < 1e-12 && (y[VX] - 1.1).abs() < 1e-12);
        assert!((y[VY] + 0.05).abs() < 1e-12 && y[OMEGA] == 0.0 && y[D3] == 0.0 && y[D1] == 0.2);
        let y = step_augmented(Kind::Turn, &x, 0.5);
        assert!((y[OMEGA] - 0.025).abs() < 1e-12 && y[D3] == 0.05);
    }
}
