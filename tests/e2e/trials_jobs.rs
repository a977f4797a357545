//! `swarm run --trials N --jobs J`: trials side by side give the same
//! trials and the same aggregate as one after another, and never share a
//! swarm (ids, shared memory, control sockets).

use std::path::Path;

use crate::common::{json, run};

const CONFIG: &str = "ring6-static-hetero.toml";

/// The trials of `out`: their swarm ids and their estimates.
fn trials(out: &Path) -> (Vec<String>, Vec<Vec<u8>>) {
    (0..3)
        .map(|i| {
            let dir = out.join(format!("trial-{i:03}"));
            let id = json(&dir.join("run.json"))["swarm_id"].as_str().unwrap().to_owned();
            (id, std::fs::read(dir.join("estimates.csv")).unwrap())
        })
        .unzip()
}

/// `aggregate.json` without its wall times, the one thing that may differ.
fn aggregate_json(out: &Path) -> serde_json::Value {
    let mut v = json(&out.join("aggregate.json"));
    v.as_object_mut().unwrap().remove("wall_time_s");
    for t in v["trials"].as_array_mut().unwrap() {
        t.as_object_mut().unwrap().remove("wall_time_s");
    }
    v
}

#[test]
fn trials_side_by_side_give_the_same_aggregate() {
    let one = crate::common::out_dir("trials_jobs_1");
    let two = crate::common::out_dir("trials_jobs_2");
    let mem = crate::common::out_dir("trials_jobs_2_memory");
    let args = ["--trials", "3", "--steps", "6"];
    run(CONFIG, &one, &[&args[..], &["--jobs", "1"]].concat());
    let output = run(CONFIG, &two, &[&args[..], &["--jobs", "2"]].concat());
    assert!(String::from_utf8_lossy(&output.stderr).contains("2 at a time"));
    run(CONFIG, &mem, &[&args[..], &["--jobs", "2", "--transport", "memory"]].concat());

    let want = std::fs::read(one.join("aggregate.csv")).unwrap();
    let (_, want_estimates) = trials(&one);
    for out in [&two, &mem] {
        assert!(std::fs::read(out.join("aggregate.csv")).unwrap() == want, "{}: aggregate.csv differs", out.display());
        assert_eq!(aggregate_json(out), aggregate_json(&one), "{}", out.display());
        let (mut ids, estimates) = trials(out);
        assert!(estimates == want_estimates, "{}: a trial's estimates differ", out.display());
        ids.sort();
        ids.dedup();
        assert_eq!(ids.len(), 3, "{}: trials shared a swarm id", out.display());
        // Every trial finished: its control socket is gone.
        for i in 0..3 {
            assert!(!out.join(format!("trial-{i:03}/control.sock")).exists());
        }
    }
}
