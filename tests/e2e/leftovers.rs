//! What a crash leaves: after `kill -9` of the orchestrator and every
//! agent the record parses up to a last complete step, and the next run on
//! the machine starts cleanly without `swarm clean`; and two swarms at
//! once never hear each other.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Duration;

use crate::broken::broken_config;
use crate::common::*;

fn kill9(pid: u32) {
    let _ = std::process::Command::new("kill").args(["-9", &pid.to_string()]).status();
}

/// Every line of `name` ends in its newline (no torn row) and reads as
/// rows `T` (as many fields as the header, each parsing): their steps.
fn whole_rows<T: serde::de::DeserializeOwned>(dir: &Path, name: &str, step: fn(&T) -> u32) -> Vec<u32> {
    let text = std::fs::read_to_string(dir.join(name)).unwrap();
    assert!(text.ends_with('\n'), "{name} ends in a partial row: {:?}", text.lines().last());
    csv::<T>(dir, name).iter().map(step).collect()
}

/// Each step of `steps` up to its last has exactly `per_step` rows.
fn complete_steps(steps: &[u32], name: &str, per_step: usize) -> u32 {
    let mut counts: BTreeMap<u32, usize> = BTreeMap::new();
    for s in steps {
        *counts.entry(*s).or_default() += 1;
    }
    let last = counts.keys().next_back().copied().unwrap_or(0);
    assert_eq!(counts.keys().copied().collect::<Vec<_>>(), (1..=last).collect::<Vec<_>>(), "{name}");
    assert!(counts.values().all(|&c| c == per_step), "{name}: {counts:?}");
    last
}

#[test]
fn kill_9_of_everything_leaves_a_parsable_record_and_the_next_run_starts_clean() {
    let out = out_dir("kill9_all");
    let mut child = spawn("ring6-static-hetero.toml", &out, &["--steps", "40", "--rate", "20"]);
    wait_for("step 6", Duration::from_secs(60), || last_step(&out) >= 6);
    let run_json = json(&out.join("run.json"));
    let dead_id = run_json["swarm_id"].as_str().unwrap().to_owned();
    kill9(child.id());
    for pid in agent_pids(&run_json) {
        kill9(pid);
    }
    let _ = child.wait();
    wait_for("the agents to die", Duration::from_secs(10), || agent_pids(&run_json).iter().all(|&p| !pid_alive(p)));

    // Each file holds whole steps only (six robots, one target, a ring).
    let truth = complete_steps(&whole_rows::<truth::Row>(&out, "truth.csv", |r| r.step), "truth.csv", 1);
    let robots = complete_steps(&whole_rows::<robots::Row>(&out, "robots.csv", |r| r.step), "robots.csv", 6);
    let topology = complete_steps(&whole_rows::<topology::Row>(&out, "topology.csv", |r| r.step), "topology.csv", 12);
    let measurements =
        complete_steps(&whole_rows::<measurements::Row>(&out, "measurements.csv", |r| r.step), "measurements.csv", 6);
    let estimates = complete_steps(&whole_rows::<estimates::Row>(&out, "estimates.csv", |r| r.step), "estimates.csv", 7);
    assert!(estimates >= 6 && estimates < 40, "killed at step {estimates}");
    for last in [truth, robots, topology, measurements] {
        // The step in progress has its truth and links but not its reports.
        assert!(last == estimates || last == estimates + 1, "{last} vs {estimates}");
    }
    let text = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    assert!(text.ends_with('\n'));
    assert!(!events(&out).is_empty());
    assert_eq!(json(&out.join("run.json"))["swarm_id"], dead_id.as_str());
    for est in ["lifo", "cf"] {
        for entry in std::fs::read_dir(out.join("pdf").join(est)).unwrap() {
            let path = entry.unwrap().path();
            // A PDF cut by the kill is a hidden `.tmp` that readers skip.
            if path.file_name().unwrap().to_string_lossy().starts_with('.') {
                continue;
            }
            assert!(path.extension().is_some_and(|e| e == "npy"), "a stray file {}", path.display());
            assert_eq!(npy(&path).0, [100, 100]);
        }
    }
    assert!(!shm_leftovers(&dead_id).is_empty(), "kill -9 left nothing? then this proves nothing");

    // The next run, on the same machine, without cleaning first.
    let next = out_dir("kill9_all_next");
    run("ring6-static-hetero.toml", &next, &["--steps", "10"]);
    assert_eq!(json(&next.join("summary.json"))["steps_completed"], 10);
    assert!(events(&next).iter().all(|e| e["event"] != "messages_rejected"), "the dead run was heard");
    assert_eq!(crate::common::estimates(&next).len(), 10 * 7);

    let cleaned = swarm(&["clean"]).output().unwrap();
    assert!(cleaned.status.success());
    assert_eq!(shm_leftovers(&dead_id), Vec::<std::path::PathBuf>::new());
}

#[test]
fn two_swarms_at_once_do_not_hear_each_other() {
    let cfg = broken_config("crosstalk", None, "");
    let solo = |seed: &str| {
        let out = out_dir(&format!("crosstalk_solo_{seed}"));
        run_config_with(&cfg, &out, &["--seed", seed]);
        out
    };
    let solo_a = solo("3");
    let solo_b = solo("4");
    let both: Vec<_> = ["3", "4"]
        .iter()
        .map(|seed| {
            let out = out_dir(&format!("crosstalk_both_{seed}"));
            let child = swarm(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap(), "--seed", seed])
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap();
            (out, child)
        })
        .collect();
    let mut dirs = Vec::new();
    for (out, child) in both {
        let output = child.wait_with_output().unwrap();
        assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
        dirs.push(out);
    }
    // They overlapped in time: each started before the other finished.
    let modified = |dir: &Path, file: &str| std::fs::metadata(dir.join(file)).unwrap().modified().unwrap();
    assert!(modified(&dirs[0], "run.json") < modified(&dirs[1], "summary.json"));
    assert!(modified(&dirs[1], "run.json") < modified(&dirs[0], "summary.json"));
    for (together, alone) in dirs.iter().zip([&solo_a, &solo_b]) {
        for file in ["truth.csv", "measurements.csv", "estimates.csv", "topology.csv"] {
            let got = std::fs::read(together.join(file)).unwrap();
            let want = std::fs::read(alone.join(file)).unwrap();
            assert!(got == want, "{}: {file} differs from the solo run", together.display());
        }
        let events = events(together);
        assert!(events.iter().all(|e| e["event"] != "messages_rejected"), "{}", together.display());
        assert!(events.iter().all(|e| e["event"] != "report_rejected" && e["event"] != "late_report"));
    }
    assert_ne!(
        std::fs::read(dirs[0].join("measurements.csv")).unwrap(),
        std::fs::read(dirs[1].join("measurements.csv")).unwrap(),
        "the two swarms must differ for the comparison to mean anything"
    );
}

fn run_config_with(cfg: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec!["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let output = swarm(&args).output().unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
}
