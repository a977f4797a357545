//! Working with a person (issue 16) end to end: a task run records the
//! layout, both paths, the robot's belief at each step and its plans; the
//! robot's moves and the person's stay within one step's reach; and each
//! of the four robots, run as an agent process against the orchestrator's
//! simulated person, does exactly what the teamwork crate's simulation of
//! the same layout, person and seed does.

use std::path::Path;

use record::tasks::{BeliefRow, DoneRow, PathRow, PlanRow};
use teamwork::robot::{RobotConfig, RobotKind};
use teamwork::sim::{run as simulate, SimConfig};
use teamwork::{Layout, PersonModel, Task, TaskKind, P2};

use crate::common::*;

const CONFIG: &str = "tasks-bayesian.toml";

fn layout_of(tasks_json: &serde_json::Value) -> Layout {
    let p = |v: &serde_json::Value| P2::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap());
    Layout {
        person: p(&tasks_json["person_start"]),
        robot: p(&tasks_json["robot_start"]),
        tasks: tasks_json["tasks"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| Task {
                at: P2::new(t["x"].as_f64().unwrap(), t["y"].as_f64().unwrap()),
                kind: if t["kind"] == "joint" { TaskKind::Joint } else { TaskKind::One },
            })
            .collect(),
        speed: tasks_json["speed"].as_f64().unwrap(),
        side: tasks_json["side"].as_f64().unwrap(),
    }
}

/// The shipped config with another robot, in `out`'s parent.
fn config_with(robot: &str, out: &Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(config(CONFIG)).unwrap();
    let text = text.replace("robot = \"bayesian_predictive\"", &format!("robot = \"{robot}\""));
    let path = out.with_extension("toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn run_config(cfg: &Path, out: &Path) {
    let output = swarm(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]).output().unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
}

#[test]
fn a_task_run_records_layout_paths_belief_and_plans() {
    let out = out_dir("tasks_record");
    run(CONFIG, &out, &[]);
    let t = json(&out.join("tasks.json"));
    let o = &t["outcome"];
    assert_eq!(o["all_done"], true, "{o}");
    let n = t["tasks"].as_array().unwrap().len();
    let (speed, dt) = (t["speed"].as_f64().unwrap(), t["dt"].as_f64().unwrap());
    assert_eq!(json(&out.join("run.json"))["tasks"]["robot"], "bayesian_predictive");

    // Both paths, from the starts, each step within reach.
    let paths: Vec<PathRow> = csv(&out, "tasks_paths.csv");
    assert_eq!(paths.len(), 400);
    assert_eq!((paths[0].person_x, paths[0].person_y), (t["person_start"][0].as_f64().unwrap(), t["person_start"][1].as_f64().unwrap()));
    for w in paths.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        assert!((b.robot_x - a.robot_x).hypot(b.robot_y - a.robot_y) <= speed * dt + 1e-9, "{a:?} {b:?}");
        assert!((b.person_x - a.person_x).hypot(b.person_y - a.person_y) <= speed * dt + 1e-9, "{a:?} {b:?}");
    }
    // robots.csv follows the robot's task path.
    let poses = robots(&out);
    for (r, p) in poses.iter().zip(&paths) {
        assert_eq!((r.x, r.y), (p.robot_x, p.robot_y));
    }

    // The belief: over the remaining tasks, a distribution, every step
    // until the last task is done.
    let done: Vec<DoneRow> = csv(&out, "tasks_done.csv");
    assert_eq!(done.len(), n);
    let last = o["completion_step"].as_u64().unwrap() as u32;
    assert_eq!(done.iter().map(|d| d.step).max(), Some(last));
    assert!((o["completion_s"].as_f64().unwrap() - f64::from(last) * dt).abs() < 1e-9);
    let belief: Vec<BeliefRow> = csv(&out, "tasks_belief.csv");
    for k in 1..=last {
        let at: Vec<_> = belief.iter().filter(|b| b.step == k).collect();
        let left = done.iter().filter(|d| d.step >= k).count();
        assert_eq!(at.len(), left, "step {k}");
        let sum: f64 = at.iter().map(|b| b.p).sum();
        assert!((sum - 1.0).abs() < 1e-9, "step {k}: belief sums to {sum}");
    }
    // Where the person had a goal, the robot's belief in it is at the end
    // of a leg mostly high: its mean over the steps is above uniform.
    let mut on_goal = Vec::new();
    for p in &paths[..last as usize] {
        if let Some(g) = p.person_goal {
            let b = belief.iter().find(|b| b.step == p.step && b.task == g).map_or(0.0, |b| b.p);
            let left = done.iter().filter(|d| d.step >= p.step).count() as f64;
            on_goal.push(b * left);
        }
    }
    let lift = on_goal.iter().sum::<f64>() / on_goal.len() as f64;
    assert!(lift > 1.5, "belief in the person's true goal is {lift:.2} x uniform on average");

    // Plans: the first at step 1, every deviation starts the person on the
    // inferred task.
    let plans: Vec<PlanRow> = csv(&out, "tasks_plans.csv");
    assert_eq!(plans[0].step, 1);
    assert_eq!(plans[0].reason, "start");
    assert_eq!(plans.len() as u64, o["plans"].as_u64().unwrap());
    for p in &plans {
        if let Some(f) = p.person_first {
            assert_eq!(p.person_plan.split(' ').next(), Some(f.to_string().as_str()), "{p:?}");
        }
    }

    // The report's section.
    let report = swarm(&["report", out.to_str().unwrap()]).output().unwrap();
    assert!(report.status.success());
    let md = std::fs::read_to_string(out.join("report").join("summary.md")).unwrap();
    assert!(md.contains("## Working with a person"), "{md}");
}

/// Each robot kind in the runtime equals the crate's simulation of the same
/// layout, person and seed: same completion, same one-agent counts, same
/// plans.
#[test]
fn the_four_robots_run_as_agents_as_they_simulate() {
    for kind in RobotKind::ALL {
        let out = out_dir(&format!("tasks_{}", kind.name()));
        let cfg = config_with(kind.name(), &out);
        run_config(&cfg, &out);
        let t = json(&out.join("tasks.json"));
        let o = &t["outcome"];
        let layout = layout_of(&t);
        let seed = json(&out.join("run.json"))["seed"].as_u64().unwrap();
        let sim = simulate(&layout, PersonModel::default(), RobotConfig::new(kind), seed, &SimConfig::default());
        assert_eq!(o["completion_s"].as_f64(), sim.completion, "{}", kind.name());
        assert_eq!(o["robot_one_agent"].as_u64(), Some(sim.robot_one_agent as u64), "{}", kind.name());
        assert_eq!(o["contested_one_agent"].as_u64(), Some(sim.contested_one_agent as u64), "{}", kind.name());
        let plans: Vec<PlanRow> = csv(&out, "tasks_plans.csv");
        assert_eq!(plans.len(), sim.changes.len(), "{}", kind.name());
        for (p, c) in plans.iter().zip(&sim.changes) {
            assert_eq!(p.step, c.step + 1, "{}", kind.name());
            let ids = |v: &[usize]| v.iter().map(usize::to_string).collect::<Vec<_>>().join(" ");
            assert_eq!(p.robot_plan, ids(&c.plan.robot), "{}", kind.name());
        }
    }
}
