//! Unit tests of [`FifoDbf`]: restart, gaps, the window on one robot,
//! targets kept apart, and refusals. The swarm-level properties are in
//! `fifo_tests.rs`.

use super::*;
use crate::dbf::testkit::world;
use protocol::agent_to_agent::TargetReading;
use protocol::sensor::{Reading, SensorDomain, SensorModel};
use protocol::{GridSpec, Pose, Vec2};

fn grid() -> Grid {
    Grid::new(GridSpec { x_min: 0.0, x_max: 20.0, y_min: 0.0, y_max: 20.0, nx: 16, ny: 16 })
        .expect("valid grid")
}

fn range(sigma: f64) -> SensorSpec {
    SensorSpec { model: SensorModel::Range { sigma }, domain: SensorDomain::default() }
}

fn pair(agent: AgentId, step: Step, readings: &[(TargetId, Reading)]) -> Pair {
    Pair {
        agent,
        step,
        pose: Pose { x: 2.0 + f64::from(step), y: 3.0 + f64::from(agent), theta: 0.0 },
        readings: readings
            .iter()
            .map(|&(target, reading)| TargetReading { target, reading })
            .collect(),
    }
}

fn row(time: Step, bits: &[usize], n: usize) -> TrackRow {
    let mut r = TrackRow { time, has: vec![0; TrackRow::bitmap_len(n)] };
    for &l in bits {
        r.set(l);
    }
    r
}

fn filter(
    own: AgentId,
    n: usize,
    targets: Vec<TargetModel>,
    options: FifoOptions,
    first: Step,
) -> FifoDbf {
    FifoDbf::new(own, grid(), vec![range(1.0); n], targets, options, first).expect("valid")
}

/// Three robots, all linked both ways every step, trimming on. Robot 2
/// dies after step 8 and a new process takes over at step 9 from its
/// prior. The others have trimmed the pairs before the time their TL says
/// robot 2 had fused; the new process skips to that time and then fuses
/// every later pair, the old incarnation's included.
#[test]
fn a_restarted_agent_skips_what_the_others_trimmed_then_catches_up() {
    let (n, k_max) = (3usize, 20);
    let w = world(n, k_max, 5, &[TargetModel::STATIC]);
    let make = |i: usize, first: Step| {
        FifoDbf::new(
            i as AgentId,
            grid(),
            w.sensors.clone(),
            vec![TargetModel::STATIC],
            FifoOptions::default(),
            first,
        )
        .expect("valid")
    };
    let mut robots: Vec<FifoDbf> = (0..n).map(|i| make(i, 1)).collect();
    let mut sent: Vec<(Vec<Pair>, Vec<TrackRow>)> = vec![(vec![], vec![]); n];
    let mut told = 0;
    for k in 1..=k_max {
        if k == 9 {
            told = (0..2)
                .filter_map(|i| robots[i].track_list().row(2).map(|r| r.time))
                .max()
                .unwrap_or(0);
            assert!(told > 2, "the others know robot 2 had fused up to {told}");
            for t in 1..told - 1 {
                assert!(
                    (0..2).all(|i| !robots[i].buffer().has(0, t)),
                    "time {t} trimmed everywhere"
                );
            }
            robots[2] = make(2, 9);
        }
        let mut next = Vec::new();
        for (i, f) in robots.iter_mut().enumerate() {
            let incoming: Vec<Incoming<'_>> = (0..n)
                .filter(|&l| l != i && k > 1)
                .map(|l| Incoming { pairs: &sent[l].0, track_list: &sent[l].1 })
                .collect();
            let out = f.step(k, w.pair(i, k).clone(), &incoming).expect("valid step");
            assert_eq!(out.rejected_buffers, 0);
            next.push(f.outgoing());
        }
        sent = next;
        if k == 9 {
            // Skipped to `told - 1`, then on over what the CBs completed.
            assert!(robots[2].stored_time() >= told - 1);
            assert_eq!(
                robots[2].losses(),
                FifoLosses { windowed: 0, restart: 3 * u64::from(told - 1) }
            );
        }
    }
    let restarted = &robots[2];
    assert_eq!(restarted.stored_time(), k_max - 1, "caught up");
    let mut fused: Vec<(usize, Step)> =
        (0..n).flat_map(|j| (told..k_max).map(move |t| (j, t))).collect();
    fused.push((2, k_max));
    let got = restarted.posterior(0).expect("one target").as_slice();
    let want = w.reference_static(&grid(), &fused);
    let peak = got.iter().copied().fold(0.0, f64::max);
    let worst = got.iter().zip(&want).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(worst <= 1e-9 * peak, "max diff {worst} vs peak {peak}");
}

/// Once advanced, a restarted agent told of a later fused time moves its
/// stored PDF on through it, fusing what it holds and counting the rest.
#[test]
fn a_restarted_agent_that_has_advanced_catches_up_by_fusing_what_it_holds() {
    let n = 2;
    let mut f = filter(1, n, vec![TargetModel::STATIC], FifoOptions::default(), 5);
    let cb = [pair(0, 3, &[]), pair(1, 3, &[]), pair(0, 4, &[])];
    let tl = [row(4, &[0], n), row(3, &[0, 1], n)];
    f.step(5, pair(1, 5, &[]), &[Incoming { pairs: &cb, track_list: &tl }]).expect("runs");
    // Skipped to 2 (prior kept: 2 times x 2 robots lost), then time 3 was
    // complete; time 4 lacks the old incarnation's pair.
    assert_eq!(f.stored_time(), 3);
    assert_eq!(f.losses().restart, 4);
    let cb = [pair(0, 5, &[])];
    let tl = [row(5, &[0], n), row(6, &[], n)];
    f.step(6, pair(1, 6, &[]), &[Incoming { pairs: &cb, track_list: &tl }]).expect("runs");
    assert_eq!(f.stored_time(), 5, "forced through 4, then 5 was complete");
    assert_eq!(f.losses().restart, 5);
    assert_eq!(f.track_list().row(1).map(|r| r.time), Some(6));
}

/// An agent that was not restarted never skips, whatever it is told.
#[test]
fn only_a_restarted_agent_skips() {
    let n = 2;
    let mut f = filter(1, n, vec![TargetModel::STATIC], FifoOptions::default(), 1);
    f.step(1, pair(1, 1, &[]), &[]).expect("runs");
    let tl = [row(1, &[], n), row(2, &[0, 1], n)];
    f.step(2, pair(1, 2, &[]), &[Incoming { pairs: &[], track_list: &tl }]).expect("runs");
    assert_eq!(f.stored_time(), 0);
    assert_eq!(f.lost_pairs(), 0);
}

/// Skipped steps get empty own pairs, so that their times can complete.
#[test]
fn skipped_steps_get_empty_own_pairs() {
    let n = 2;
    let mut f = filter(0, n, vec![TargetModel::STATIC], FifoOptions::default(), 1);
    f.step(1, pair(0, 1, &[]), &[]).expect("runs");
    let out = f.step(4, pair(0, 4, &[(0, Reading::Scalar(3.0))]), &[]).expect("runs");
    assert_eq!(out.fresh_pairs, 3);
    assert!(f.buffer().get(0, 2).is_some_and(|p| p.readings.is_empty()));
    assert!(f.buffer().has(0, 3));
    let cb: Vec<Pair> = (1..=4).map(|t| pair(1, t, &[])).collect();
    let tl = [row(1, &[], n), row(1, &[], n)];
    f.step(5, pair(0, 5, &[]), &[Incoming { pairs: &cb, track_list: &tl }]).expect("runs");
    assert_eq!(f.stored_time(), 4);
}

/// A robot that hears nobody, window 2: the stored PDF is forced along to
/// `k - 2`, each forced time missing the other robot's pair.
#[test]
fn the_window_forces_the_stored_pdf_and_counts_the_missing() {
    let options = FifoOptions { trimming: false, window: Some(2) };
    let mut f =
        filter(0, 2, vec![TargetModel { drift: Vec2::new(0.5, 0.0), sigma: 0.4 }], options, 1);
    for k in 1..=6 {
        let out = f.step(k, pair(0, k, &[(0, Reading::Scalar(4.0))]), &[]).expect("runs");
        assert_eq!(f.stored_time(), k.saturating_sub(2));
        assert_eq!(f.lost_pairs(), u64::from(k.saturating_sub(2)));
        assert_eq!(out.windowed, usize::from(k > 2));
        assert!(f.buffer().len() <= 2);
    }
}

#[test]
fn each_target_uses_only_its_readings() {
    let moving = TargetModel { drift: Vec2::new(0.5, 0.0), sigma: 0.4 };
    let options = FifoOptions::default();
    let mut all = filter(0, 2, vec![TargetModel::STATIC, moving, TargetModel::STATIC], options, 1);
    let mut first = filter(0, 2, vec![TargetModel::STATIC], options, 1);
    let (mut sent_all, mut sent_first): (Vec<Pair>, Vec<Pair>) = (vec![], vec![]);
    let tl = [row(1, &[], 2), row(1, &[], 2)];
    for k in 1..=5 {
        let z = f64::from(k);
        let readings = [(0, Reading::Scalar(4.0 + z)), (1, Reading::Scalar(9.0 - z))];
        let cb_all = [Incoming { pairs: &sent_all, track_list: &tl }];
        let cb_first = [Incoming { pairs: &sent_first, track_list: &tl }];
        all.step(k, pair(0, k, &readings), &cb_all).expect("runs");
        first.step(k, pair(0, k, &readings[..1]), &cb_first).expect("runs");
        sent_all.push(pair(1, k, &[(0, Reading::Scalar(7.0)), (1, Reading::Scalar(5.0))]));
        sent_first.push(pair(1, k, &[(0, Reading::Scalar(7.0))]));
    }
    assert_eq!(all.posterior(0), first.posterior(0));
    assert_ne!(all.posterior(1), all.posterior(0));
    assert_eq!(all.posterior(2), Some(&Pdf::uniform(&grid())), "nobody read target 2");
    assert_eq!(all.stored_time(), 4);
}

#[test]
fn refuses_bad_steps_and_bad_payloads() {
    let n = 2;
    let mut f = filter(1, n, vec![TargetModel::STATIC], FifoOptions::default(), 1);
    assert!(matches!(f.step(1, pair(0, 1, &[]), &[]), Err(StepError::OwnPair { .. })));
    f.step(2, pair(1, 2, &[]), &[]).expect("steps may skip");
    assert_eq!(f.step(2, pair(1, 2, &[]), &[]), Err(StepError::NotIncreasing { step: 2, last: 2 }));
    let good_tl = [row(1, &[], n), row(1, &[], n)];
    let from_future = [pair(0, 3, &[])];
    let unknown = [pair(5, 1, &[])];
    let short_tl = [row(1, &[], n)];
    let late_tl = [row(4, &[], n), row(1, &[], n)];
    let fine = [pair(0, 2, &[(0, Reading::Planar(Vec2::new(1.0, 1.0)))])];
    let received = [
        Incoming { pairs: &from_future, track_list: &good_tl },
        Incoming { pairs: &unknown, track_list: &good_tl },
        Incoming { pairs: &fine, track_list: &short_tl },
        Incoming { pairs: &fine, track_list: &late_tl },
        Incoming { pairs: &fine, track_list: &good_tl },
    ];
    let out = f.step(3, pair(1, 3, &[]), &received).expect("runs");
    assert_eq!(out.rejected_buffers, 4);
    assert_eq!(out.fresh_pairs, 2);
    assert_eq!(f.rejected_readings(), 1, "a planar reading from a range sensor");
}

#[test]
fn refuses_bad_construction_and_late_priors() {
    let build = |own, n, options, first| {
        FifoDbf::new(own, grid(), vec![range(1.0); n], vec![TargetModel::STATIC], options, first)
            .err()
    };
    let options = FifoOptions::default();
    assert_eq!(build(0, 0, options, 1), Some(BuildError::NoAgents));
    assert_eq!(build(2, 2, options, 1), Some(BuildError::OwnOutOfRange { own: 2, n: 2 }));
    assert_eq!(
        build(0, 2, FifoOptions { trimming: true, window: Some(0) }, 1),
        Some(BuildError::ZeroWindow)
    );
    assert_eq!(build(0, 2, options, 0), Some(BuildError::FirstStep));
    let mut f = filter(0, 1, vec![TargetModel::STATIC], options, 1);
    assert_eq!(f.set_prior(1, vec![1.0; 256]), Err(BuildError::NoSuchTarget(1)));
    f.set_prior(0, vec![1.0; 256]).expect("valid prior");
    f.step(1, pair(0, 1, &[]), &[]).expect("runs");
    assert_eq!(f.set_prior(0, vec![1.0; 256]), Err(BuildError::AlreadyRunning(1)));
    assert_eq!(f.stored_time(), 1, "a swarm of one completes every step");
    assert!(f.buffer().is_empty(), "and trims it at once");
}

/// Robot 1 was down for steps 4 and 5 and restarts at 6; told so, it files
/// empty pairs for them, and the swarm's stored PDFs pass that gap.
#[test]
fn a_filled_gap_lets_the_swarm_pass_the_downtime() {
    let n = 2;
    let options = FifoOptions::default();
    let mut other = filter(0, n, vec![TargetModel::STATIC], options, 1);
    assert_eq!(filter(1, n, vec![TargetModel::STATIC], options, 6).fill_own_gap(1..=9), Ok(5));
    let mut back = filter(1, n, vec![TargetModel::STATIC], options, 6);
    assert_eq!(back.fill_own_gap(4..=9), Ok(2), "only times before the first step");
    let old: Vec<Pair> = (1..=3).map(|t| pair(1, t, &[])).collect();
    let tl = TrackList::new(n, 1).to_rows();
    for k in 1..=5 {
        let cb = if k == 4 { old.clone() } else { vec![] };
        other.step(k, pair(0, k, &[]), &[Incoming { pairs: &cb, track_list: &tl }]).expect("runs");
    }
    assert_eq!(other.stored_time(), 3, "stuck at the downtime");
    let mut to_back = other.outgoing();
    let mut to_other = back.outgoing();
    for k in 6..=8 {
        let a = [Incoming { pairs: &to_back.0, track_list: &to_back.1 }];
        let b = [Incoming { pairs: &to_other.0, track_list: &to_other.1 }];
        back.step(k, pair(1, k, &[]), &a).expect("runs");
        other.step(k, pair(0, k, &[]), &b).expect("runs");
        (to_back, to_other) = (other.outgoing(), back.outgoing());
    }
    assert_eq!(other.stored_time(), 7);
    assert!(back.stored_time() >= 5);
    assert_eq!(other.lost_pairs(), 0);
    assert!(back.fill_own_gap(1..=2).is_err(), "only before the first step");
}

/// Three robots on a line 0 - 1 - 2; robot 2 dies after step 4 and never
/// comes back. Told so, robots 0 and 1 keep advancing their stored PDFs
/// and trimming their buffers; not told, they stop at time 5 and their
/// buffers grow with every step.
#[test]
fn a_robot_gone_for_good_stops_holding_the_others_back() {
    let n = 3;
    let options = FifoOptions::default();
    let run = |tell: bool| {
        let mut f: Vec<FifoDbf> = (0..n).map(|i| filter(i as AgentId, n, vec![TargetModel::STATIC], options, 1)).collect();
        let mut sent: Vec<(Vec<Pair>, Vec<TrackRow>)> = f.iter().map(|x| x.outgoing()).collect();
        let mut peak = 0;
        for k in 1..=40 {
            let alive = if k <= 4 { n } else { 2 };
            // Its last message, sent at the end of step 4, still arrives.
            let heard = if k <= 5 { n } else { 2 };
            let gone: Vec<(AgentId, Step)> = if tell && k > 4 { vec![(2, 4)] } else { vec![] };
            let mut next = sent.clone();
            for i in 0..alive {
                let neighbours: Vec<usize> = [i.wrapping_sub(1), i + 1].into_iter().filter(|&j| j < heard).collect();
                let inc: Vec<Incoming<'_>> =
                    if k == 1 { vec![] } else { neighbours.iter().map(|&j| Incoming { pairs: &sent[j].0, track_list: &sent[j].1 }).collect() };
                f[i].set_gone(&gone);
                f[i].step(k, pair(i as AgentId, k, &[]), &inc).expect("runs");
                next[i] = f[i].outgoing();
                peak = peak.max(f[i].buffer().len());
            }
            sent = next;
        }
        (f[0].stored_time(), f[1].stored_time(), f[0].buffer().len(), peak)
    };
    let (s0, s1, len, peak) = run(true);
    assert!(s0 >= 38 && s1 >= 38, "told: stored times {s0} and {s1} of 40");
    assert!(len <= 12 && peak <= 16, "told: buffer {len} pairs at the end, {peak} at most");
    let (s0, s1, len, _) = run(false);
    assert!(s0 <= 4 && s1 <= 4, "not told: stuck at the death, {s0} {s1}");
    assert!(len >= 2 * 36, "not told: the buffer keeps every pair since, {len}");
}
