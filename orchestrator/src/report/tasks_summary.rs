//! summary.md's section of a task run (issue 16): from each record's
//! `tasks.json`, the robot, the layout, and the outcome (completion time,
//! one-agent tasks by whom, re-plans, how often the robot's most probable
//! goal was not the person's). For a folder of trials: one row per trial
//! and the mean.

use std::fmt::Write as _;

use record::Loaded;
use serde_json::Value;

fn tasks_json(r: &Loaded) -> Option<Value> {
    let text = std::fs::read_to_string(r.dir.join("tasks.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// Appends the section when any record is a task run.
pub fn render(out: &mut String, records: &[Loaded]) {
    let runs: Vec<(usize, Value)> = records.iter().enumerate().filter_map(|(i, r)| Some((i, tasks_json(r)?))).collect();
    let Some((_, first)) = runs.first() else { return };
    let tasks = first["tasks"].as_array().map_or(&[][..], Vec::as_slice);
    let joint = tasks.iter().filter(|t| t["kind"] == "joint").count();
    let _ = writeln!(out, "## Working with a person\n");
    let _ = writeln!(
        out,
        "Robot `{}` (allocation by {}), {} one-agent and {} joint tasks, speed {} m/s, {} s per step (tasks.json). \
         The robot's one-agent tasks leave out those it did while the person was heading for them (contested), \
         as the dissertation did (section 6.2.4, footnote 4).\n",
        first["robot"].as_str().unwrap_or("?"),
        first["solver"].as_str().unwrap_or("?"),
        tasks.len() - joint,
        joint,
        first["speed"],
        first["dt"],
    );
    let _ = writeln!(out, "| trial | completion [s] | robot one-agent | person one-agent | contested | plans | belief error |");
    let _ = writeln!(out, "|---:|---:|---:|---:|---:|---:|---:|");
    let mut sums = [0.0; 6];
    let mut n = 0.0;
    for (i, v) in &runs {
        let o = &v["outcome"];
        let f = |k: &str| o[k].as_f64();
        let cells = [f("completion_s"), f("robot_one_agent"), f("person_one_agent"), f("contested_one_agent"), f("plans"), f("belief_error_rate")];
        let shown: Vec<String> = cells
            .iter()
            .enumerate()
            .map(|(c, x)| match (c, x) {
                (_, None) => "not done".to_owned(),
                (0, Some(x)) => format!("{x:.1}"),
                (5, Some(x)) => format!("{:.0}%", 100.0 * x),
                (_, Some(x)) => format!("{x:.0}"),
            })
            .collect();
        let _ = writeln!(out, "| {i} | {} |", shown.join(" | "));
        if cells.iter().all(Option::is_some) {
            n += 1.0;
            for (s, x) in sums.iter_mut().zip(cells) {
                *s += x.unwrap_or_default();
            }
        }
    }
    if runs.len() > 1 && n > 0.0 {
        let m: Vec<f64> = sums.iter().map(|s| s / n).collect();
        let _ = writeln!(
            out,
            "| mean ({n} done) | {:.2} | {:.2} | {:.2} | {:.2} | {:.1} | {:.0}% |",
            m[0], m[1], m[2], m[3], m[4], 100.0 * m[5]
        );
    }
    out.push('\n');
}
