//! Several robots on one person: with every link up each robot's filters
//! are one filter on all readings in agent order (bit for bit), a robot
//! alone or cut off runs on its own readings, and sharing lowers the error.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use super::pimm::{PersonParams, Which};
use super::shared::{advance, Filters, Samples, Shared};
use super::tests::{noisy, path};

const FAST: f64 = 2.0;
const SAMPLES: usize = 10;

/// `robots` robots' readings of a turning path, `steps` steps of
/// `SAMPLES` samples; each sample missing with probability `gap`.
fn readings(
    seed: u64,
    robots: usize,
    steps: usize,
    gap: f64,
) -> (Vec<[f64; 4]>, Vec<Vec<Samples>>) {
    let t = PersonParams::default().t;
    let truth = path(
        steps * SAMPLES,
        t,
        1.2,
        |s| if (10.0..14.0).contains(&s) { 0.8 } else { 0.0 },
        |_| 0.0,
    );
    let mut rng = StdRng::seed_from_u64(seed);
    let sd = PersonParams::default().meas.sqrt();
    let by_robot = (0..robots)
        .map(|_| {
            (0..steps)
                .map(|k| {
                    (0..SAMPLES)
                        .map(|i| {
                            let z = noisy(&truth[k * SAMPLES + i], sd, &mut rng);
                            (rng.random::<f64>() >= gap).then_some(z)
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    (truth, by_robot)
}

/// Every estimate and prediction of `a` and `b`, bit for bit.
fn same(a: &Filters, b: &Filters) -> bool {
    Which::ALL.iter().all(|&w| {
        a.bank.estimate(w) == b.bank.estimate(w)
            && a.bank.predict(w, 5, 10) == b.bank.predict(w, 5, 10)
    }) && a.fast.estimate().0 == b.fast.estimate().0
}

/// One filter fed, for every step before `k`, the readings of `from(s)`'s
/// robots in agent order, then robot `r`'s own of step `k`.
fn reference(
    by_robot: &[Vec<Samples>],
    r: usize,
    k: usize,
    from: impl Fn(usize) -> Vec<usize>,
) -> Option<Filters> {
    let p = PersonParams::default();
    let mut f = None;
    (0..k).for_each(|s| {
        let all: Vec<(u16, Samples)> =
            from(s).into_iter().map(|a| (a as u16, by_robot[a][s].clone())).collect();
        advance(&mut f, &p, FAST, &all);
    });
    advance(&mut f, &p, FAST, &[(r as u16, by_robot[r][k].clone())]);
    f
}

/// Runs robot `r` on what it hears: `links(k)` says whose readings of step
/// `k - 1` reach it at step `k` (in a scrambled order, as the inbox may).
fn run(
    by_robot: &[Vec<Samples>],
    r: usize,
    links: impl Fn(usize) -> Vec<usize>,
) -> Vec<Option<Filters>> {
    let mut me = Shared::new(PersonParams::default(), FAST, r as u16);
    (0..by_robot[r].len())
        .map(|k| {
            let mut heard: Vec<(u16, Samples)> = if k == 0 {
                vec![]
            } else {
                links(k).into_iter().map(|a| (a as u16, by_robot[a][k - 1].clone())).collect()
            };
            heard.reverse();
            me.step(&heard, by_robot[r][k].clone())
        })
        .collect()
}

#[test]
fn with_every_link_up_each_robot_is_one_filter_on_all_readings() {
    for seed in 0..4 {
        let (_, by_robot) = readings(seed, 3, 30, 0.2);
        for r in 0..3 {
            let out = run(&by_robot, r, |_| (0..3).filter(|&a| a != r).collect());
            for (k, f) in out.iter().enumerate() {
                let want = reference(&by_robot, r, k, |_| vec![0, 1, 2]);
                match (f, &want) {
                    (Some(f), Some(w)) => assert!(same(f, w), "seed {seed}, robot {r}, step {k}"),
                    (f, w) => {
                        assert_eq!(f.is_some(), w.is_some(), "seed {seed}, robot {r}, step {k}")
                    }
                }
            }
        }
    }
}

/// Alone, the filters are the single robot's of before: one step per
/// sample, a prediction where the sample is missing.
#[test]
fn a_robot_alone_runs_on_its_own_readings_as_before() {
    let p = PersonParams::default();
    let (_, by_robot) = readings(7, 1, 20, 0.3);
    let out = run(&by_robot, 0, |_| vec![]);
    let mut bank: Option<super::pimm::Bank> = None;
    let mut fast: Option<super::imm::Imm> = None;
    for (k, f) in out.iter().enumerate() {
        for z in &by_robot[0][k] {
            match (z, &mut bank, &mut fast) {
                (Some(z), Some(b), Some(q)) => {
                    b.step(*z);
                    q.step(*z);
                }
                (Some(z), _, _) => {
                    bank = Some(super::pimm::Bank::new(&p, *z));
                    fast = Some(p.uniform_ukf(FAST, *z));
                }
                (None, Some(b), Some(q)) => {
                    b.predict_only();
                    q.predict_only();
                }
                (None, _, _) => {}
            }
        }
        let f = f.as_ref().expect("a reading in every step");
        let (b, q) = (bank.as_ref().expect("started"), fast.as_ref().expect("started"));
        assert!(Which::ALL.iter().all(|&w| f.bank.estimate(w) == b.estimate(w)), "step {k}");
        assert_eq!(f.fast.estimate().0, q.estimate().0, "step {k}");
    }
}

/// Cut off from step `c` on: the neighbours' readings of steps before
/// `c - 1` stay fused, from `c - 1` on only its own count.
#[test]
fn a_robot_cut_off_goes_on_with_its_own_readings() {
    let c = 12;
    for seed in 0..4 {
        let (_, by_robot) = readings(seed, 3, 30, 0.1);
        let out = run(&by_robot, 2, |k| if k < c { vec![0, 1] } else { vec![] });
        for (k, f) in out.iter().enumerate().skip(1) {
            let want =
                reference(&by_robot, 2, k, |s| if s + 1 < c { vec![0, 1, 2] } else { vec![2] });
            assert!(
                same(f.as_ref().expect("started"), want.as_ref().expect("started")),
                "seed {seed}, step {k}"
            );
        }
    }
}

/// Three robots sharing: the PIMM-UKF's position error (RMS after the
/// first 20 steps) below a robot's alone, on every seed.
#[test]
fn sharing_lowers_the_position_error() {
    let (mut alone_sum, mut shared_sum) = (0.0, 0.0);
    for seed in 0..20 {
        let (truth, by_robot) = readings(100 + seed, 3, 60, 0.0);
        let rms = |out: &[Option<Filters>]| {
            let e: Vec<f64> = out
                .iter()
                .enumerate()
                .skip(20)
                .map(|(k, f)| {
                    let s = f.as_ref().expect("started").bank.estimate(Which::PimmUkf);
                    let t = truth[k * SAMPLES + SAMPLES - 1];
                    (s[0] - t[0]).powi(2) + (s[2] - t[1]).powi(2)
                })
                .collect();
            (e.iter().sum::<f64>() / e.len() as f64).sqrt()
        };
        let alone = rms(&run(&by_robot, 0, |_| vec![]));
        let shared = rms(&run(&by_robot, 0, |_| vec![1, 2]));
        assert!(shared < alone, "seed {seed}: shared {shared}, alone {alone}");
        alone_sum += alone;
        shared_sum += shared;
    }
    eprintln!(
        "position RMS over 20 seeds: alone {:.3} m, shared {:.3} m",
        alone_sum / 20.0,
        shared_sum / 20.0
    );
}
