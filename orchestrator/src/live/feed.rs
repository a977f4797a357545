//! What the live page is sent: one JSON frame per finished step, built in
//! the clock thread by an [`Observer`] and handed to the web server's
//! clients (a tokio broadcast channel; the latest frame is kept for
//! clients that connect later).

use std::sync::{Arc, Mutex, PoisonError};

use protocol::GridSpec;
use record::{Record, RecordError};
use serde_json::{json, Value};
use tokio::sync::broadcast;

use crate::run_loop::observe::{Observer, StepView};

/// Cells per axis of a decimated posterior, at most.
pub const MAX_CELLS: usize = 50;

/// The frames, as the clock thread publishes them and the server serves them.
#[derive(Clone)]
pub struct Feed {
    tx: broadcast::Sender<Arc<str>>,
    latest: Arc<Mutex<Option<Arc<str>>>>,
}

impl Default for Feed {
    fn default() -> Self {
        Self::new()
    }
}

impl Feed {
    pub fn new() -> Self {
        let (tx, _) = broadcast::channel(64);
        Feed { tx, latest: Arc::new(Mutex::new(None)) }
    }

    /// Sends `frame` to every client (none listening is fine).
    pub fn publish(&self, frame: String) {
        let frame: Arc<str> = frame.into();
        *self.latest.lock().unwrap_or_else(PoisonError::into_inner) = Some(Arc::clone(&frame));
        let _ = self.tx.send(frame);
    }

    /// The frame of the last step, and the frames to come.
    pub fn subscribe(&self) -> (Option<Arc<str>>, broadcast::Receiver<Arc<str>>) {
        let rx = self.tx.subscribe();
        (self.latest.lock().unwrap_or_else(PoisonError::into_inner).clone(), rx)
    }
}

/// The observer that fills the feed.
pub struct LiveFrames {
    pub feed: Feed,
    pub grid: GridSpec,
    pub steps: u32,
}

/// `mass` (ny x nx, row-major) summed into blocks so that neither axis has
/// more than [`MAX_CELLS`], scaled to 0..=255 of its largest block:
/// (columns, rows, levels).
pub fn decimate(mass: &[f64], nx: usize, ny: usize) -> (usize, usize, Vec<u8>) {
    let fx = nx.div_ceil(MAX_CELLS).max(1);
    let fy = ny.div_ceil(MAX_CELLS).max(1);
    let (cx, cy) = (nx.div_ceil(fx), ny.div_ceil(fy));
    let mut blocks = vec![0.0; cx * cy];
    for iy in 0..ny {
        for ix in 0..nx {
            if let Some(v) = mass.get(iy * nx + ix).filter(|v| v.is_finite()) {
                blocks[(iy / fy) * cx + ix / fx] += v;
            }
        }
    }
    let max = blocks.iter().copied().fold(0.0, f64::max);
    let levels = blocks.iter().map(|v| if max > 0.0 { (v / max * 255.0).round() as u8 } else { 0 }).collect();
    (cx, cy, levels)
}

impl Observer for LiveFrames {
    fn step(&mut self, v: &StepView<'_>, _record: &mut Record) -> Result<(), RecordError> {
        let s = v.state;
        let (nx, ny) = (self.grid.nx as usize, self.grid.ny as usize);
        let mut agents = serde_json::Map::new();
        for (agent, report) in v.reports {
            let mut estimates = Vec::new();
            // The first estimator's PDF, summed over the targets.
            let mut sum: Option<(String, Vec<f64>)> = None;
            for e in &report.estimates {
                let truth = s.targets.get(usize::from(e.target)).copied();
                let error = truth.map(|t| ((e.map.x - t.x).powi(2) + (e.map.y - t.y).powi(2)).sqrt());
                estimates.push(json!({
                    "estimator": e.estimator.name(), "target": e.target, "map": [e.map.x, e.map.y],
                    "error": error, "entropy": e.entropy,
                }));
                if let Some(pdf) = &e.pdf {
                    let name = e.estimator.name();
                    match &mut sum {
                        None => sum = Some((name.to_owned(), pdf.clone())),
                        Some((first, acc)) if first == name => acc.iter_mut().zip(pdf).for_each(|(a, b)| *a += b),
                        Some(_) => {}
                    }
                }
            }
            let posterior = sum.map(|(estimator, mass)| {
                let (cols, rows, levels) = decimate(&mass, nx, ny);
                json!({ "estimator": estimator, "cols": cols, "rows": rows, "levels": crate::export::foxglove::base64(&levels) })
            });
            agents.insert(agent.to_string(), json!({ "estimates": estimates, "posterior": posterior }));
        }
        let cf: Vec<Value> = v
            .baseline
            .iter()
            .map(|e| {
                let t = s.targets.get(usize::from(e.target)).copied();
                let error = t.map(|t| ((e.map.x - t.x).powi(2) + (e.map.y - t.y).powi(2)).sqrt());
                json!({ "target": e.target, "map": [e.map.x, e.map.y], "error": error, "entropy": e.entropy })
            })
            .collect();
        // Each person's true position and each robot's estimates of it
        // (chapter 5), like the targets' and the agents' estimates.
        let people: Vec<Value> = s.people.iter().filter_map(|samples| samples.last()).map(|p| json!([p.x, p.y])).collect();
        let person_estimates: Vec<Value> = v
            .reports
            .iter()
            .flat_map(|(agent, r)| r.people.iter().map(move |pr| (agent, pr)))
            .flat_map(|(agent, pr)| {
                pr.estimates.iter().map(move |e| {
                    let error = s.people.get(usize::from(pr.person)).and_then(|t| t.last()).map(|t| (e.state[0] - t.x).hypot(e.state[2] - t.y));
                    json!({ "agent": agent, "person": pr.person, "estimator": e.estimator.name(), "at": [e.state[0], e.state[2]], "error": error })
                })
            })
            .collect();
        let frame = json!({
            "step": v.k,
            "steps": self.steps,
            "robots": s.robots.iter().map(|p| [p.x, p.y, p.theta]).collect::<Vec<_>>(),
            "targets": s.targets.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(),
            "obstacles": s.obstacles.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(),
            "links": v.links.edges(),
            "live": v.reports.keys().collect::<Vec<_>>(),
            "agents": agents,
            "cf": cf,
            "tasks": v.tasks,
            "people": people,
            "person_estimates": person_estimates,
        });
        self.feed.publish(frame.to_string());
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_mass_in_place_and_bounds_the_size() {
        let (nx, ny) = (100, 60);
        let mut mass = vec![0.0; nx * ny];
        mass[30 * nx + 70] = 1.0;
        let (cols, rows, levels) = decimate(&mass, nx, ny);
        assert_eq!((cols, rows), (50, 30));
        assert_eq!(levels.iter().filter(|l| **l > 0).count(), 1);
        assert_eq!(levels[15 * cols + 35], 255);
        let (c, r, l) = decimate(&[0.0; 4], 2, 2);
        assert_eq!((c, r, l), (2, 2, vec![0; 4]));
    }

    #[test]
    fn a_late_client_gets_the_last_frame() {
        let feed = Feed::new();
        feed.publish("one".into());
        let (latest, mut rx) = feed.subscribe();
        assert_eq!(latest.as_deref(), Some("one"));
        feed.publish("two".into());
        assert_eq!(&*rx.try_recv().unwrap(), "two");
    }
}
