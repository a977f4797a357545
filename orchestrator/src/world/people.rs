//! People as ground truth (chapter 5, section 5.4.1): a person walks
//! through a cluttered field to a sequence of destinations on RRT paths,
//! shortcut into straight legs with sharp turns, some corners rounded,
//! at a speed that drifts between the bounds. Everything is drawn from
//! the run seed (counter-based draws, [`crate::links::draw`]), so the same
//! config and seed give the same field and path, and every trial of a
//! `--trials` run its own.
//!
//! [`materialise`] puts the generated obstacles into the scenario (so the
//! planners, the clearance checks and `obstacles.csv` see them) and
//! starts each planned robot a few metres from the person.

use protocol::planning::ObstacleShape;
use protocol::{Pose, Vec2};
use serde::Serialize;

use super::motion::Motion;
use super::obstacle::clearance;
use crate::links::draw;
use crate::scenario::{Obstacle, Scenario};

/// `[people]`: how the person's world is generated.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PeopleSpec {
    /// Obstacles generated in addition to the config's.
    pub obstacles: u32,
    pub destinations: u32,
    /// Walking speed bounds, m/s.
    pub speed: [f64; 2],
    /// Sensor samples per step (20 Hz at dt = 0.5: 10).
    pub samples: u32,
    /// Seconds per step (the planners' dt).
    pub dt: f64,
    /// Filled by [`materialise`]: the person's true position at every
    /// sample, `samples` per step for steps `1..=steps` (entry
    /// `(k - 1) * samples + j` is sample `j + 1` of step `k`).
    #[serde(skip)]
    pub track: Vec<Vec2>,
    /// Filled by [`materialise`].
    pub goals: Vec<[f64; 2]>,
}

/// Tags of the draws.
const TAG_OBSTACLE: u64 = 0x5045_4f42;
const TAG_GOAL: u64 = 0x5045_474c;
const TAG_RRT: u64 = 0x5045_5252;
const TAG_SPEED: u64 = 0x5045_5350;
const TAG_ROBOT: u64 = 0x5045_524f;

/// A uniform draw in `[lo, hi)` from the counters.
fn uniform(seed: u64, tags: &[u64], lo: f64, hi: f64) -> f64 {
    let u = (draw::draw(seed, tags) >> 11) as f64 / (1u64 << 53) as f64;
    lo + (hi - lo) * u
}

/// Clearance a person keeps to obstacles, m.
const PERSON_CLEARANCE: f64 = 1.5;
/// Margin of generated things from the field's edge, m.
const EDGE: f64 = 8.0;

fn free(obstacles: &[(ObstacleShape, Vec2)], p: Vec2, margin: f64) -> bool {
    obstacles.iter().all(|(s, c)| clearance(*s, *c, p) > margin)
}

/// Whether the segment `a -> b` keeps `margin` from every obstacle
/// (checked every 0.25 m).
fn segment_free(obstacles: &[(ObstacleShape, Vec2)], a: Vec2, b: Vec2, margin: f64) -> bool {
    let n = (a.dist(b) / 0.25).ceil().max(1.0) as usize;
    (0..=n).all(|i| {
        let t = i as f64 / n as f64;
        free(obstacles, Vec2::new(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)), margin)
    })
}

/// Seven (or `n`) circles and rectangles, none overlapping (3 m apart at
/// least, by their bounding circles).
fn generate_obstacles(seed: u64, n: u32, lo: Vec2, hi: Vec2) -> Vec<(ObstacleShape, Vec2)> {
    let mut out: Vec<(ObstacleShape, Vec2, f64)> = Vec::new();
    let mut attempt = 0u64;
    while out.len() < n as usize && attempt < 10_000 {
        attempt += 1;
        let t = |k: u64| [TAG_OBSTACLE, attempt, k];
        let circle = uniform(seed, &t(0), 0.0, 1.0) < 0.5;
        let (shape, r) = if circle {
            let r = uniform(seed, &t(1), 2.0, 6.0);
            (ObstacleShape::Circle { radius: r }, r)
        } else {
            let (w, h) = (uniform(seed, &t(1), 4.0, 14.0), uniform(seed, &t(2), 4.0, 14.0));
            (ObstacleShape::Rectangle { width: w, height: h }, 0.5 * w.hypot(h))
        };
        let c = Vec2::new(uniform(seed, &t(3), lo.x + EDGE + r, hi.x - EDGE - r), uniform(seed, &t(4), lo.y + EDGE + r, hi.y - EDGE - r));
        if out.iter().all(|(_, o, ro)| o.dist(c) > r + ro + 3.0) {
            out.push((shape, c, r));
        }
    }
    out.into_iter().map(|(s, c, _)| (s, c)).collect()
}

fn free_point(seed: u64, tag: u64, index: u64, obstacles: &[(ObstacleShape, Vec2)], lo: Vec2, hi: Vec2, margin: f64) -> Vec2 {
    for attempt in 0..10_000u64 {
        let p = Vec2::new(
            uniform(seed, &[tag, index, attempt, 0], lo.x + EDGE, hi.x - EDGE),
            uniform(seed, &[tag, index, attempt, 1], lo.y + EDGE, hi.y - EDGE),
        );
        if free(obstacles, p, margin) {
            return p;
        }
    }
    Vec2::new(0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y))
}

/// An RRT from `a` to `b` (steps of 3 m, one sample in ten the goal),
/// then greedy shortcuts: straight legs and sharp turns.
fn rrt(seed: u64, leg: u64, obstacles: &[(ObstacleShape, Vec2)], a: Vec2, b: Vec2, lo: Vec2, hi: Vec2) -> Vec<Vec2> {
    let mut nodes = vec![(a, usize::MAX)];
    let step: f64 = 3.0;
    let mut reached = None;
    for it in 0..20_000u64 {
        let goal = uniform(seed, &[TAG_RRT, leg, it, 0], 0.0, 1.0) < 0.1;
        let q = if goal {
            b
        } else {
            Vec2::new(uniform(seed, &[TAG_RRT, leg, it, 1], lo.x, hi.x), uniform(seed, &[TAG_RRT, leg, it, 2], lo.y, hi.y))
        };
        let (near, _) = nodes.iter().enumerate().fold((0, f64::INFINITY), |best, (i, n)| {
            let d = n.0.dist(q);
            if d < best.1 { (i, d) } else { best }
        });
        let from = nodes[near].0;
        let d = from.dist(q).max(1e-9);
        let s = step.min(d);
        let new = Vec2::new(from.x + (q.x - from.x) * s / d, from.y + (q.y - from.y) * s / d);
        if !segment_free(obstacles, from, new, PERSON_CLEARANCE) {
            continue;
        }
        nodes.push((new, near));
        if new.dist(b) < step && segment_free(obstacles, new, b, PERSON_CLEARANCE) {
            nodes.push((b, nodes.len() - 1));
            reached = Some(nodes.len() - 1);
            break;
        }
    }
    let mut path = Vec::new();
    let mut i = reached.unwrap_or(0);
    while i != usize::MAX {
        path.push(nodes[i].0);
        i = nodes[i].1;
    }
    path.reverse();
    if reached.is_none() {
        path.push(b);
    }
    // Shortcut: from each waypoint, the farthest one in sight.
    let mut out = vec![path[0]];
    let mut i = 0;
    while i + 1 < path.len() {
        let mut j = path.len() - 1;
        while j > i + 1 && !segment_free(obstacles, path[i], path[j], PERSON_CLEARANCE) {
            j -= 1;
        }
        out.push(path[j]);
        i = j;
    }
    out
}

/// The walk along the waypoints at a speed drifting within `speed`,
/// sampled every `t` seconds, `n` samples.
fn walk(seed: u64, waypoints: &[Vec2], speed: [f64; 2], t: f64, n: usize) -> Vec<Vec2> {
    let mut out = Vec::with_capacity(n);
    let (mut seg, mut along) = (0usize, 0.0);
    let mut v = 0.5 * (speed[0] + speed[1]);
    let mut target = v;
    for k in 0..n {
        // A new target speed every 4 s; the speed eases towards it.
        if k % ((4.0 / t).round().max(1.0) as usize) == 0 {
            target = uniform(seed, &[TAG_SPEED, k as u64], speed[0], speed[1]);
        }
        v += (target - v) * (t / 1.0).min(1.0);
        let mut left = v * t;
        while seg + 1 < waypoints.len() {
            let (a, b) = (waypoints[seg], waypoints[seg + 1]);
            let len = a.dist(b);
            if along + left <= len {
                along += left;
                break;
            }
            left -= len - along;
            seg += 1;
            along = 0.0;
        }
        let p = if seg + 1 < waypoints.len() {
            let (a, b) = (waypoints[seg], waypoints[seg + 1]);
            let f = along / a.dist(b).max(1e-9);
            Vec2::new(a.x + f * (b.x - a.x), a.y + f * (b.y - a.y))
        } else {
            *waypoints.last().unwrap_or(&Vec2::default())
        };
        out.push(p);
    }
    out
}

/// Rounds corners (one Chaikin pass) where the rounded path stays clear;
/// sharp turns remain where it would not.
fn round_corners(obstacles: &[(ObstacleShape, Vec2)], path: &[Vec2]) -> Vec<Vec2> {
    if path.len() < 3 {
        return path.to_vec();
    }
    let mut out = vec![path[0]];
    for w in path.windows(3) {
        let (a, b, c) = (w[0], w[1], w[2]);
        let q = Vec2::new(0.75 * b.x + 0.25 * a.x, 0.75 * b.y + 0.25 * a.y);
        let r = Vec2::new(0.75 * b.x + 0.25 * c.x, 0.75 * b.y + 0.25 * c.y);
        if segment_free(obstacles, q, r, PERSON_CLEARANCE) && a.dist(b) > 6.0 && b.dist(c) > 6.0 {
            out.extend([q, r]);
        } else {
            out.push(b);
        }
    }
    out.push(path[path.len() - 1]);
    out
}

/// The generated world and path of `scenario` (which must have `people`).
pub fn materialise(mut scenario: Scenario) -> Scenario {
    let Some(mut spec) = scenario.people.clone() else { return scenario };
    let g = scenario.grid;
    let (lo, hi) = (Vec2::new(g.x_min, g.y_min), Vec2::new(g.x_max, g.y_max));
    let seed = scenario.seed;
    let mut all: Vec<(ObstacleShape, Vec2)> = scenario.obstacles.iter().map(|o| (o.shape, o.motion.position_at(1))).collect();
    let generated = generate_obstacles(seed, spec.obstacles, lo, hi);
    all.extend(generated.iter().copied());
    for (shape, c) in &generated {
        scenario.obstacles.push(Obstacle { shape: *shape, motion: Motion::Static { at: *c, heading: 0.0 } });
    }
    let start = free_point(seed, TAG_GOAL, 0, &all, lo, hi, 4.0);
    let goals: Vec<Vec2> = (1..=u64::from(spec.destinations)).map(|i| free_point(seed, TAG_GOAL, i, &all, lo, hi, 3.0)).collect();
    let mut waypoints = vec![start];
    let mut from = start;
    for (leg, goal) in goals.iter().enumerate() {
        let legs = rrt(seed, leg as u64, &all, from, *goal, lo, hi);
        waypoints.extend(round_corners(&all, &legs).into_iter().skip(1));
        from = *goal;
    }
    let samples = spec.samples.max(1) as usize;
    let t = spec.dt / samples as f64;
    // Sample 0 is step 1's first sample: the person starts there.
    spec.track = walk(seed, &waypoints, spec.speed, t, scenario.steps as usize * samples);
    spec.goals = goals.iter().map(|g| [g.x, g.y]).collect();
    // Planned robots start 3-4 m from the person, facing it, in the clear.
    for (i, r) in scenario.robots.iter_mut().enumerate().filter(|(_, r)| r.planned) {
        for attempt in 0..1000u64 {
            let a = uniform(seed, &[TAG_ROBOT, i as u64, attempt, 0], 0.0, std::f64::consts::TAU);
            let d = uniform(seed, &[TAG_ROBOT, i as u64, attempt, 1], 3.0, 4.0);
            let p = Vec2::new(start.x + d * a.cos(), start.y + d * a.sin());
            if free(&all, p, 1.0) {
                let heading = (start.y - p.y).atan2(start.x - p.x);
                r.motion = Motion::Static { at: p, heading };
                break;
            }
        }
    }
    scenario.people = Some(spec);
    scenario
}

/// The person's positions at the samples of `step`.
pub fn samples_at(spec: &PeopleSpec, step: u32) -> Vec<Vec2> {
    let n = spec.samples.max(1) as usize;
    let k = (step.max(1) as usize - 1) * n;
    (0..n).filter_map(|j| spec.track.get(k + j).or(spec.track.last()).copied()).collect()
}

/// A follow planner's keys in `run.json`'s `planning`.
pub fn follow_json(f: &protocol::people::FollowSpec, v: &mut serde_json::Value) {
    use serde_json::{json, Value};
    let pf = f.filter;
    v["q1"] = f.q1.into();
    v["q2"] = f.q2.into();
    v["q3"] = f.q3.into();
    v["comfort"] = f.comfort.into();
    v["safe_distance"] = f.safe.into();
    v["safe_margin"] = f.safe_margin.into();
    v["obstacle_clearance"] = f.obstacle_clearance.into();
    v["prediction"] = f.prediction.into();
    v["person"] = f.person.into();
    v["person_sigma"] = f.sensor.sigma.into();
    v["person_range"] = f.sensor.max_range.map_or(Value::Null, Value::from);
    v["person_filter"] = json!({ "accel": pf.accel, "turn": pf.turn, "mismatch": pf.mismatch, "meas": pf.meas, "stay": pf.stay,
        "alpha": pf.alpha, "beta": pf.beta, "kappa": pf.kappa });
}

/// The robot's start pose: the static motion's.
pub fn start_pose(m: &Motion) -> Pose {
    m.pose_at(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_avoid_obstacles_reach_goals_and_keep_human_speeds() {
        let (lo, hi) = (Vec2::new(0.0, 0.0), Vec2::new(100.0, 100.0));
        for seed in 0..10u64 {
            let obstacles = generate_obstacles(seed, 7, lo, hi);
            assert_eq!(obstacles.len(), 7, "seed {seed}");
            let a = free_point(seed, TAG_GOAL, 0, &obstacles, lo, hi, 4.0);
            let b = free_point(seed, TAG_GOAL, 1, &obstacles, lo, hi, 3.0);
            let path = round_corners(&obstacles, &rrt(seed, 0, &obstacles, a, b, lo, hi));
            assert_eq!(*path.last().unwrap(), b);
            for w in path.windows(2) {
                assert!(segment_free(&obstacles, w[0], w[1], PERSON_CLEARANCE - 1e-9), "seed {seed}");
            }
            let track = walk(seed, &path, [1.0, 1.5], 0.05, 4000);
            for w in track.windows(2) {
                let v = w[0].dist(w[1]) / 0.05;
                assert!(v <= 1.5 + 1e-9, "seed {seed}: {v} m/s");
            }
            assert!(track.last().unwrap().dist(b) < 1e-9, "seed {seed}: the walk ends at the goal");
        }
    }
}
