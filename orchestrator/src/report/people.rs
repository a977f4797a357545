//! Tables 5.1-5.3 of chapter 5 from the people files of each trial:
//! RMS estimation error per estimator and axis (Table 5.1), mean absolute
//! prediction error over the horizon for IMM-UKF and PIMM-UKF (Table 5.2,
//! the dissertation's `(1/N) sum_i |p~_{k+i|k} - p_{k+i}|` per axis),
//! and the follower's mean distance and speed difference to the person
//! (Table 5.3), each as mean and standard deviation over the trials.
//! The first 20 steps (10 s) are left out of 5.1-5.2: every filter starts
//! at rest.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

use record::people::{EstimateRow, FollowRow, PersonRow, PredictionRow};
use record::read::RecordDir;

/// Steps skipped while the filters settle.
pub const SETTLE: u32 = 20;

/// One trial's figures.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trial {
    /// estimator -> RMS error of (px, py, vx, vy).
    pub rms: BTreeMap<String, [f64; 4]>,
    /// estimator -> mean absolute prediction error of (x, y).
    pub prediction: BTreeMap<String, [f64; 2]>,
    /// Mean distance to the person and mean speed difference (robot - person).
    pub distance: f64,
    pub speed_difference: f64,
    pub min_distance: f64,
    /// Least clearance to an obstacle over the run (None without obstacles).
    pub min_clearance: Option<f64>,
}

/// The figures of one record folder, or `None` without people files.
pub fn trial(dir: &Path) -> Option<Trial> {
    let r = RecordDir::new(dir);
    let people: Vec<PersonRow> = r.csv("people.csv").ok()?;
    let estimates: Vec<EstimateRow> = r.csv("person_estimates.csv").ok()?;
    let predictions: Vec<PredictionRow> = r.csv("person_predictions.csv").ok()?;
    let follow: Vec<FollowRow> = r.csv("follow.csv").ok()?;
    let truth: BTreeMap<(u32, u16), PersonRow> = people.iter().map(|p| ((p.step, p.person), *p)).collect();
    let mut out = Trial::default();
    let mut sums: BTreeMap<String, ([f64; 4], usize)> = BTreeMap::new();
    for e in estimates.iter().filter(|e| e.step > SETTLE) {
        let Some(t) = truth.get(&(e.step, e.person)) else { continue };
        let s = sums.entry(e.estimator.clone()).or_default();
        for (i, d) in [e.px - t.x, e.py - t.y, e.vx - t.vx, e.vy - t.vy].into_iter().enumerate() {
            s.0[i] += d * d;
        }
        s.1 += 1;
    }
    for (k, (s, n)) in sums {
        out.rms.insert(k, s.map(|v| (v / n.max(1) as f64).sqrt()));
    }
    let mut psum: BTreeMap<String, ([f64; 2], usize)> = BTreeMap::new();
    for p in predictions.iter().filter(|p| p.step > SETTLE) {
        let Some(t) = truth.get(&(p.step + p.i as u32, p.person)) else { continue };
        let s = psum.entry(p.estimator.clone()).or_default();
        s.0[0] += (p.x - t.x).abs();
        s.0[1] += (p.y - t.y).abs();
        s.1 += 1;
    }
    for (k, (s, n)) in psum {
        out.prediction.insert(k, s.map(|v| v / n.max(1) as f64));
    }
    let n = follow.len().max(1) as f64;
    out.distance = follow.iter().map(|f| f.distance).sum::<f64>() / n;
    out.speed_difference = follow.iter().map(|f| f.robot_speed - f.person_speed).sum::<f64>() / n;
    out.min_distance = follow.iter().map(|f| f.distance).fold(f64::INFINITY, f64::min);
    out.min_clearance = follow.iter().filter_map(|f| f.clearance).reduce(f64::min);
    Some(out)
}

/// Mean and (sample) standard deviation.
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 { v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (m, var.sqrt())
}

fn cell(v: &[f64]) -> String {
    let (m, s) = mean_std(v);
    format!("{m:.3} ± {s:.3}")
}

/// The tables as markdown (nothing without people files).
pub fn render(out: &mut String, dirs: &[&Path]) {
    let trials: Vec<Trial> = dirs.iter().filter_map(|d| trial(d)).collect();
    if trials.is_empty() {
        return;
    }
    let n = trials.len();
    let _ = writeln!(out, "## Following a person (chapter 5, {n} trial(s), mean ± std over trials)\n");
    let _ = writeln!(out, "Table 5.1, RMS estimation error (after the first {SETTLE} steps):\n");
    let _ = writeln!(out, "| estimator | px [m] | py [m] | vx [m/s] | vy [m/s] |\n|---|---|---|---|---|");
    for e in ["ukf-uniform", "ukf-turn", "imm-ukf"] {
        let col = |i: usize| cell(&trials.iter().filter_map(|t| t.rms.get(e).map(|r| r[i])).collect::<Vec<_>>());
        let _ = writeln!(out, "| {e} | {} | {} | {} | {} |", col(0), col(1), col(2), col(3));
    }
    let _ = writeln!(out, "\nTable 5.2, mean absolute prediction error over the horizon:\n");
    let _ = writeln!(out, "| estimator | x [m] | y [m] |\n|---|---|---|");
    for e in ["imm-ukf", "pimm-ukf"] {
        let col = |i: usize| cell(&trials.iter().filter_map(|t| t.prediction.get(e).map(|r| r[i])).collect::<Vec<_>>());
        let _ = writeln!(out, "| {e} | {} | {} |", col(0), col(1));
    }
    let d: Vec<f64> = trials.iter().map(|t| t.distance).collect();
    let v: Vec<f64> = trials.iter().map(|t| t.speed_difference).collect();
    let min_d = trials.iter().map(|t| t.min_distance).fold(f64::INFINITY, f64::min);
    let min_c = trials.iter().filter_map(|t| t.min_clearance).reduce(f64::min);
    let _ = writeln!(out, "\nTable 5.3, the follower:\n");
    let _ = writeln!(out, "| distance [m] | speed difference [m/s] | closest to the person [m] | closest to an obstacle [m] |\n|---|---|---|---|");
    let _ = writeln!(out, "| {} | {} | {min_d:.3} | {} |\n", cell(&d), cell(&v), min_c.map_or("-".into(), |c| format!("{c:.3}")));
}

/// Fig. 5.10's top: the follower's distance to the person against the
/// step in the first trial, with the comfort distance and the safe
/// distance (`None` without `follow.csv`).
pub fn distance_chart(dir: &Path, title: String) -> Option<super::plots::lines::LineChart> {
    use super::metrics::Averaged;
    use super::plots::lines::{HLine, Line, LineChart};
    let follow: Vec<FollowRow> = RecordDir::new(dir).csv("follow.csv").ok()?;
    if follow.is_empty() {
        return None;
    }
    let run = RecordDir::new(dir).run().ok();
    let planning = run.as_ref().and_then(|r| r.planning.as_ref());
    let comfort = planning.and_then(|p| p.settings.get("comfort")).and_then(|v| v.as_f64()).unwrap_or(2.8);
    let safe = planning.and_then(|p| p.safe_distance).unwrap_or(1.0);
    let steps: Vec<u32> = follow.iter().map(|f| f.step).collect();
    let curve = |mean: Vec<f64>| Averaged { sd: vec![0.0; mean.len()], steps: steps.clone(), mean, n: 1 };
    let line = |label: &str, colour, dashed, data| Line { label: label.into(), colour, width: 2, dashed, band: false, data };
    Some(LineChart {
        title,
        x_desc: "step".into(),
        y_desc: "distance to the person [m]".into(),
        lines: vec![
            line("robot to person", super::plots::estimator_colour(0), false, curve(follow.iter().map(|f| f.distance).collect())),
            line("safe distance", super::plots::CF_COLOUR, true, curve(vec![safe; steps.len()])),
        ],
        hline: Some(HLine { label: "comfort distance".into(), value: comfort }),
        markers: Vec::new(),
    })
}

/// The person's true path, and the PIMM-UKF's predicted positions at
/// `steps`, as tracks of the trajectories figure (Fig. 5.4).
pub fn person_tracks(dir: &Path, steps: &[u32]) -> Vec<super::plots::field::TargetTrack> {
    use super::plots::field::TargetTrack;
    let r = RecordDir::new(dir);
    let Ok(people) = r.csv::<PersonRow>("people.csv") else { return Vec::new() };
    let predictions: Vec<PredictionRow> = r.csv("person_predictions.csv").unwrap_or_default();
    let mut out = vec![TargetTrack {
        label: "person".into(),
        path: people.iter().map(|p| (p.x, p.y)).collect(),
        at: people.iter().filter(|p| steps.contains(&p.step)).map(|p| (p.x, p.y)).collect(),
    }];
    for &k in steps {
        let path: Vec<(f64, f64)> =
            predictions.iter().filter(|p| p.step == k && p.estimator == "pimm-ukf").map(|p| (p.x, p.y)).collect();
        if !path.is_empty() {
            out.push(TargetTrack { label: format!("PIMM-UKF prediction at step {k}"), at: path.last().copied().into_iter().collect(), path });
        }
    }
    out
}

/// The comfort and safe distances as circles about the person at `steps`
/// (Figs. 5.4, 5.10); none without `people.csv` or a follow planner.
pub fn person_rings(dir: &Path, steps: &[u32]) -> Vec<super::plots::field::Ring> {
    use super::plots::field::Ring;
    let r = RecordDir::new(dir);
    let Ok(people) = r.csv::<PersonRow>("people.csv") else { return Vec::new() };
    let run = r.run().ok();
    let Some(planning) = run.as_ref().and_then(|r| r.planning.as_ref()).filter(|p| p.settings.get("comfort").is_some()) else {
        return Vec::new();
    };
    let comfort = planning.settings.get("comfort").and_then(|v| v.as_f64()).unwrap_or(2.8);
    let safe = planning.safe_distance.unwrap_or(1.0);
    let rings = [("comfort distance", comfort, plotters::style::RGBColor(0, 128, 0)), ("safe distance", safe, plotters::style::RGBColor(200, 0, 0))];
    people
        .iter()
        .filter(|p| steps.contains(&p.step))
        .flat_map(|p| rings.map(|(label, radius, colour)| Ring { label: label.into(), centre: (p.x, p.y), radius, colour }))
        .collect()
}
