//! The filters on synthetic paths: the IMM's mode probabilities follow a
//! switching path, and the PIMM-UKF's mismatch estimate converges on a
//! path neither model fits.

use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

use super::models::Kind;
use super::pimm::{Bank, PersonParams, Pimm, Which};

/// A path at 20 Hz from (heading, speed) given per sample by `turn(t)`
/// (turn rate) and `accel(t)` (tangential acceleration).
pub(super) fn path(n: usize, t: f64, speed0: f64, turn: impl Fn(f64) -> f64, accel: impl Fn(f64) -> f64) -> Vec<[f64; 4]> {
    let (mut x, mut y, mut h, mut v) = (0.0, 0.0, 0.3f64, speed0);
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let time = k as f64 * t;
        out.push([x, y, v * h.cos(), v * h.sin()]);
        // Exact circular arc for constant turn, then the speed change.
        let w = turn(time);
        if w.abs() > 1e-12 {
            x += v / w * ((h + w * t).sin() - h.sin());
            y += v / w * (h.cos() - (h + w * t).cos());
        } else {
            x += v * t * h.cos();
            y += v * t * h.sin();
        }
        h += w * t;
        v += accel(time) * t;
    }
    out
}

pub(super) fn noisy(p: &[f64; 4], sd: f64, rng: &mut StdRng) -> [f64; 2] {
    let a: f64 = StandardNormal.sample(rng);
    let b: f64 = StandardNormal.sample(rng);
    [p[0] + sd * a, p[1] + sd * b]
}

/// Straight, a sharp turn, straight: the turn model's probability is high
/// in the turn and low on the straights, on every seed.
#[test]
fn imm_mode_probabilities_follow_a_switching_path() {
    let params = PersonParams { meas: 0.05, ..PersonParams::default() };
    let t = params.t;
    // 0-15 s straight, 15-25 s turning at 0.6 rad/s, 25-40 s straight.
    let turn = |s: f64| if (15.0..25.0).contains(&s) { 0.6 } else { 0.0 };
    let truth = path(800, t, 1.2, turn, |_| 0.0);
    for seed in 0..20u64 {
        let mut rng = StdRng::seed_from_u64(seed);
        let mut imm = Pimm::new(&params, noisy(&truth[0], params.meas.sqrt(), &mut rng));
        let (mut in_turn, mut n_turn, mut on_straight, mut n_straight) = (0.0, 0, 0.0, 0);
        for (k, p) in truth.iter().enumerate().skip(1) {
            imm.step(noisy(p, params.meas.sqrt(), &mut rng));
            let s = k as f64 * t;
            let mu_turn = imm.state.probability(Kind::Turn);
            if (17.0..25.0).contains(&s) {
                in_turn += mu_turn;
                n_turn += 1;
            } else if (7.0..15.0).contains(&s) || (30.0..40.0).contains(&s) {
                on_straight += 1.0 - mu_turn;
                n_straight += 1;
            }
        }
        let (in_turn, on_straight) = (in_turn / n_turn as f64, on_straight / n_straight as f64);
        assert!(in_turn > 0.6, "seed {seed}: turn model at {in_turn} in the turn");
        assert!(on_straight > 0.55, "seed {seed}: uniform model at {on_straight} on the straights");
    }
}

/// Constant tangential acceleration on a straight line: uniform motion
/// keeps the velocity, the coordinated turn the speed; neither fits. The
/// mismatch estimate converges to the acceleration (its average over the
/// second half within 35% of it: the IMM's mixing with the turn mode pulls
/// it low by about a fifth; its mean error there below half the acceleration
/// and below its error after 1 s), and the corrected prediction beats the
/// IMM-UKF's.
#[test]
fn pimm_mismatch_converges_where_neither_model_fits() {
    let params = PersonParams { meas: 0.02, mismatch: 0.02, ..PersonParams::default() };
    let t = params.t;
    let a = 0.25;
    let truth = path(600, t, 0.5, |_| 0.0, |_| a);
    let heading = 0.3f64;
    let (ax, ay) = (a * heading.cos(), a * heading.sin());
    for seed in 0..20u64 {
        let mut rng = StdRng::seed_from_u64(seed);
        let mut bank = Bank::new(&params, noisy(&truth[0], params.meas.sqrt(), &mut rng));
        let (mut err_d, mut sum_d, mut n) = (0.0, [0.0; 2], 0);
        let (mut e_imm, mut e_pimm) = (0.0, 0.0);
        let mut first = None;
        for k in 1..truth.len() {
            bank.step(noisy(&truth[k], params.meas.sqrt(), &mut rng));
            let d = bank.pimm.mismatch_estimate();
            if k == 20 {
                first = Some((d[0] - ax).hypot(d[1] - ay));
            }
            if k >= 300 {
                err_d += (d[0] - ax).hypot(d[1] - ay);
                sum_d[0] += d[0];
                sum_d[1] += d[1];
                n += 1;
                if k + 50 < truth.len() {
                    for (w, e) in [(Which::ImmUkf, &mut e_imm), (Which::PimmUkf, &mut e_pimm)] {
                        let pred = bank.predict(w, 5, 10);
                        for i in 1..=5 {
                            let p = &truth[k + 10 * i];
                            *e += (pred[i][0] - p[0]).hypot(pred[i][2] - p[1]);
                        }
                    }
                }
            }
        }
        let err_d = err_d / n as f64;
        let mean = [sum_d[0] / n as f64, sum_d[1] / n as f64];
        assert!((mean[0] - ax).hypot(mean[1] - ay) < 0.35 * a, "seed {seed}: mean mismatch {mean:?}, truth ({ax}, {ay})");
        assert!(err_d < 0.5 * a && err_d < first.unwrap(), "seed {seed}: mismatch error {err_d} (a = {a}, at 1 s {first:?})");
        assert!(e_pimm < e_imm, "seed {seed}: PIMM {e_pimm} vs IMM {e_imm}");
    }
}

/// At the dissertation's noise (1.5 m^2) the filters stay finite and the
/// IMM-UKF's error is well below the sensor's.
#[test]
fn filters_beat_the_raw_readings_at_the_dissertations_noise() {
    let params = PersonParams::default();
    let t = params.t;
    let turn = |s: f64| if (20.0..30.0).contains(&s) { 0.4 } else if (50.0..55.0).contains(&s) { -0.8 } else { 0.0 };
    let truth = path(1600, t, 1.3, turn, |_| 0.0);
    for seed in 0..5u64 {
        let mut rng = StdRng::seed_from_u64(seed);
        let mut bank = Bank::new(&params, noisy(&truth[0], params.meas.sqrt(), &mut rng));
        let (mut raw, mut est, mut n) = (0.0, [0.0; 4], 0);
        for (k, p) in truth.iter().enumerate().skip(1) {
            let z = noisy(p, params.meas.sqrt(), &mut rng);
            bank.step(z);
            if k > 200 {
                raw += (z[0] - p[0]).powi(2) + (z[1] - p[1]).powi(2);
                for (i, w) in Which::ALL.iter().enumerate() {
                    let e = bank.estimate(*w);
                    assert!(e.iter().all(|v| v.is_finite()));
                    est[i] += (e[0] - p[0]).powi(2) + (e[2] - p[1]).powi(2);
                }
                n += 1;
            }
        }
        let raw = (raw / n as f64).sqrt();
        let imm = (est[2] / n as f64).sqrt();
        assert!(imm < 0.6 * raw, "seed {seed}: IMM-UKF {imm} vs readings {raw}");
    }
}

/// At the dissertation's noise (1.5 m^2) the mismatch estimator stays
/// bounded over 80 s of turns (it once aliased to -125 rad/s, 2 pi / T
/// away, and diverged: see `models::MAX_TURN`).
#[test]
fn mismatch_estimator_stays_bounded_at_the_dissertations_noise() {
    let params = PersonParams::default();
    let t = params.t;
    let turn = |s: f64| if (20.0..30.0).contains(&s) { 0.4 } else if (50.0..55.0).contains(&s) { -0.8 } else { 0.0 };
    let truth = path(1600, t, 1.3, turn, |_| 0.0);
    for seed in 0..10u64 {
        let mut rng = StdRng::seed_from_u64(seed);
        let mut bank = Bank::new(&params, noisy(&truth[0], params.meas.sqrt(), &mut rng));
        for p in truth.iter().skip(1) {
            bank.step(noisy(p, params.meas.sqrt(), &mut rng));
            let d = bank.pimm.mismatch_estimate();
            let (x, _) = bank.pimm.mismatch.estimate();
            assert!(d[0].hypot(d[1]) < 1.0 && x[4].abs() <= super::models::MAX_TURN, "seed {seed}: mismatch {d:?}, turn rate {}", x[4]);
        }
    }
}

/// A person walking at 1.25 m/s who turns straight back (section 5.4.1's
/// paths at a destination), read at 1.5 m^2: one second after the turn
/// the fast uniform UKF (acceleration noise 2, as the follower's safety
/// layer runs it) is nearer the person than the PIMM-UKF's state
/// estimate, which runs on past them, in the mean over 40 seeds.
#[test]
fn a_fast_uniform_ukf_turns_back_with_the_person_sooner() {
    let params = PersonParams::default();
    let t = params.t;
    // 10 s out along x, then straight back.
    let n = 300;
    let truth: Vec<[f64; 2]> =
        (0..n).map(|k| if k < 200 { [1.25 * t * k as f64, 0.0] } else { [1.25 * t * (400 - k) as f64, 0.0] }).collect();
    let (mut fast_err, mut bank_err) = (0.0, 0.0);
    for seed in 0..40u64 {
        let mut rng = StdRng::seed_from_u64(seed);
        let z0 = noisy(&[truth[0][0], truth[0][1], 0.0, 0.0], params.meas.sqrt(), &mut rng);
        let (mut bank, mut fast) = (Bank::new(&params, z0), params.uniform_ukf(2.0, z0));
        for p in &truth[1..220] {
            let z = noisy(&[p[0], p[1], 0.0, 0.0], params.meas.sqrt(), &mut rng);
            bank.step(z);
            fast.step(z);
        }
        let p = truth[219];
        let b = bank.estimate(Which::PimmUkf);
        let f = fast.estimate().0;
        bank_err += (b[0] - p[0]).hypot(b[2] - p[1]) / 40.0;
        fast_err += (f[0] - p[0]).hypot(f[2] - p[1]) / 40.0;
    }
    assert!(fast_err < bank_err, "one second after the turn: fast {fast_err} m, PIMM-UKF {bank_err} m");
}
