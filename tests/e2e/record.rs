//! A six-agent run on a shipped config: real processes, the full record of
//! docs/RECORD.md, and estimates that found the target.

use std::collections::BTreeSet;

use crate::common::*;

fn check_full_record(name: &str, config_name: &str) {
    let out = out_dir(name);
    let output = run(config_name, &out, &[]);
    for f in RECORD_FILES {
        assert!(out.join(f).exists(), "{f} missing");
    }

    let run_json = json(&out.join("run.json"));
    let steps = run_json["steps"].as_u64().unwrap() as usize;
    assert_eq!(steps, 50);
    for key in ["seed", "clock", "version", "grid", "agents", "targets", "prior"] {
        assert!(!run_json[key].is_null(), "run.json lacks {key}");
    }
    let grid = &run_json["grid"];
    let (nx, ny) = (grid["nx"].as_u64().unwrap() as usize, grid["ny"].as_u64().unwrap() as usize);
    let dx = (grid["x_max"].as_f64().unwrap() - grid["x_min"].as_f64().unwrap()) / nx as f64;
    let dy = (grid["y_max"].as_f64().unwrap() - grid["y_min"].as_f64().unwrap()) / ny as f64;

    // One OS process per agent, none of them the orchestrator.
    let pids = agent_pids(&run_json);
    assert_eq!(pids.len(), 6);
    assert_eq!(pids.iter().collect::<BTreeSet<_>>().len(), 6, "pids {pids:?} not distinct");
    assert!(pids.iter().all(|&p| p > 0));
    for a in run_json["agents"].as_array().unwrap() {
        assert!(a["sensor"]["kind"].is_string());
        assert_eq!(a["estimators"], serde_json::json!(["lifo"]));
    }

    // The header rows are the contract's, whatever the readers accept.
    let header = |file: &str| -> String {
        let text = std::fs::read_to_string(out.join(file)).unwrap();
        text.lines().next().unwrap_or_default().to_owned()
    };
    assert_eq!(header("truth.csv"), "step,target,x,y");
    assert_eq!(header("robots.csv"), "step,agent,x,y,theta");
    assert_eq!(header("topology.csv"), "step,from,to");
    // Columns are only ever added: the old ones first, in their order.
    let measurements_header = header("measurements.csv");
    assert!(measurements_header.starts_with("step,agent,target,detected,z1,z2"), "{measurements_header}");
    assert!(measurements_header.split(',').any(|c| c == "sensor"), "{measurements_header}");
    let required = "step,agent,estimator,target,map_x,map_y,mean_x,mean_y,entropy,error,cb_pairs,cb_bytes,sent_bytes,recv_bytes";
    let estimates_header = header("estimates.csv");
    assert!(estimates_header.starts_with(required), "{estimates_header}");
    for extra in ["cov_xx", "cov_xy", "cov_yy", "true_mass", "stored_lag", "lost_pairs", "nees"] {
        assert!(estimates_header.split(',').any(|c| c == extra), "no column {extra}");
    }

    let truth = truth(&out);
    assert_eq!(truth.len(), steps);
    assert_eq!(robots(&out).len(), steps * 6);
    assert_eq!(topology(&out).len(), steps * 12, "a ring of six has 12 directed links");
    assert_eq!(measurements(&out).len(), steps * 6);
    let estimates = estimates(&out);
    assert_eq!(estimates.len(), steps * 7, "six agents and CF per step");
    for r in &estimates {
        let values = [("map_x", r.map_x), ("map_y", r.map_y), ("mean_x", r.mean_x), ("mean_y", r.mean_y), ("entropy", r.entropy), ("error", r.error)];
        // A belief in a single cell has no covariance, so no NEES.
        for (key, v) in values.into_iter().chain(r.nees.map(|v| ("nees", v))) {
            assert!(v.is_finite(), "{key} = {v}");
        }
    }

    for e in events(&out) {
        assert!(e["event"].is_string() && e["step"].is_u64(), "{e}");
    }
    let summary = json(&out.join("summary.json"));
    assert_eq!(summary["steps_completed"], 50);
    assert_eq!(summary["agents_lost"], serde_json::json!([]));
    for est in ["lifo", "cf"] {
        for key in ["final_mean_error", "final_mean_entropy", "mean_bytes_per_link_per_step", "peak_cb_pairs"] {
            assert!(summary["estimators"][est][key].is_number(), "summary {est}.{key}");
        }
    }

    for a in 0..6 {
        let (shape, pdf) = npy(&out.join(format!("pdf/lifo/a{a}_t0_k50.npy")));
        assert_eq!(shape, [ny, nx]);
        assert!((pdf.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    }
    let (shape, _) = npy(&out.join("pdf/cf/a-1_t0_k50.npy"));
    assert_eq!(shape, [ny, nx]);

    check_self_description(&out, &run_json);

    // Static scenario: every agent's final MAP cell is within two cells of
    // the true cell along each axis.
    let cell = |x: f64, y: f64| {
        let ix = ((x - grid["x_min"].as_f64().unwrap()) / dx).floor() as i64;
        let iy = ((y - grid["y_min"].as_f64().unwrap()) / dy).floor() as i64;
        (ix, iy)
    };
    let t = &truth[steps - 1];
    let true_cell = cell(t.x, t.y);
    for r in estimates.iter().filter(|r| r.step == 50) {
        let map_cell = cell(r.map_x, r.map_y);
        let off = ((map_cell.0 - true_cell.0).abs(), (map_cell.1 - true_cell.1).abs());
        assert!(
            off.0 <= 2 && off.1 <= 2,
            "agent {} ({}) final MAP cell {map_cell:?}, truth in {true_cell:?}",
            r.agent,
            r.estimator
        );
    }

    // The table names every agent and CF.
    let table = String::from_utf8_lossy(&output.stdout);
    assert!(table.contains("MAP error") && table.contains("CF") && table.contains("bytes/link/step"), "{table}");

    // Nothing left behind.
    assert!(pids.iter().all(|&p| !pid_alive(p)), "an agent outlived swarm");
    let swarm_id = run_json["swarm_id"].as_str().unwrap();
    assert_eq!(shm_leftovers(swarm_id), Vec::<std::path::PathBuf>::new());
}

#[test]
fn six_bearing_agents_localise_a_static_target() {
    check_full_record("static_bearing", "ring6-static-bearing.toml");
}

#[test]
fn heterogeneous_team_localises_a_static_target() {
    check_full_record("static_hetero", "ring6-static-hetero.toml");
}

/// The record describes itself (issue 17): `schema.json` gives every
/// column of every CSV file present its unit and meaning, in the file's
/// own order; each reading names its sensor's kind as `run.json` does;
/// `pdf/grid.json` is the grid of the PDFs; `run.json` has the version
/// and the commit.
fn check_self_description(out: &std::path::Path, run_json: &serde_json::Value) {
    let schema = json(&out.join("schema.json"));
    for file in ["truth.csv", "robots.csv", "topology.csv", "measurements.csv", "estimates.csv"] {
        let text = std::fs::read_to_string(out.join(file)).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let described = schema["files"][file]["columns"].as_array().unwrap_or_else(|| panic!("schema.json lacks {file}"));
        let names: Vec<&str> = described.iter().map(|c| c["name"].as_str().unwrap()).collect();
        assert_eq!(names, header, "{file}");
        for c in described {
            assert!(c["unit"].is_string() && !c["meaning"].as_str().unwrap().is_empty(), "{file}: {c}");
        }
    }
    for file in ["run.json", "events.jsonl", "summary.json", "pdf/grid.json"] {
        assert!(schema["files"][file].is_object(), "schema.json lacks {file}");
    }
    for m in measurements(out) {
        let kind = run_json["agents"][usize::from(m.agent)]["sensor"]["kind"].as_str().unwrap();
        assert_eq!(serde_json::to_value(m.sensor).unwrap(), kind, "{m:?}");
    }
    let grid = json(&out.join("pdf/grid.json"));
    let g = &run_json["grid"];
    for key in ["x_min", "x_max", "y_min", "y_max", "nx", "ny"] {
        assert_eq!(grid[key], g[key], "{key}");
    }
    let (nx, ny) = (g["nx"].as_f64().unwrap(), g["ny"].as_f64().unwrap());
    assert_eq!(grid["shape"], serde_json::json!([g["ny"], g["nx"]]));
    assert_eq!(grid["origin"], serde_json::json!([g["x_min"], g["y_min"]]));
    let dx = (g["x_max"].as_f64().unwrap() - g["x_min"].as_f64().unwrap()) / nx;
    let dy = (g["y_max"].as_f64().unwrap() - g["y_min"].as_f64().unwrap()) / ny;
    assert_eq!(grid["cell_size"], serde_json::json!([dx, dy]));
    assert_eq!(run_json["version"], env!("CARGO_PKG_VERSION"));
    let commit = run_json["commit"].as_str().unwrap();
    assert!(commit == "unknown" || (commit.len() == 40 && commit.chars().all(|c| c.is_ascii_hexdigit())), "{commit}");
}
