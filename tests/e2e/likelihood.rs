//! The test's own sensor likelihoods and record readers for product checks:
//! written from ALGORITHMS.md section 2a, independently of the agent's code.

use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::Path;

use crate::common::*;

pub struct Sensor {
    kind: String,
    sigma: f64,
}

fn log_normal(residual: f64, sigma: f64) -> f64 {
    -0.5 * (residual / sigma).powi(2) - (sigma * (2.0 * PI).sqrt()).ln()
}

fn wrap(a: f64) -> f64 {
    let mut a = a % (2.0 * PI);
    if a > PI {
        a -= 2.0 * PI;
    } else if a <= -PI {
        a += 2.0 * PI;
    }
    a
}

fn log_likelihood(s: &Sensor, robot: (f64, f64), z: f64, cell: (f64, f64)) -> f64 {
    let (dx, dy) = (cell.0 - robot.0, cell.1 - robot.1);
    match s.kind.as_str() {
        "range" => log_normal(z - dx.hypot(dy), s.sigma),
        "bearing" => log_normal(wrap(z - dy.atan2(dx)), s.sigma),
        other => panic!("these tests know range and bearing sensors, not {other}"),
    }
}

/// A static-target record read back: per pair (agent j, step t) the log
/// likelihood of its reading in every cell, and the links of every step.
pub struct StaticRecord {
    pub n: usize,
    pub steps: usize,
    pub cells: usize,
    pub pair_log: BTreeMap<(usize, usize), Vec<f64>>,
    /// `links[k - 1]`: directed links up during step `k`.
    pub links: Vec<Vec<(usize, usize)>>,
}

impl StaticRecord {
    pub fn read(out: &Path) -> StaticRecord {
        let run_json = json(&out.join("run.json"));
        let steps = run_json["steps"].as_u64().unwrap() as usize;
        let grid = &run_json["grid"];
        let g = |k: &str| grid[k].as_f64().unwrap();
        let (nx, ny) = (grid["nx"].as_u64().unwrap() as usize, grid["ny"].as_u64().unwrap() as usize);
        let (dx, dy) = ((g("x_max") - g("x_min")) / nx as f64, (g("y_max") - g("y_min")) / ny as f64);
        let centres: Vec<(f64, f64)> = (0..nx * ny)
            .map(|c| (g("x_min") + ((c % nx) as f64 + 0.5) * dx, g("y_min") + ((c / nx) as f64 + 0.5) * dy))
            .collect();
        let sensors: Vec<Sensor> = run_json["agents"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| {
                let s = &a["sensor"];
                assert!(s["max_range"].is_null() && s["fov"].is_null(), "these tests assume unlimited sensors");
                Sensor { kind: s["kind"].as_str().unwrap().to_owned(), sigma: s["sigma"].as_f64().unwrap() }
            })
            .collect();
        let n = sensors.len();
        let mut pose = BTreeMap::new();
        for r in robots(out) {
            pose.insert((r.step as usize, usize::from(r.agent)), (r.x, r.y));
        }
        let mut links = vec![Vec::new(); steps];
        for r in topology(out) {
            links[r.step as usize - 1].push((usize::from(r.from), usize::from(r.to)));
        }
        let mut pair_log = BTreeMap::new();
        for r in measurements(out) {
            assert!(r.detected, "unlimited sensors always detect");
            let (t, j) = (r.step as usize, usize::from(r.agent));
            let z = r.z1.expect("a detection has z1");
            let robot = pose[&(t, j)];
            let l: Vec<f64> = centres.iter().map(|&c| log_likelihood(&sensors[j], robot, z, c)).collect();
            pair_log.insert((j, t), l);
        }
        StaticRecord { n, steps, cells: nx * ny, pair_log, links }
    }

    /// The normalised product (uniform prior) of the pairs `included` says.
    pub fn product(&self, included: impl Fn(usize, usize) -> bool) -> Vec<f64> {
        let mut log = vec![0.0; self.cells];
        for ((j, t), l) in &self.pair_log {
            if included(*j, *t) {
                for (a, b) in log.iter_mut().zip(l) {
                    *a += b;
                }
            }
        }
        let max = log.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let w: Vec<f64> = log.iter().map(|l| (l - max).exp()).collect();
        let sum: f64 = w.iter().sum();
        w.into_iter().map(|x| x / sum).collect()
    }
}

pub fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}
