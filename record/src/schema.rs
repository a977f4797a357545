//! `schema.json`: the record describing itself (RECORD.md in machine form).
//! Every CSV file's columns come from the writer's own `HEADER`, each with
//! its unit and meaning from [`COLUMNS`]; a test holds the two together,
//! so a column cannot be written without being described here.

use serde_json::{json, Map, Value};

/// The version of this description's layout (not of the record).
pub const SCHEMA_VERSION: u32 = 1;

/// (file, header, [(column, unit, meaning)]). `unit` "" means none (an
/// id, a name, a count of nothing physical).
type Column = (&'static str, &'static str, &'static str);

pub const COLUMNS: &[(&str, &str, &[Column])] = &[
    ("truth.csv", crate::truth::HEADER, &[
        ("step", "step", "the step, from 1"),
        ("target", "id", "target id, from 0"),
        ("x", "m", "true target x"),
        ("y", "m", "true target y"),
    ]),
    ("robots.csv", crate::robots::HEADER, &[
        ("step", "step", "the step, from 1"),
        ("agent", "id", "robot id, from 0"),
        ("x", "m", "true robot x, the pose it senses from"),
        ("y", "m", "true robot y"),
        ("theta", "rad", "heading, counter-clockwise from +x, in (-pi, pi]"),
    ]),
    ("topology.csv", crate::topology::HEADER, &[
        ("step", "step", "the step during which the link was up"),
        ("from", "id", "sending agent"),
        ("to", "id", "receiving agent"),
    ]),
    ("measurements.csv", crate::measurements::HEADER, &[
        ("step", "step", "the step"),
        ("agent", "id", "the robot that measured"),
        ("target", "id", "the target measured"),
        ("detected", "flag", "1: the sensor reported something; 0: not (z1, z2 empty)"),
        ("z1", "by sensor", "range: distance (m); bearing: direction to the target in the field frame (rad); range_bearing: x offset target minus robot (m); linear_fov: target x (m); binary: 1"),
        ("z2", "by sensor", "range_bearing: y offset (m); linear_fov: target y (m); otherwise empty"),
        ("sensor", "name", "the sensor kind that made the reading: range, bearing, range_bearing, binary, linear_fov (as run.json agents[agent].sensor.kind)"),
    ]),
    ("estimates.csv", crate::estimates::HEADER, &[
        ("step", "step", "the step"),
        ("agent", "id", "the estimating agent; -1 for the centralised filter"),
        ("estimator", "name", "lifo, fifo, lifo-pf, fifo-pf, cbdf, or cf"),
        ("target", "id", "the target estimated"),
        ("map_x", "m", "MAP estimate x: centre of the cell of largest mass"),
        ("map_y", "m", "MAP estimate y"),
        ("mean_x", "m", "posterior mean x over cell centres"),
        ("mean_y", "m", "posterior mean y"),
        ("entropy", "nats", "-sum p ln p over cells"),
        ("error", "m", "distance from the MAP estimate to the true position"),
        ("cb_pairs", "pairs", "pairs in the communication buffer as sent this step; 0 for cbdf and cf"),
        ("cb_bytes", "bytes", "encoded size of what this estimator sends one neighbour this step; 0 for cf"),
        ("sent_bytes", "bytes", "cb_bytes times the links out of this agent up this step (cbdf: summed over rounds); 0 for cf"),
        ("recv_bytes", "bytes", "encoded size of this estimator's payloads accepted this step; 0 for cf"),
        ("cov_xx", "m^2", "posterior covariance over cell centres, xx"),
        ("cov_xy", "m^2", "posterior covariance, xy"),
        ("cov_yy", "m^2", "posterior covariance, yy"),
        ("true_mass", "probability", "mass of the cell holding the true position"),
        ("diverged", "flag", "1: a filter stage found no cell consistent with the evidence; the previous PDF was kept"),
        ("stored_lag", "steps", "this step minus the time of the estimator's stored PDF; 0 for cbdf and cf"),
        ("lost_pairs", "pairs", "pairs this estimator will never fuse, since its process started; 0 for cbdf and cf"),
        ("nees", "", "normalised estimation error squared of the mean; empty when the covariance is singular"),
    ]),
    ("obstacles.csv", crate::obstacles::HEADER, &[
        ("step", "step", "the step"),
        ("obstacle", "id", "index into run.json obstacles"),
        ("x", "m", "true centre x"),
        ("y", "m", "true centre y"),
    ]),
    ("plans.csv", crate::plans::HEADER, &[
        ("step", "step", "the step"),
        ("agent", "id", "the planned robot"),
        ("planner", "name", "tracking (Planner A) or search (Planner B)"),
        ("next_x", "m", "the pose the robot drives to for the next step, x"),
        ("next_y", "m", "y of that pose"),
        ("next_theta", "rad", "heading of that pose"),
        ("speed", "m/s", "speed after the step"),
        ("input1", "rad/s or m/s", "unicycle: omega (rad/s); simple unicycle: v (m/s)"),
        ("input2", "m/s^2 or rad/s", "unicycle: a (m/s^2); simple unicycle: omega (rad/s)"),
        ("objective", "", "the plan's objective value; inf for a fallback"),
        ("iterations", "", "SQP iterations; 0 for a fallback"),
        ("solve_us", "us", "wall time of the planning step"),
        ("fallback", "text", "empty when solved; otherwise why not"),
        ("fallbacks", "", "fallbacks so far"),
        ("clearance", "m", "distance to the nearest obstacle boundary, negative inside; empty without obstacles"),
        ("detected", "flag", "the robot's sensor detected target 0 this step"),
        ("kalman_x", "m", "Planner A: Kalman mean x after this step's update"),
        ("kalman_y", "m", "Planner A: Kalman mean y"),
        ("tr_p", "m^2", "Planner A: trace of the Kalman covariance"),
        ("pnd", "probability", "Planner B: probability of no detection along the plan"),
        ("components", "", "Planner B: mixture components fitted"),
        ("localised", "flag", "Planner B: the stopping rule holds"),
    ]),
    ("plan_paths.csv", crate::plan_paths::HEADER, &[
        ("step", "step", "the step the plan was made at"),
        ("agent", "id", "the planned robot"),
        ("i", "steps", "how far ahead: the position for step + i"),
        ("x", "m", "planned x"),
        ("y", "m", "planned y"),
    ]),
    ("aggregate.csv", crate::aggregate::HEADER, &[
        ("step", "step", "the step"),
        ("estimator", "name", "estimator, cf included"),
        ("target", "id", "the target"),
        ("trials", "trials", "trials with rows for this step, estimator and target"),
        ("samples", "rows", "rows they have in all"),
        ("error_mean", "m", "per trial the mean error over its agents, then the mean over trials"),
        ("error_sd_trials", "m", "sample standard deviation of those per-trial means"),
        ("error_sd_pooled", "m", "sample standard deviation of all samples"),
        ("entropy_mean", "nats", "as error_mean, for entropy"),
        ("entropy_sd_trials", "nats", "as error_sd_trials, for entropy"),
        ("entropy_sd_pooled", "nats", "as error_sd_pooled, for entropy"),
    ]),
];

/// The other files, described in a line each.
const FILES: &[(&str, &str)] = &[
    ("run.json", "the resolved scenario and the run's provenance (version, commit, swarm_id, transport)"),
    ("schema.json", "this description"),
    ("events.jsonl", "one JSON object per line: step, event (its kind) and the kind's fields"),
    ("summary.json", "final figures, written when the run ends"),
    ("pdf/<estimator>/a<agent>_t<target>_k<step>.npy", "a full PDF: NumPy .npy 1.0, '<f8', C order, shape (ny, nx), element [iy][ix] the mass of cell (ix, iy); the grid is in pdf/grid.json and run.json grid"),
    ("pdf/grid.json", "the grid of every PDF: origin, cell size, shape, bounds"),
    ("logs/agent-<i>.log", "standard error of agent i (plain text, info and above by default)"),
    ("logs/host.log", "with transport memory: standard error of the one process running every robot"),
];

/// `pdf/grid.json` for the grid `(x_min, x_max, y_min, y_max, nx, ny)`.
pub fn grid_json(x: (f64, f64), y: (f64, f64), nx: usize, ny: usize) -> Value {
    let (dx, dy) = ((x.1 - x.0) / nx as f64, (y.1 - y.0) / ny as f64);
    json!({
        "x_min": x.0, "x_max": x.1, "y_min": y.0, "y_max": y.1, "nx": nx, "ny": ny,
        "origin": [x.0, y.0],
        "cell_size": [dx, dy],
        "shape": [ny, nx],
        "units": "m",
        "layout": "row-major, element [iy][ix] (flat iy * nx + ix) is cell (ix, iy); cell (ix, iy) covers [x_min + ix*dx, x_min + (ix+1)*dx) x [y_min + iy*dy, y_min + (iy+1)*dy); its centre is the midpoint",
    })
}

/// The whole description, as `schema.json` holds it.
pub fn json() -> Value {
    let mut files = Map::new();
    for (file, header, cols) in COLUMNS {
        let columns: Vec<Value> = header
            .split(',')
            .map(|name| {
                let (unit, meaning) = cols.iter().find(|c| c.0 == name).map_or(("", ""), |c| (c.1, c.2));
                json!({ "name": name, "unit": unit, "meaning": meaning })
            })
            .collect();
        files.insert((*file).into(), json!({ "format": "csv", "header": header, "columns": columns }));
    }
    for (file, what) in FILES {
        files.insert((*file).into(), json!({ "what": what }));
    }
    json!({
        "schema_version": SCHEMA_VERSION,
        "document": "docs/RECORD.md",
        "contract": "names are never renamed or removed; new files, columns, keys and event kinds may be added: read CSV columns by header name and ignore what you do not know",
        "units": {
            "position": "m", "distance": "m", "covariance": "m^2", "angle": "rad, counter-clockwise from +x, wrapped into (-pi, pi]",
            "entropy": "nats", "size": "bytes", "duration": "as named in the key (_s, _ms, _us)", "step": "counted from 1; 0 only in events.jsonl (start-up)",
        },
        "csv": "comma separated, one header row, no quoting; floats in Rust's shortest exact form; inf, -inf and NaN where noted; flags 0 or 1; an empty field is no value",
        "ids": "agents and targets from 0 in the scenario's order; the centralised filter is agent -1, estimator cf",
        "files": files,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_written_column_is_described_and_nothing_else() {
        for (file, header, cols) in COLUMNS {
            let names: Vec<&str> = header.split(',').collect();
            let described: Vec<&str> = cols.iter().map(|c| c.0).collect();
            assert_eq!(names, described, "{file}: the header and its description differ");
            for c in cols.iter() {
                assert!(!c.2.is_empty(), "{file}: {} has no meaning", c.0);
            }
        }
    }

    #[test]
    fn record_md_names_every_column_and_file() {
        let doc = include_str!("../../docs/RECORD.md");
        for (file, _, cols) in COLUMNS {
            assert!(doc.contains(&format!("`{file}`")), "RECORD.md does not name {file}");
            for c in cols.iter() {
                assert!(doc.contains(&format!("`{}`", c.0)), "RECORD.md does not name {file}'s column {}", c.0);
            }
        }
        for (file, _) in FILES {
            assert!(doc.contains(&format!("`{file}`")), "RECORD.md does not name {file}");
        }
    }

    #[test]
    fn the_schema_lists_the_headers() {
        let s = json();
        assert_eq!(s["files"]["estimates.csv"]["header"], crate::estimates::HEADER);
        assert_eq!(s["files"]["measurements.csv"]["columns"][6]["name"], "sensor");
        let g = grid_json((0.0, 100.0), (-10.0, 10.0), 100, 4);
        assert_eq!(g["cell_size"], json!([1.0, 5.0]));
        assert_eq!(g["shape"], json!([4, 100]));
    }
}
