//! `POST /api/person`: a person playing a task run from the page picks
//! its next task (`{"task": 3}`). The body comes from outside the process:
//! it must be exactly that object, and the task one of the layout's not
//! yet done; anything else is a 4xx with the reason, as JSON
//! (`{"accepted": false, "reason": ...}`).

use axum::extract::rejection::JsonRejection;
use axum::extract::State;
use axum::http::StatusCode;
use axum::Json;
use serde::Deserialize;
use serde_json::{json, Value};

use super::App;
use crate::run::RunError;
use crate::scenario::Scenario;
use crate::world::tasks::Player;
use crate::world::web_person::{ChoiceError, WebPerson};

/// The body of a click.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Choice {
    pub task: u64,
}

/// The web person of a run whose `[tasks] player` is `"web"`; such a run
/// needs the page (`--live`).
pub fn web_person(scenario: &Scenario, live: bool) -> Result<Option<WebPerson>, RunError> {
    let Some(t) = scenario.tasks.as_ref().filter(|t| t.player == Player::Web) else { return Ok(None) };
    if !live {
        return Err(RunError::Refused("[tasks] player = \"web\" is played from the live page: add --live".into()));
    }
    Ok(Some(WebPerson::new(t.tasks.len())))
}

fn refuse(status: StatusCode, reason: String) -> (StatusCode, Json<Value>) {
    (status, Json(json!({ "accepted": false, "reason": reason })))
}

pub(super) async fn choose(State(app): State<App>, body: Result<Json<Choice>, JsonRejection>) -> (StatusCode, Json<Value>) {
    let Some(person) = app.person.as_ref() else {
        return refuse(StatusCode::NOT_FOUND, "this run's person is not played from the page ([tasks] player = \"web\")".into());
    };
    let choice = match body {
        Ok(Json(c)) => c,
        Err(e) => return refuse(e.status(), e.body_text()),
    };
    match person.choose(choice.task) {
        Ok(j) => (StatusCode::OK, Json(json!({ "accepted": true, "task": j, "text": format!("the person heads for task {j}") }))),
        Err(e @ ChoiceError::UnknownTask { .. }) => refuse(StatusCode::UNPROCESSABLE_ENTITY, e.to_string()),
        Err(e @ (ChoiceError::Done { .. } | ChoiceError::AllDone)) => refuse(StatusCode::CONFLICT, e.to_string()),
    }
}
