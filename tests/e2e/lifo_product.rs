//! DBF.md section 3, checked from the record alone: for a static target on
//! a fixed graph, agent i's LIFO posterior at step K is the normalised
//! product of the likelihoods of every pair (j, t) with t <= K - d(i, j),
//! and CF's is the product of all pairs. The likelihoods are computed here,
//! independently of the agent's code, from run.json, robots.csv and
//! measurements.csv.

use std::collections::{BTreeMap, VecDeque};
use std::f64::consts::PI;

use crate::common::*;

/// Absolute tolerance on a cell's mass. The agents multiply step by step
/// and renormalise each time; rounding adds up to ~1e-14 relative over 50
/// steps, far below this, while any missing or extra pair moves masses by
/// orders of magnitude more.
const TOLERANCE: f64 = 1e-9;

struct Sensor {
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
        other => panic!("this test knows range and bearing sensors, not {other}"),
    }
}

fn hops(links: &[(usize, usize)], n: usize, from: usize) -> Vec<usize> {
    let mut d = vec![usize::MAX; n];
    d[from] = 0;
    let mut queue = VecDeque::from([from]);
    while let Some(u) = queue.pop_front() {
        for &(a, b) in links {
            if a == u && d[b] == usize::MAX {
                d[b] = d[u] + 1;
                queue.push_back(b);
            }
        }
    }
    d
}

fn normalised(log: &[f64]) -> Vec<f64> {
    let max = log.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let w: Vec<f64> = log.iter().map(|l| (l - max).exp()).collect();
    let sum: f64 = w.iter().sum();
    w.into_iter().map(|x| x / sum).collect()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[test]
fn lifo_and_cf_posteriors_are_products_of_the_delivered_likelihoods() {
    let out = out_dir("lifo_product");
    run("ring6-static-hetero.toml", &out, &[]);
    let run_json = json(&out.join("run.json"));
    let k_final = run_json["steps"].as_u64().unwrap() as usize;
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
            assert!(s["max_range"].is_null() && s["fov"].is_null(), "this test assumes unlimited sensors");
            Sensor { kind: s["kind"].as_str().unwrap().to_owned(), sigma: s["sigma"].as_f64().unwrap() }
        })
        .collect();
    let n = sensors.len();

    let mut pose = BTreeMap::new();
    for r in Csv::read(&out.join("robots.csv")).records() {
        let key = (r["step"].parse::<usize>().unwrap(), r["agent"].parse::<usize>().unwrap());
        pose.insert(key, (r["x"].parse::<f64>().unwrap(), r["y"].parse::<f64>().unwrap()));
    }
    let links: Vec<(usize, usize)> = Csv::read(&out.join("topology.csv"))
        .records()
        .iter()
        .filter(|r| r["step"] == "1")
        .map(|r| (r["from"].parse().unwrap(), r["to"].parse().unwrap()))
        .collect();

    // log L of every pair (agent j, step t), per cell.
    let mut pair_log: BTreeMap<(usize, usize), Vec<f64>> = BTreeMap::new();
    for r in Csv::read(&out.join("measurements.csv")).records() {
        assert_eq!(r["detected"], "1", "unlimited sensors always detect");
        let (t, j) = (r["step"].parse::<usize>().unwrap(), r["agent"].parse::<usize>().unwrap());
        let z: f64 = r["z1"].parse().unwrap();
        let robot = pose[&(t, j)];
        let l = centres.iter().map(|&c| log_likelihood(&sensors[j], robot, z, c)).collect();
        pair_log.insert((j, t), l);
    }
    assert_eq!(pair_log.len(), n * k_final);

    let product = |included: &dyn Fn(usize, usize) -> bool| -> Vec<f64> {
        let mut log = vec![0.0; nx * ny]; // uniform prior
        for ((j, t), l) in &pair_log {
            if included(*j, *t) {
                for (a, b) in log.iter_mut().zip(l) {
                    *a += b;
                }
            }
        }
        normalised(&log)
    };

    for i in 0..n {
        let d = hops(&links, n, i);
        let expected = product(&|j, t| t + d[j] <= k_final);
        let (_, got) = npy(&out.join(format!("pdf/lifo/a{i}_t0_k{k_final}.npy")));
        let diff = max_diff(&expected, &got);
        assert!(diff < TOLERANCE, "agent {i}: posterior differs from the product by {diff}");
        // Not the CF product: agents far from j lack j's latest pairs.
        let all = product(&|_, _| true);
        assert!(max_diff(&all, &got) > 1e3 * TOLERANCE, "agent {i} has every pair, LIFO delays none?");
    }
    let (_, cf) = npy(&out.join(format!("pdf/cf/a-1_t0_k{k_final}.npy")));
    let diff = max_diff(&product(&|_, _| true), &cf);
    assert!(diff < TOLERANCE, "CF posterior differs from the product of all pairs by {diff}");
}
