//! `swarm run --live [ADDR]`: one web page (inline JS, no build step)
//! that shows the run as it goes, step by step over server-sent events:
//! the field, robots, targets, obstacles, the links up and down, each
//! agent's posterior (decimated) and its error and entropy. Clicking a
//! link toggles it; buttons pause, resume, heal, kill and restart. Every
//! click is a `protocol::control::Action` handed to the clock exactly as
//! `swarm ctl` hands it over the control socket (the same `ClockInput`,
//! the same handler, refusals included), so it is recorded the same way:
//! a `control` or `control_refused` event with `source = "ctl"`.
//!
//! Routes: `GET /` the page; `GET /api/scene` what does not change (the
//! grid, the agents, the obstacles' shapes, the links the topology can
//! have); `GET /api/events` the frames ([`feed`]); `POST /api/ctl` an
//! action as JSON (serde's form of `Action`, e.g. `{"LinkDown": {"a": 0,
//! "b": 1, "oneway": false}}` or `"Heal"`), answered as `swarm ctl` prints;
//! `POST /api/person` the task a person playing a task run clicked
//! ([`person`]).

pub mod feed;
pub mod person;

use std::convert::Infallible;
use std::net::SocketAddr;
use std::sync::mpsc::Sender;
use std::sync::Arc;

use axum::extract::State;
use axum::http::header;
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{Html, IntoResponse};
use axum::routing::{get, post};
use axum::{Json, Router};
use protocol::control::{Action, ControlReply, ControlRequest};
use serde_json::{json, Value};

use crate::supervise::ClockInput;
use crate::world::web_person::WebPerson;
pub use feed::{Feed, LiveFrames};
pub use person::web_person;

/// The page: HTML, CSS and JS in one file.
const PAGE: &str = include_str!("page.html");

#[derive(Clone)]
struct App {
    clock: Sender<ClockInput>,
    feed: Feed,
    scene: Arc<Value>,
    person: Option<WebPerson>,
}

/// Serves until dropped.
pub struct LiveServer {
    pub addr: SocketAddr,
    task: tokio::task::JoinHandle<()>,
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        self.task.abort();
    }
}

impl LiveServer {
    /// Binds `addr` (port 0: any free port) and serves the page there.
    pub async fn start(
        addr: &str,
        clock: Sender<ClockInput>,
        feed: Feed,
        scene: Value,
        person: Option<WebPerson>,
    ) -> std::io::Result<Self> {
        let listener = tokio::net::TcpListener::bind(addr).await?;
        let addr = listener.local_addr()?;
        let app = App { clock, feed, scene: Arc::new(scene), person };
        let router = Router::new()
            .route("/", get(page))
            .route("/api/scene", get(scene_json))
            .route("/api/events", get(events))
            .route("/api/ctl", post(ctl))
            .route("/api/person", post(person::choose))
            .with_state(app);
        let task = tokio::spawn(async move {
            if let Err(e) = axum::serve(listener, router).await {
                tracing::warn!("live view: {e}");
            }
        });
        Ok(Self { addr, task })
    }
}

/// The address `--live` binds: ADDR as given, a bare port on 127.0.0.1,
/// or 127.0.0.1 with a free port.
pub fn bind_address(given: &str) -> String {
    let given = given.trim();
    if given.is_empty() {
        "127.0.0.1:0".to_owned()
    } else if given.parse::<u16>().is_ok() {
        format!("127.0.0.1:{given}")
    } else if given.contains(':') {
        given.to_owned()
    } else {
        format!("{given}:0")
    }
}

async fn page() -> impl IntoResponse {
    ([(header::CONTENT_TYPE, "text/html; charset=utf-8"), (header::CACHE_CONTROL, "no-store")], Html(PAGE))
}

async fn scene_json(State(app): State<App>) -> Json<Value> {
    Json((*app.scene).clone())
}

async fn events(State(app): State<App>) -> Sse<impl futures_util::Stream<Item = Result<Event, Infallible>>> {
    let (latest, rx) = app.feed.subscribe();
    let stream = futures_util::stream::unfold((latest, rx), |(mut first, mut rx)| async move {
        if let Some(frame) = first.take() {
            return Some((Ok(Event::default().event("step").data(&*frame)), (None, rx)));
        }
        loop {
            match rx.recv().await {
                Ok(frame) => return Some((Ok(Event::default().event("step").data(&*frame)), (None, rx))),
                // A slow client skips frames rather than holding the run.
                Err(tokio::sync::broadcast::error::RecvError::Lagged(_)) => continue,
                Err(tokio::sync::broadcast::error::RecvError::Closed) => return None,
            }
        }
    });
    Sse::new(stream).keep_alive(KeepAlive::default())
}

/// One action, answered as `swarm ctl` answers it.
async fn ctl(State(app): State<App>, Json(action): Json<Action>) -> Json<Value> {
    let name = action.name();
    let reply = crate::control::server::ask(&app.clock, ControlRequest { action }).await;
    Json(reply_json(name, &reply))
}

/// The reply as JSON, with the text `swarm ctl` prints for it.
pub fn reply_json(name: &str, reply: &ControlReply) -> Value {
    match reply {
        ControlReply::Accepted { effective_step } => json!({
            "accepted": true, "effective_step": effective_step,
            "text": format!("{name}: accepted, takes effect at step {effective_step}"),
        }),
        ControlReply::Refused { reason } => json!({
            "accepted": false, "reason": reason, "text": format!("{name} refused: {reason}"),
        }),
        ControlReply::Status(s) => json!({
            "accepted": true, "status": { "step": s.step, "steps": s.steps, "paused": s.paused, "live": s.live, "links_up": s.links_up },
            "text": format!("step {}/{}", s.step, s.steps),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn addresses() {
        assert_eq!(bind_address(""), "127.0.0.1:0");
        assert_eq!(bind_address("8080"), "127.0.0.1:8080");
        assert_eq!(bind_address("0.0.0.0:9000"), "0.0.0.0:9000");
        assert_eq!(bind_address("localhost"), "localhost:0");
    }

    #[test]
    fn replies_read_as_ctl_prints_them() {
        let r = reply_json("link-down", &ControlReply::Accepted { effective_step: 7 });
        assert_eq!(r["text"], "link-down: accepted, takes effect at step 7");
        let r = reply_json("kill", &ControlReply::Refused { reason: "agent 9 is not running".into() });
        assert_eq!(r["accepted"], false);
        assert_eq!(r["text"], "kill refused: agent 9 is not running");
    }

    #[test]
    fn actions_come_as_serde_json() {
        let a: Action = serde_json::from_str(r#"{"LinkDown": {"a": 0, "b": 1, "oneway": false}}"#).unwrap();
        assert_eq!(a, Action::LinkDown { a: 0, b: 1, oneway: false });
        let h: Action = serde_json::from_str(r#""Heal""#).unwrap();
        assert_eq!(h, Action::Heal);
    }
}
