//! People (chapter 5) in the live page: a `[people]` run shows each
//! person's true position and the following robot's estimates of it, as
//! targets and their estimates are shown (headless Chromium, as `live`).

use std::time::Duration;

use crate::common::*;
use crate::live::{start_live, Browser};

#[test]
fn the_live_page_shows_the_person_and_the_followers_estimate() {
    let base = out_dir("live_people");
    let out = base.join("run");
    let cfg = config("follow-person.toml");
    let (mut run, url) = start_live(&cfg, &out, &base.join("registry"), &["--rate", "10"]);
    let browser = Browser::start(&base.join("chromium-profile"));
    browser.call("POST", "/url", Some(serde_json::json!({ "url": url })));
    wait_for("the person drawn", Duration::from_secs(90), || browser.count("path.person-truth") == 1);
    wait_for("the follower's estimate drawn", Duration::from_secs(60), || browser.count("circle.person-estimate") >= 1);
    wait_for("its error in the table", Duration::from_secs(30), || browser.text("#agents").contains("(person 0)"));
    // The estimate is near the person (metres apart, in a 100 m field),
    // read from one frame: the diamond's first point is 7 px above its
    // centre; 6.2 px per metre.
    let script = "const d = document.querySelector('path.person-truth').getAttribute('d').slice(1).split('L')[0].split(',').map(Number); \
                  const e = document.querySelector('circle.person-estimate'); \
                  return [d[0], d[1] + 7, Number(e.getAttribute('cx')), Number(e.getAttribute('cy'))];";
    let v = browser.call("POST", "/execute/sync", Some(serde_json::json!({ "script": script, "args": [] })));
    let p: Vec<f64> = v.as_array().map(|a| a.iter().filter_map(serde_json::Value::as_f64).collect()).unwrap_or_default();
    assert_eq!(p.len(), 4, "{v}");
    assert!((p[2] - p[0]).hypot(p[3] - p[1]) < 60.0, "estimate ({}, {}) far from the person ({}, {})", p[2], p[3], p[0], p[1]);
    drop(browser);
    // SAFETY: kill(2) on the child's own pid.
    unsafe { libc::kill(run.id() as i32, libc::SIGTERM) };
    assert_eq!(run.wait().unwrap().code(), Some(3));
}
