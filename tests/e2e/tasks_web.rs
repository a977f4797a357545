//! A person plays a task run from the live page (issue 16, item 4):
//! headless Chromium clicks tasks in the page, the record shows the
//! person heading for and doing them (`tasks_choices.csv`,
//! `tasks_done.csv`), and a replay of the recorded choices gives the same
//! paths and tasks done. The page's endpoint refuses bad clicks with a
//! 4xx and the reason (no browser needed for that).
//!
//! Needs `/usr/bin/chromium` and `/usr/bin/chromedriver` (as `live`).

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::Child;
use std::time::Duration;

use record::tasks::{ChoiceRow, DoneRow, PathRow};
use serde_json::Value;

use crate::common::*;
use crate::live::{start_live, Browser};

const CONFIG: &str = "tasks-web.toml";

/// Starts a live run and returns it with the page's address.
fn live_run(config_name: &str, out: &Path, registry: &Path) -> (Child, String) {
    start_live(&config(config_name), out, registry, &["--rate", "20"])
}

fn port_of(url: &str) -> u16 {
    url.trim_end_matches('/').rsplit(':').next().and_then(|p| p.parse().ok()).unwrap_or_else(|| panic!("{url}"))
}

/// Stops a live run (SIGTERM: the record is closed as on Ctrl-C).
fn stop(mut run: Child) {
    // SAFETY: kill(2) on the child's own pid.
    unsafe { libc::kill(run.id() as i32, libc::SIGTERM) };
    let status = run.wait().unwrap();
    assert_eq!(status.code(), Some(3), "swarm run: {status}");
}

/// `POST /api/person` with `body` as is: the status and the JSON reply.
fn post(port: u16, content_type: Option<&str>, body: &str) -> (u16, Value) {
    let mut s = TcpStream::connect(("127.0.0.1", port)).expect("the live view listens");
    s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    let ct = content_type.map(|c| format!("Content-Type: {c}\r\n")).unwrap_or_default();
    write!(s, "POST /api/person HTTP/1.1\r\nHost: 127.0.0.1\r\n{ct}Content-Length: {}\r\nConnection: close\r\n\r\n{body}", body.len()).unwrap();
    let mut reply = Vec::new();
    let mut buf = [0u8; 4096];
    let (head, length) = loop {
        let n = s.read(&mut buf).unwrap();
        assert!(n > 0, "closed before the reply's head");
        reply.extend_from_slice(&buf[..n]);
        if let Some(i) = reply.windows(4).position(|w| w == b"\r\n\r\n") {
            let head = String::from_utf8_lossy(&reply[..i]).to_ascii_lowercase();
            let length = head.lines().find_map(|l| l.strip_prefix("content-length:")).and_then(|v| v.trim().parse::<usize>().ok());
            break (i + 4, length.expect("a content-length"));
        }
    };
    while reply.len() < head + length {
        let n = s.read(&mut buf).unwrap();
        assert!(n > 0, "closed before the body");
        reply.extend_from_slice(&buf[..n]);
    }
    let status = String::from_utf8_lossy(&reply[..head]).split(' ').nth(1).and_then(|c| c.parse().ok()).unwrap_or(0);
    let text = String::from_utf8_lossy(&reply[head..head + length]).into_owned();
    (status, serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}")))
}

/// A refusal: its status, `accepted: false` and a reason containing `why`.
fn refused(port: u16, content_type: Option<&str>, body: &str, status: u16, why: &str) {
    let (got, reply) = post(port, content_type, body);
    assert_eq!(got, status, "{body}: {reply}");
    assert_eq!(reply["accepted"], false, "{body}: {reply}");
    let reason = reply["reason"].as_str().unwrap_or("");
    assert!(reason.contains(why), "{body}: {reason:?} lacks {why:?}");
}

#[test]
fn the_person_endpoint_refuses_bad_clicks_with_a_reason() {
    let base = out_dir("tasks_web_http");
    // A web person is played from the page: without --live, no run.
    let cfg = config(CONFIG);
    let no_page = swarm(&["run", cfg.to_str().unwrap(), "--out", base.join("no-page").to_str().unwrap()]).output().unwrap();
    assert!(!no_page.status.success());
    assert!(String::from_utf8_lossy(&no_page.stderr).contains("add --live"), "{}", String::from_utf8_lossy(&no_page.stderr));

    let out = base.join("run");
    let (run, url) = live_run(CONFIG, &out, &base.join("registry"));
    let port = port_of(&url);
    let json_ct = Some("application/json");
    refused(port, json_ct, "{\"task\": ", 400, "");
    refused(port, json_ct, "not json", 400, "");
    refused(port, None, "{\"task\": 0}", 415, "");
    refused(port, json_ct, "{}", 422, "missing field `task`");
    refused(port, json_ct, "{\"task\": \"one\"}", 422, "invalid type");
    refused(port, json_ct, "{\"task\": -1}", 422, "");
    refused(port, json_ct, "{\"task\": 1.5}", 422, "");
    refused(port, json_ct, "{\"task\": 0, \"by\": \"me\"}", 422, "unknown field `by`");
    refused(port, json_ct, "{\"task\": 5}", 422, "task 5 is not in the layout (tasks 0 to 4)");
    refused(port, json_ct, "{\"task\": 18446744073709551615}", 422, "is not in the layout");
    // A good click; once task 0 is done, a click on it is refused.
    let (status, reply) = post(port, json_ct, "{\"task\": 0}");
    assert_eq!((status, reply["accepted"].clone(), reply["task"].clone()), (200, Value::Bool(true), Value::from(0)), "{reply}");
    wait_for("task 0 done", Duration::from_secs(120), || {
        out.join("tasks_done.csv").exists() && csv::<DoneRow>(&out, "tasks_done.csv").iter().any(|d| d.task == 0)
    });
    // The page learns of it at the end of the step.
    wait_for("the refusal of a task done", Duration::from_secs(30), || post(port, json_ct, "{\"task\": 0}").0 == 409);
    refused(port, json_ct, "{\"task\": 0}", 409, "task 0 is already done");
    stop(run);
    // Only the accepted click is the person's choice.
    let choices: Vec<ChoiceRow> = csv(&out, "tasks_choices.csv");
    assert_eq!(choices.iter().map(|c| (c.task, c.by.as_str())).collect::<Vec<_>>(), vec![(0, "web")]);

    // A run whose person is simulated has no web person to click for.
    let sim = base.join("simulated");
    let (run, url) = live_run("tasks-bayesian.toml", &sim, &base.join("registry"));
    refused(port_of(&url), json_ct, "{\"task\": 0}", 404, "not played from the page");
    stop(run);
}

#[test]
fn a_person_clicking_tasks_in_chromium_plays_the_run_and_it_replays() {
    let base = out_dir("tasks_web");
    let out = base.join("run");
    let (run, url) = live_run(CONFIG, &out, &base.join("registry"));
    let browser = Browser::start(&base.join("chromium-profile"));
    browser.call("POST", "/url", Some(serde_json::json!({ "url": url })));
    wait_for("the tasks drawn", Duration::from_secs(90), || browser.count("g.task") == 5);
    assert!(browser.text("#play").contains("click a task"), "{}", browser.text("#play"));
    let class = |j: usize| browser.attr(&format!("#task-{j}"), "class");
    // The person takes the tasks in id order, one click each time it has
    // no goal (the robot may do a one-agent task first; then the next).
    let mut clicked: Vec<usize> = Vec::new();
    let start = std::time::Instant::now();
    loop {
        let classes: Vec<String> = (0..5).map(class).collect();
        if classes.iter().all(|c| c.contains("done")) {
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(240), "the tasks were not all done: {classes:?}");
        if !classes.iter().any(|c| c.contains("goal")) {
            let j = (0..5).find(|&j| !classes[j].contains("done")).unwrap_or(0);
            browser.click(&format!("#task-{j}"));
            wait_for("the click's reply", Duration::from_secs(30), || browser.text("#reply").contains(&format!("task {j}")));
            let reply = browser.text("#reply");
            if reply == format!("the person heads for task {j}") {
                clicked.push(j);
                wait_for("the person's goal drawn", Duration::from_secs(30), || {
                    let c = class(j);
                    c.contains("goal") || c.contains("done")
                });
            } else {
                // Done in between: the page refuses it, the next round picks another.
                assert!(reply.contains("already done"), "{reply}");
            }
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    let shot = browser.call("GET", "/screenshot", None);
    let png = orchestrator::export::foxglove::unbase64(shot.as_str().unwrap()).unwrap();
    std::fs::write(base.with_file_name("tasks_web.png"), png).unwrap();
    drop(browser);
    stop(run);

    // The record: every click a choice of the person, by the web, in order.
    let choices: Vec<ChoiceRow> = csv(&out, "tasks_choices.csv");
    assert_eq!(choices.iter().map(|c| usize::from(c.task)).collect::<Vec<_>>(), clicked);
    assert!(choices.iter().all(|c| c.by == "web"));
    let t = json(&out.join("tasks.json"));
    assert_eq!((t["player"].as_str(), t["outcome"]["all_done"].as_bool()), (Some("web"), Some(true)), "{t}");
    // The person did the tasks it was sent to, each after the click, and
    // the joint tasks (which need it) were done by both. (A one-agent task
    // it walks over on the way is done by it too, clicked or not.)
    let done: Vec<DoneRow> = csv(&out, "tasks_done.csv");
    assert_eq!(done.len(), 5);
    let mut theirs = 0;
    for d in &done {
        if let Some(c) = choices.iter().find(|c| c.task == d.task).filter(|_| d.by != "robot") {
            assert!(c.step <= d.step, "{d:?} before its click {c:?}");
            theirs += 1;
        }
        if d.kind == "joint" {
            assert_eq!(d.by, "both", "{d:?}");
        }
    }
    assert!(theirs >= 2, "{done:?}");
    // The person's goal in the path follows the clicks.
    let paths: Vec<PathRow> = csv(&out, "tasks_paths.csv");
    for c in &choices {
        assert_eq!(paths[c.step as usize - 1].person_goal, Some(c.task), "{c:?}");
    }

    // A replay of the choices walks the same paths and does the same tasks.
    let steps = json(&out.join("summary.json"))["steps_completed"].as_u64().unwrap().to_string();
    let list = choices.iter().map(|c| format!("[{}, {}]", c.step, c.task)).collect::<Vec<_>>().join(", ");
    let text = std::fs::read_to_string(config(CONFIG)).unwrap().replace(
        "player = \"web\"          # simulated (default) | web (needs --live) | replay",
        &format!("player = \"replay\"\nchoices = [{list}]"),
    );
    assert!(text.contains("player = \"replay\""));
    let cfg = base.join("replay.toml");
    std::fs::write(&cfg, text).unwrap();
    let replay = base.join("replay");
    let output = swarm(&["run", cfg.to_str().unwrap(), "--out", replay.to_str().unwrap(), "--steps", &steps]).output().unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    assert_eq!(csv::<PathRow>(&replay, "tasks_paths.csv"), paths);
    assert_eq!(csv::<DoneRow>(&replay, "tasks_done.csv"), done);
    let again: Vec<ChoiceRow> = csv(&replay, "tasks_choices.csv");
    assert_eq!(again.iter().map(|c| (c.step, c.task)).collect::<Vec<_>>(), choices.iter().map(|c| (c.step, c.task)).collect::<Vec<_>>());
    assert!(again.iter().all(|c| c.by == "replay"));
}
