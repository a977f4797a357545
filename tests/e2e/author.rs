//! The dissertation author's scenario (`configs/author-diagonal.toml`): a
//! target in four diagonal modes with process noise on its true path,
//! robots on clockwise and counter-clockwise circles. The same seed gives
//! the same record; the truth is off the cell centres and stays in the
//! field; `--trials --vary noise` keeps the geometry and redraws the noise.

use std::path::Path;

use crate::common::{config, json, out_dir, robots, run, trial_dir, truth, RecordDir};

const CONFIG: &str = "author-diagonal.toml";

/// Distance from `v` to the nearest cell centre along one axis of 1 m
/// cells starting at 0 (the config's 50 x 50 grid on [0, 50]).
fn off_centre(v: f64) -> f64 {
    (v - (v.floor() + 0.5)).abs()
}

#[test]
fn same_seed_same_record_and_the_truth_is_noisy_and_turns_at_the_edge() {
    let a = out_dir("author_a");
    let b = out_dir("author_b");
    run(CONFIG, &a, &[]);
    run(CONFIG, &b, &[]);
    for f in ["truth.csv", "estimates.csv", "robots.csv", "measurements.csv"] {
        let (fa, fb) = (std::fs::read(a.join(f)).unwrap(), std::fs::read(b.join(f)).unwrap());
        assert!(fa == fb, "{f} differs between two runs with the same seed");
    }
    let rows = truth(&a);
    assert_eq!(rows.len(), 50, "one target, 50 steps");
    assert_eq!((rows[0].x, rows[0].y), (40.0, 20.0), "step 1 is the configured start");
    for r in &rows {
        assert!(
            (0.0..=50.0).contains(&r.x) && (0.0..=50.0).contains(&r.y),
            "left the field: {r:?}"
        );
    }
    // Off the cell centres (and off the noise-free path's whole metres):
    // almost every later step is more than 1 cm from the nearest centre on
    // some axis.
    let off = rows[1..].iter().filter(|r| off_centre(r.x).max(off_centre(r.y)) > 0.01).count();
    assert!(off >= 45, "only {off} of 49 steps off the cell centres: {rows:?}");
    let whole = rows[1..].iter().filter(|r| r.x.fract() == 0.0 && r.y.fract() == 0.0).count();
    assert_eq!(whole, 0, "the truth sits on whole metres: no noise?");
    // Mode 0 moves up-right until x = 50 (step 11 without noise), then up-left.
    let dx = |from: usize, to: usize| rows[to].x - rows[from].x;
    assert!(dx(0, 8) > 5.0, "first up-right: {rows:?}");
    assert!(dx(15, 28) < -8.0, "then left: {rows:?}");
    assert!(rows[28].y - rows[15].y > 8.0, "and up: {rows:?}");
    // The run's record says what the truth was made of.
    let run_json = json(&a.join("run.json"));
    let motion = &run_json["targets"][0]["motion"];
    assert_eq!(motion["kind"], "modes");
    assert_eq!(motion["noise"]["sigma"], 0.3);
    assert_eq!(run_json["agents"][1]["motion"]["direction"], "cw");
    assert_eq!(run_json["agents"][0]["motion"]["direction"], "ccw");
    // The estimators follow it through the turns: over the last 20 steps
    // CF is a few cells off on average (2.1 m measured), the DBFs a little
    // more (3.3 m).
    let est = RecordDir::new(&a).estimates().unwrap();
    let late = |name: &str| {
        let e: Vec<f64> =
            est.iter().filter(|r| r.estimator == name && r.step > 30).map(|r| r.error).collect();
        e.iter().sum::<f64>() / e.len() as f64
    };
    assert!(late("cf") < 4.0, "CF's mean error over steps 31-50: {} m", late("cf"));
    assert!(
        late("lifo") < 6.0 && late("fifo") < 6.0,
        "LIFO {} m, FIFO {} m",
        late("lifo"),
        late("fifo")
    );
    // Another seed: other noise, so another truth after step 1.
    let c = out_dir("author_c");
    run(CONFIG, &c, &["--seed", "2", "--steps", "10"]);
    let other = truth(&c);
    assert_eq!((other[0].x, other[0].y), (40.0, 20.0));
    assert_ne!((other[9].x, other[9].y), (rows[9].x, rows[9].y));
}


#[test]
fn noise_only_trials_keep_the_geometry_and_redraw_the_noise() {
    let out = out_dir("author_trials_noise");
    let output = run(
        CONFIG,
        &out,
        &["--trials", "3", "--vary", "noise", "--steps", "12", "--transport", "memory"],
    );
    assert!(String::from_utf8_lossy(&output.stdout).contains("3 trial(s)"));
    let aggregate = json(&out.join("aggregate.json"));
    assert_eq!(aggregate["vary"], "noise");
    let seeds: Vec<u64> =
        (0..3).map(|i| aggregate["trials"][i]["seed"].as_u64().unwrap()).collect();
    assert!(seeds[0] != seeds[1] && seeds[1] != seeds[2] && seeds[0] != seeds[2], "{seeds:?}");

    let first = trial_dir(&out, 0);
    let run0 = json(&first.join("run.json"));
    let truth0 = truth(&first);
    for i in 1..3 {
        let dir = trial_dir(&out, i);
        let run_i = json(&dir.join("run.json"));
        // The geometry as configured: every path, and so every robot pose.
        assert_eq!(
            run_i["agents"].as_array().map(|a| a.iter().map(|x| &x["motion"]).collect::<Vec<_>>()),
            run0["agents"].as_array().map(|a| a.iter().map(|x| &x["motion"]).collect::<Vec<_>>()),
            "trial {i}"
        );
        assert_eq!(run_i["targets"][0]["motion"], run0["targets"][0]["motion"], "trial {i}");
        assert_eq!(run_i["obstacles"], run0["obstacles"], "trial {i}");
        assert_eq!(robots(&dir), robots(&first), "trial {i}: robots.csv");
        let truth_i = truth(&dir);
        assert_eq!(
            (truth_i[0].x, truth_i[0].y),
            (40.0, 20.0),
            "trial {i}: the target starts where configured"
        );
        // Its own noise: the truth and the readings differ after step 1.
        assert_ne!((truth_i[11].x, truth_i[11].y), (truth0[11].x, truth0[11].y), "trial {i}");
        let m = |d: &Path| std::fs::read(d.join("measurements.csv")).unwrap();
        assert_ne!(m(&dir), m(&first), "trial {i}: measurements.csv");
    }

    // And `--vary all` (the default) moves the robots and the target.
    let moved = out_dir("author_trials_all");
    run(CONFIG, &moved, &["--trials", "2", "--steps", "3", "--transport", "memory"]);
    assert_eq!(json(&moved.join("aggregate.json"))["vary"], "all");
    let t0 = truth(&trial_dir(&moved, 0));
    assert_ne!((t0[0].x, t0[0].y), (40.0, 20.0));
    assert_ne!(robots(&trial_dir(&moved, 0)), robots(&trial_dir(&moved, 1)));
    // `--vary` needs `--trials`.
    let cfg = config(CONFIG);
    let usage =
        crate::common::swarm(&["run", cfg.to_str().unwrap(), "--vary", "noise"]).output().unwrap();
    assert_eq!(usage.status.code(), Some(2), "{}", String::from_utf8_lossy(&usage.stderr));
}
