//! `swarm export RUN_DIR --mcap FILE`: a record as an MCAP file that
//! Foxglove opens, in its well-known schemas, JSON-encoded, the step as
//! the time (step k at k seconds). Topics:
//!
//! | topic | schema | messages |
//! |---|---|---|
//! | `/robot/<i>/pose` | `foxglove.PoseInFrame` | one per step (robots.csv) |
//! | `/robot/<i>/tf` | `foxglove.FrameTransform` | one per step: `world` to `robot_<i>` |
//! | `/robot/<i>/estimates` | `swarm.Estimates` | one per step the agent reported: MAP, mean, error, entropy per estimator and target |
//! | `/robot/<i>/posterior/<estimator>/t<t>` | `foxglove.Grid` | one per recorded PDF (pdf/), FLOAT64 cells |
//! | `/robot/<i>/domain` | `foxglove.SceneUpdate` | one per step, for a sensor with a limited domain |
//! | `/cf/posterior/t<t>` | `foxglove.Grid` | the centralised filter's PDFs |
//! | `/target/<t>/pose` | `foxglove.PoseInFrame` | one per step (truth.csv) |
//! | `/links` | `foxglove.SceneUpdate` | one per step: the directed links up (topology.csv) |
//! | `/obstacles` | `foxglove.SceneUpdate` | one per step, with obstacles |
//! | `/events` | `foxglove.Log` | one per event of events.jsonl |

pub mod foxglove;

use std::collections::BTreeMap;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

use record::run_info::{Domain, Outline};
use record::{Loaded, CF, CF_AGENT};
use serde_json::{json, Value};

#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error(transparent)]
    Read(#[from] record::ReadError),
    #[error("writing the MCAP file: {0}")]
    Mcap(#[from] mcap::McapError),
    #[error("{path}: {source}")]
    Io { path: String, source: std::io::Error },
}

/// What was written.
#[derive(Debug, Clone, Default)]
pub struct Exported {
    pub messages: u64,
    pub channels: usize,
    pub steps: u32,
}

/// Channels by topic, made on first use.
struct Out<W: Write + Seek> {
    writer: mcap::Writer<W>,
    schemas: BTreeMap<&'static str, u16>,
    channels: BTreeMap<String, (u16, u32)>,
    messages: u64,
}

impl<W: Write + Seek> Out<W> {
    fn send(&mut self, topic: &str, schema: &'static str, step: u32, message: &Value) -> Result<(), ExportError> {
        let channel = match self.channels.get(topic) {
            Some((id, _)) => *id,
            None => {
                let schema_id = self.schemas[schema];
                let id = self.writer.add_channel(schema_id, topic, "json", &BTreeMap::new())?;
                self.channels.insert(topic.to_owned(), (id, 0));
                id
            }
        };
        let Some(entry) = self.channels.get_mut(topic) else { return Ok(()) };
        let sequence = entry.1;
        entry.1 += 1;
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence,
            log_time: foxglove::nanos(step),
            publish_time: foxglove::nanos(step),
        };
        let bytes = serde_json::to_vec(message).unwrap_or_default();
        self.writer.write_to_known_channel(&header, &bytes)?;
        self.messages += 1;
        Ok(())
    }
}

/// Writes the record in `run_dir` to `file` as MCAP.
pub fn export(run_dir: &Path, file: &Path) -> Result<Exported, ExportError> {
    let rec = Loaded::load(run_dir)?;
    let io = |source| ExportError::Io { path: file.display().to_string(), source };
    let out = BufWriter::new(std::fs::File::create(file).map_err(io)?);
    let options = mcap::WriteOptions::new()
        .compression(None)
        .profile("")
        .library(format!("swarm {} (mcap crate)", env!("CARGO_PKG_VERSION")));
    let mut writer = options.create(out)?;
    let mut schemas = BTreeMap::new();
    for (name, schema) in foxglove::schemas() {
        let id = writer.add_schema(name, "jsonschema", &serde_json::to_vec(&schema).unwrap_or_default())?;
        schemas.insert(name, id);
    }
    let mut out = Out { writer, schemas, channels: BTreeMap::new(), messages: 0 };
    let last = rec.robots.iter().map(|r| r.step).max().unwrap_or(0);
    write_metadata(&mut out, &rec)?;
    for k in 0..=last {
        write_step(&mut out, &rec, k)?;
    }
    out.writer.finish()?;
    let channels = out.channels.len();
    let messages = out.messages;
    drop(out);
    Ok(Exported { messages, channels, steps: last })
}

fn write_metadata<W: Write + Seek>(out: &mut Out<W>, rec: &Loaded) -> Result<(), ExportError> {
    let r = &rec.run;
    let mut metadata = BTreeMap::new();
    for (k, v) in [
        ("name", r.name.clone()),
        ("seed", r.seed.to_string()),
        ("steps", r.steps.to_string()),
        ("swarm_id", r.swarm_id.clone()),
        ("version", r.version.clone()),
        ("commit", r.commit.clone()),
        ("time", "step k is at k seconds".to_owned()),
    ] {
        metadata.insert(k.to_owned(), v);
    }
    out.writer.write_metadata(&mcap::records::Metadata { name: "swarm.run".into(), metadata })?;
    Ok(())
}

/// Everything of step `k` (step 0: the start-up events only).
fn write_step<W: Write + Seek>(out: &mut Out<W>, rec: &Loaded, k: u32) -> Result<(), ExportError> {
    for e in rec.events.iter().filter(|e| e["step"].as_u64() == Some(u64::from(k))) {
        let kind = e["event"].as_str().unwrap_or("event");
        let warning = !matches!(kind, "agent_start" | "agent_ready" | "control");
        out.send("/events", "foxglove.Log", k, &foxglove::log(k, warning, format!("{kind} {e}")))?;
    }
    if k == 0 {
        return Ok(());
    }
    let g = rec.run.grid;
    for r in rec.robots.iter().filter(|r| r.step == k) {
        let i = r.agent;
        out.send(&format!("/robot/{i}/pose"), "foxglove.PoseInFrame", k, &foxglove::pose_in_frame(k, r.x, r.y, r.theta))?;
        let tf = foxglove::frame_transform(k, &format!("robot_{i}"), r.x, r.y, r.theta);
        out.send(&format!("/robot/{i}/tf"), "foxglove.FrameTransform", k, &tf)?;
        let sensor = rec.run.agents.iter().find(|a| a.id == i).and_then(|a| a.sensor.domain());
        if let Some(domain) = sensor {
            let outline = domain_outline(domain, (r.x, r.y, r.theta));
            let line = foxglove::line(1, &outline, 0.15, foxglove::rgba(0.2, 0.5, 1.0, 0.8));
            let entity = foxglove::entity(k, &format!("domain_{i}"), json!({ "lines": [line] }));
            out.send(&format!("/robot/{i}/domain"), "foxglove.SceneUpdate", k, &foxglove::scene(vec![entity]))?;
        }
    }
    for t in rec.truth.iter().filter(|t| t.step == k) {
        out.send(&format!("/target/{}/pose", t.target), "foxglove.PoseInFrame", k, &foxglove::pose_in_frame(k, t.x, t.y, 0.0))?;
    }
    let mut by_agent: BTreeMap<i64, Vec<Value>> = BTreeMap::new();
    for e in rec.estimates.iter().filter(|e| e.step == k && e.agent != CF_AGENT) {
        by_agent.entry(e.agent).or_default().push(json!({
            "estimator": e.estimator, "target": e.target, "map": [e.map_x, e.map_y], "mean": [e.mean_x, e.mean_y],
            "error": e.error, "entropy": e.entropy,
        }));
    }
    for (agent, estimates) in by_agent {
        let message = json!({ "timestamp": foxglove::time(k), "step": k, "agent": agent, "estimates": estimates });
        out.send(&format!("/robot/{agent}/estimates"), "swarm.Estimates", k, &message)?;
    }
    for ((estimator, agent, step), files) in &rec.pdfs {
        if *step != k {
            continue;
        }
        for (target, path) in files {
            let pdf = record::npy::read(path, g.ny, g.nx)?;
            let topic = if estimator == CF { format!("/cf/posterior/t{target}") } else { format!("/robot/{agent}/posterior/{estimator}/t{target}") };
            let grid = foxglove::grid(k, (g.x_min, g.y_min), (g.dx(), g.dy()), g.nx, &pdf.data);
            out.send(&topic, "foxglove.Grid", k, &grid)?;
        }
    }
    let ends: BTreeMap<u16, (f64, f64)> = rec.robots.iter().filter(|r| r.step == k).map(|r| (r.agent, (r.x, r.y))).collect();
    let mut points = Vec::new();
    for l in rec.topology.iter().filter(|l| l.step == k) {
        if let (Some(a), Some(b)) = (ends.get(&l.from), ends.get(&l.to)) {
            points.extend([*a, *b]);
        }
    }
    let links = foxglove::entity(k, "links", json!({ "lines": [foxglove::line(2, &points, 0.1, foxglove::rgba(0.3, 0.3, 0.3, 0.9))] }));
    out.send("/links", "foxglove.SceneUpdate", k, &foxglove::scene(vec![links]))?;
    if let Some(plans) = &rec.plans {
        let mut entities = Vec::new();
        for o in &plans.obstacles {
            let Some(&(x, y)) = plans.obstacle_at.get(&(k, o.id)) else { continue };
            let (kind, size) = match o.outline() {
                Some(Outline::Circle(r)) => ("cylinders", json!({ "x": 2.0 * r, "y": 2.0 * r, "z": 0.5 })),
                Some(Outline::Rectangle(w, h)) => ("cubes", json!({ "x": w, "y": h, "z": 0.5 })),
                None => continue,
            };
            let shape = json!({ "pose": foxglove::pose(x, y, 0.0), "size": size, "color": foxglove::rgba(0.8, 0.2, 0.2, 0.6) });
            entities.push(foxglove::entity(k, &format!("obstacle_{}", o.id), json!({ kind: [shape] })));
        }
        if !entities.is_empty() {
            out.send("/obstacles", "foxglove.SceneUpdate", k, &foxglove::scene(entities))?;
        }
    }
    Ok(())
}

/// A sensing domain's outline at pose `(x, y, theta)`: a disc or a sector.
fn domain_outline(domain: Domain, (x, y, theta): (f64, f64, f64)) -> Vec<(f64, f64)> {
    let arc = |r: f64, from: f64, to: f64, n: usize| -> Vec<(f64, f64)> {
        (0..=n).map(|i| from + (to - from) * i as f64 / n as f64).map(|a| (x + r * a.cos(), y + r * a.sin())).collect()
    };
    match domain {
        Domain::Disc(r) => {
            let mut pts = arc(r, 0.0, std::f64::consts::TAU, 48);
            pts.pop();
            pts
        }
        Domain::Sector { range, fov } => {
            let mut pts = vec![(x, y)];
            pts.extend(arc(range, theta - fov / 2.0, theta + fov / 2.0, 24));
            pts
        }
    }
}
