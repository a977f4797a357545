//! Three robots following one person and sharing their raw readings
//! (issue 15 item 4, `estimation::person::shared`): over the 10 seeded
//! scenarios sharing lowers every follower's person estimation error
//! against the same robots each on its own readings, and brings the
//! robots' estimates together; a follower whose links are cut in the run
//! goes on with its own readings, and the run goes on.

use std::collections::BTreeMap;
use std::path::Path;

use record::people::{EstimateRow, PersonRow};
use record::read::RecordDir;

use crate::common::*;

const STEPS: u32 = 400;
/// Steps left out while the filters settle (as Tables 5.1-5.2).
const SETTLE: u32 = 20;

/// The PIMM-UKF's position estimate per (step, agent).
fn pimm(dir: &Path) -> BTreeMap<(u32, u16), (f64, f64)> {
    let rows: Vec<EstimateRow> = RecordDir::new(dir)
        .csv("person_estimates.csv")
        .unwrap_or_else(|e| panic!("{e}"));
    rows.into_iter()
        .filter(|r| r.estimator == "pimm-ukf")
        .map(|r| ((r.step, r.agent), (r.px, r.py)))
        .collect()
}

/// Each robot's PIMM-UKF position RMS error after the settling steps.
fn rms(dir: &Path) -> [f64; 3] {
    let truth: Vec<PersonRow> = RecordDir::new(dir)
        .csv("people.csv")
        .unwrap_or_else(|e| panic!("{e}"));
    let truth: BTreeMap<u32, (f64, f64)> = truth.iter().map(|p| (p.step, (p.x, p.y))).collect();
    let est = pimm(dir);
    let mut out = [0.0; 3];
    for (a, o) in out.iter_mut().enumerate() {
        let e: Vec<f64> = (SETTLE + 1..=STEPS)
            .map(|k| {
                let (x, y) = est[&(k, a as u16)];
                let (tx, ty) = truth[&k];
                (x - tx).powi(2) + (y - ty).powi(2)
            })
            .collect();
        *o = (e.iter().sum::<f64>() / e.len() as f64).sqrt();
    }
    out
}

/// Mean distance between robots `a`'s and `b`'s PIMM-UKF estimates over `steps`.
fn spread(
    est: &BTreeMap<(u32, u16), (f64, f64)>,
    a: u16,
    b: u16,
    steps: std::ops::RangeInclusive<u32>,
) -> f64 {
    let d: Vec<f64> = steps
        .map(|k| {
            let (p, q) = (est[&(k, a)], est[&(k, b)]);
            (p.0 - q.0).hypot(p.1 - q.1)
        })
        .collect();
    d.iter().sum::<f64>() / d.len() as f64
}

fn trials(config: &str, test: &str) -> Vec<std::path::PathBuf> {
    run_trials(config, test, 10)
        .into_iter()
        .map(|dir| {
            assert_eq!(
                plans(&dir).len(),
                3 * STEPS as usize,
                "{}: a plan every step for each robot",
                dir.display()
            );
            dir
        })
        .collect()
}

#[test]
fn three_followers_sharing_readings_estimate_the_person_better() {
    let _cpu = cpu_exclusive();
    let shared = trials("follow-person-team.toml", "people_team_shared");
    let alone = trials("follow-person-team-alone.toml", "people_team_alone");
    let (mut better, mut sum_shared, mut sum_alone) = (0, 0.0, 0.0);
    for (i, (s, a)) in shared.iter().zip(&alone).enumerate() {
        let (rs, ra) = (rms(s), rms(a));
        for r in 0..3 {
            better += usize::from(rs[r] < ra[r]);
            sum_shared += rs[r];
            sum_alone += ra[r];
        }
        // With the links up the three robots fuse the same readings of
        // every step before this one: their estimates differ only by
        // their own readings of the step, much less than alone.
        let (es, ea) = (pimm(s), pimm(a));
        let (ds, da) = (
            spread(&es, 0, 1, SETTLE + 1..=STEPS),
            spread(&ea, 0, 1, SETTLE + 1..=STEPS),
        );
        assert!(
            ds < 0.75 * da,
            "trial {i}: robots 0-1 {ds} m apart sharing, {da} m alone"
        );
    }
    let (ms, ma) = (sum_shared / 30.0, sum_alone / 30.0);
    eprintln!("PIMM-UKF position RMS per robot, mean of 30: shared {ms:.3} m, alone {ma:.3} m; lower on {better} of 30");
    assert!(
        better >= 27,
        "sharing lowered the error of {better} of 30 robots"
    );
    assert!(ms < 0.9 * ma, "mean RMS shared {ms} vs alone {ma}");
}

#[test]
fn a_follower_cut_off_goes_on_with_its_own_readings() {
    let out = out_dir("people_team_cut");
    let cfg = repo().join("tests/e2e/configs/follow-team-cut.toml");
    let o = swarm(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        plans(&out).len(),
        3 * STEPS as usize,
        "the run goes on: a plan every step for each robot"
    );
    let topology = topology(&out);
    assert!(
        links_at(&topology, 199).contains(&(0, 2)),
        "up before the cut"
    );
    for k in [200, 300, STEPS] {
        let up = links_at(&topology, k);
        assert!(
            up.iter().all(|&(a, b)| a != 2 && b != 2),
            "a link of robot 2 up at {k}"
        );
        assert!(
            up.contains(&(0, 1)) && up.contains(&(1, 0)),
            "0-1 down at {k}"
        );
    }
    let est = pimm(&out);
    assert!(
        (1..=STEPS).all(|k| (0..3).all(|a| est.contains_key(&(k, a)))),
        "an estimate every step for each robot"
    );
    // Before the cut robot 2 is as near robot 0's estimate as robot 1 is;
    // after it, on its own readings, it drifts apart while 0 and 1 still
    // share.
    let before = SETTLE + 1..=199;
    let after = 220..=STEPS;
    let (b01, b02) = (
        spread(&est, 0, 1, before.clone()),
        spread(&est, 0, 2, before),
    );
    let (a01, a02) = (spread(&est, 0, 1, after.clone()), spread(&est, 0, 2, after));
    eprintln!("spread to robot 0: before the cut 1: {b01:.3} m, 2: {b02:.3} m; after 1: {a01:.3} m, 2: {a02:.3} m");
    assert!(
        b02 < 1.2 * b01,
        "before the cut: robot 2 {b02} m, robot 1 {b01} m from robot 0"
    );
    assert!(
        a02 > 1.3 * a01,
        "after the cut: robot 2 {a02} m, robot 1 {a01} m from robot 0"
    );
    assert!(
        a02 > 1.5 * b02,
        "robot 2 after the cut {a02} m, before {b02} m from robot 0"
    );
}

/// The same cut typed live: `swarm ctl isolate 2` in the middle of a
/// paced run of the team config.
#[test]
fn a_follower_cut_live_goes_on_with_its_own_readings() {
    let out = out_dir("people_team_ctl");
    let cfg = config("follow-person-team.toml");
    let args = [
        "run",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--steps",
        "240",
        "--rate",
        "20",
    ];
    let child = swarm(&args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    wait_for("step 60", std::time::Duration::from_secs(60), || {
        last_step(&out) >= 60
    });
    let ctl = swarm(&["ctl", out.to_str().unwrap(), "isolate", "2"])
        .output()
        .unwrap();
    assert!(
        ctl.status.success(),
        "{}",
        String::from_utf8_lossy(&ctl.stderr)
    );
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        plans(&out).len(),
        3 * 240,
        "the run goes on: a plan every step for each robot"
    );
    let cut = events(&out)
        .iter()
        .find(|e| e["event"] == "control" && e["action"] == "isolate")
        .and_then(|e| e["step"].as_u64())
        .expect("the isolate event") as u32;
    assert!((60..200).contains(&cut), "isolated at {cut}");
    let topology = topology(&out);
    assert!(links_at(&topology, 240)
        .iter()
        .all(|&(a, b)| a != 2 && b != 2));
    let est = pimm(&out);
    let (b01, b02) = (
        spread(&est, 0, 1, SETTLE + 1..=cut - 1),
        spread(&est, 0, 2, SETTLE + 1..=cut - 1),
    );
    let (a01, a02) = (
        spread(&est, 0, 1, cut + 10..=240),
        spread(&est, 0, 2, cut + 10..=240),
    );
    eprintln!("live cut at {cut}; spread to robot 0 before 1: {b01:.3} m, 2: {b02:.3} m; after 1: {a01:.3} m, 2: {a02:.3} m");
    assert!(
        a02 > 1.2 * a01 && a02 > 1.2 * b02,
        "robot 2 after the cut {a02} m from robot 0 (robot 1 {a01} m, before {b02} m)"
    );
}
