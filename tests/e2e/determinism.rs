//! Same config and seed: the same record, byte for byte.

use crate::common::*;

#[test]
fn same_seed_gives_identical_records() {
    let a = out_dir("determinism_a");
    let b = out_dir("determinism_b");
    run("ring6-moving-hetero.toml", &a, &["--steps", "25", "--seed", "11"]);
    run("ring6-moving-hetero.toml", &b, &["--steps", "25", "--seed", "11"]);
    for f in ["truth.csv", "robots.csv", "measurements.csv", "estimates.csv", "topology.csv"] {
        let fa = std::fs::read(a.join(f)).unwrap();
        let fb = std::fs::read(b.join(f)).unwrap();
        assert!(fa == fb, "{f} differs between two runs with the same seed");
    }
    // And the seed matters: another seed gives other measurements.
    let c = out_dir("determinism_c");
    run("ring6-moving-hetero.toml", &c, &["--steps", "5", "--seed", "12"]);
    let ma = std::fs::read_to_string(a.join("measurements.csv")).unwrap();
    let mc = std::fs::read_to_string(c.join("measurements.csv")).unwrap();
    let first_rows = |s: &str| s.lines().take(7).map(str::to_owned).collect::<Vec<_>>();
    assert_ne!(first_rows(&ma), first_rows(&mc));
}

/// Planned robots too: the same moves, so the same record. `plans.csv`
/// differs only in the solver's wall time, so it is compared without it.
#[test]
fn planned_runs_are_deterministic() {
    for config in ["track-fov.toml", "search-team4.toml"] {
        let a = out_dir(&format!("determinism_plan_a_{config}"));
        let b = out_dir(&format!("determinism_plan_b_{config}"));
        run(config, &a, &["--steps", "40"]);
        run(config, &b, &["--steps", "40"]);
        for f in ["truth.csv", "robots.csv", "measurements.csv", "estimates.csv", "obstacles.csv", "plan_paths.csv"] {
            let fa = std::fs::read(a.join(f)).unwrap();
            let fb = std::fs::read(b.join(f)).unwrap();
            assert!(fa == fb, "{config}: {f} differs between two runs with the same seed");
        }
        let without_time = |dir: &std::path::Path| {
            let mut rows = plans(dir);
            rows.iter_mut().for_each(|r| r.solve_us = 0);
            // Compared as written: a NaN would never equal itself.
            record::csv_file::to_bytes(plans::HEADER, &rows).unwrap()
        };
        assert_eq!(without_time(&a), without_time(&b), "{config}: plans.csv differs beyond solve_us");
    }
}
