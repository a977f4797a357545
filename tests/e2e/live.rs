//! `swarm run --live` in a real browser (issue 17): headless Chromium,
//! driven through chromedriver's WebDriver protocol (plain HTTP and JSON,
//! spoken here over a `TcpStream`), loads the page, sees the step advance
//! and the robots drawn, clicks a link and sees it go down at the step
//! the page shows, in `events.jsonl` and `topology.csv`; then clicks it up
//! again, and has a refusal recorded as `swarm ctl`'s are. It leaves a
//! screenshot of the page in `target/tmp/e2e/live.png`.
//!
//! Needs `/usr/bin/chromium` and `/usr/bin/chromedriver` (Debian's
//! `chromium` and `chromium-driver`; `.ci/run` installs them).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use serde_json::{json, Value};

use crate::common::*;

/// One HTTP/1.1 request with a JSON body; the JSON of the reply.
pub(crate) fn http(port: u16, method: &str, path: &str, body: Option<&Value>) -> Value {
    let mut stream = TcpStream::connect(("127.0.0.1", port)).expect("chromedriver listens");
    stream.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    let body = body.map(|b| b.to_string()).unwrap_or_default();
    write!(
        stream,
        "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    // Read the head, then exactly the body it announces (the server may
    // keep the connection open whatever the request says).
    let mut reply = Vec::new();
    let mut buf = [0u8; 8192];
    let head_end = loop {
        if let Some(i) = reply.windows(4).position(|w| w == b"\r\n\r\n") {
            break i + 4;
        }
        let n = stream.read(&mut buf).unwrap();
        assert!(n > 0, "{method} {path}: connection closed before the reply's head");
        reply.extend_from_slice(&buf[..n]);
    };
    let head = String::from_utf8_lossy(&reply[..head_end]).to_ascii_lowercase();
    let length = head.lines().find_map(|l| l.strip_prefix("content-length:")).and_then(|v| v.trim().parse::<usize>().ok());
    let chunked = head.contains("transfer-encoding: chunked");
    loop {
        let body = &reply[head_end..];
        let done = match length {
            Some(n) => body.len() >= n,
            None if chunked => body.windows(5).any(|w| w == b"0\r\n\r\n"),
            None => false,
        };
        if done {
            break;
        }
        let n = stream.read(&mut buf).unwrap();
        if n == 0 {
            break;
        }
        reply.extend_from_slice(&buf[..n]);
    }
    let rest = String::from_utf8_lossy(&reply[head_end..]).into_owned();
    let body = if chunked { unchunk(&rest) } else { rest };
    serde_json::from_str(&body).unwrap_or_else(|e| panic!("{method} {path}: {e}: {head}{body}"))
}

fn unchunk(mut rest: &str) -> String {
    let mut out = String::new();
    while let Some((size, tail)) = rest.split_once("\r\n") {
        let n = usize::from_str_radix(size.trim(), 16).unwrap_or(0);
        if n == 0 {
            break;
        }
        out.push_str(&tail[..n]);
        rest = &tail[n + 2..];
    }
    out
}

pub(crate) struct Browser {
    port: u16,
    session: String,
    driver: Child,
}

impl Browser {
    pub(crate) fn start(profile: &Path) -> Self {
        let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
        let driver = Command::new("/usr/bin/chromedriver")
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("chromedriver (Debian's chromium-driver) is installed");
        wait_for("chromedriver", Duration::from_secs(30), || {
            TcpStream::connect(("127.0.0.1", port)).is_ok() && http(port, "GET", "/status", None)["value"]["ready"] == true
        });
        let args = [
            "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync", "--window-size=1280,800",
        ];
        let mut args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
        args.push(format!("--user-data-dir={}", profile.display()));
        let caps = json!({ "capabilities": { "alwaysMatch": { "browserName": "chrome",
            "goog:chromeOptions": { "binary": "/usr/bin/chromium", "args": args } } } });
        let reply = http(port, "POST", "/session", Some(&caps));
        let session = reply["value"]["sessionId"].as_str().unwrap_or_else(|| panic!("no session: {reply}")).to_owned();
        Browser { port, session, driver }
    }

    pub(crate) fn call(&self, method: &str, path: &str, body: Option<Value>) -> Value {
        let reply = http(self.port, method, &format!("/session/{}{path}", self.session), body.as_ref());
        reply["value"].clone()
    }

    /// The first element matching `css`, if there is one.
    pub(crate) fn find(&self, css: &str) -> Option<String> {
        let v = self.call("POST", "/element", Some(json!({ "using": "css selector", "value": css })));
        v.as_object()?.values().next()?.as_str().map(str::to_owned)
    }

    pub(crate) fn count(&self, css: &str) -> usize {
        let v = self.call("POST", "/elements", Some(json!({ "using": "css selector", "value": css })));
        v.as_array().map_or(0, Vec::len)
    }

    pub(crate) fn text(&self, css: &str) -> String {
        self.find(css).map(|e| self.call("GET", &format!("/element/{e}/text"), None).as_str().unwrap_or("").to_owned()).unwrap_or_default()
    }

    pub(crate) fn attr(&self, css: &str, name: &str) -> String {
        self.find(css)
            .map(|e| self.call("GET", &format!("/element/{e}/attribute/{name}"), None).as_str().unwrap_or("").to_owned())
            .unwrap_or_default()
    }

    /// Clicks `css`. A moving robot's link can cross another's for a
    /// while; the driver then refuses the click (nothing is clicked) and
    /// it is tried again once they have moved apart.
    pub(crate) fn click(&self, css: &str) {
        let start = std::time::Instant::now();
        loop {
            let e = self.find(css).unwrap_or_else(|| panic!("no {css} on the page"));
            let v = self.call("POST", &format!("/element/{e}/click"), Some(json!({})));
            if v.is_null() {
                return;
            }
            let intercepted = v["error"] == "element click intercepted";
            assert!(intercepted && start.elapsed() < Duration::from_secs(30), "click on {css}: {v}");
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    /// The page's element `id` is the same node from frame to frame (the
    /// page updates it in place), so what was found stays clickable.
    fn same_node(&self, css: &str) -> bool {
        let (a, b) = (self.find(css), self.find(css));
        std::thread::sleep(Duration::from_millis(500));
        a.is_some() && a == b && self.find(css) == a
    }

    pub(crate) fn step(&self) -> u32 {
        self.text("#step").trim().parse().unwrap_or(0)
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = http(self.port, "DELETE", &format!("/session/{}", self.session), None);
        let _ = self.driver.kill();
        let _ = self.driver.wait();
    }
}

/// The step a reply shown on the page says its action takes effect at.
fn effective_step(reply: &str) -> u32 {
    reply.rsplit(' ').next().and_then(|n| n.parse().ok()).unwrap_or_else(|| panic!("no step in {reply:?}"))
}

/// Starts `swarm run CONFIG --out OUT ARGS --live` (its registry in
/// `registry`) and returns it with the page's address, read from what
/// it prints.
pub fn start_live(config: &Path, out: &Path, registry: &Path, args: &[&str]) -> (Child, String) {
    let mut command = vec!["run", config.to_str().unwrap(), "--out", out.to_str().unwrap()];
    command.extend_from_slice(args);
    command.push("--live");
    let mut run = swarm(&command)
        .env("SWARM_RUNS_DIR", registry)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = run.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if let Some(url) = line.strip_prefix("swarm: live view at ") {
                let _ = tx.send(url.trim().to_owned());
            }
        }
    });
    let url = rx.recv_timeout(Duration::from_secs(60)).expect("swarm prints the live view's address");
    (run, url)
}

#[test]
fn live_page_in_chromium_shows_the_run_and_toggles_a_link() {
    let base = out_dir("live");
    let out = base.join("run");
    let cfg = crate::tools::tools_config();
    let (mut run, url) = start_live(&cfg, &out, &base.join("registry"), &["--steps", "400", "--rate", "5"]);
    assert!(url.starts_with("http://127.0.0.1:"), "{url}");

    let browser = Browser::start(&base.join("chromium-profile"));
    browser.call("POST", "/url", Some(json!({ "url": url })));
    wait_for("the page to show a step", Duration::from_secs(90), || browser.step() > 0);
    let first = browser.step();
    wait_for("the step to advance on the page", Duration::from_secs(30), || browser.step() > first);
    assert_eq!(browser.count("g.robot"), 3, "every robot drawn");
    assert_eq!(browser.count("path.target"), 1);
    assert_eq!(browser.attr("#link-0-1", "class"), "link up");
    assert!(browser.attr("#posterior", "href").starts_with("data:image/png"), "a posterior is drawn");
    assert!(browser.same_node("#hit-0-1") && browser.same_node("g.robot"), "links and robots kept across frames");

    // Down: the reply the page shows names the step it takes effect at.
    browser.click("#hit-0-1");
    wait_for("the reply", Duration::from_secs(60), || browser.text("#reply").contains("link-down"));
    let reply = browser.text("#reply");
    assert!(reply.starts_with("link-down: accepted, takes effect at step "), "{reply}");
    let down = effective_step(&reply);
    wait_for("the link drawn down", Duration::from_secs(60), || browser.attr("#link-0-1", "class") == "link down");
    // A refusal, as swarm ctl gets it: agent 0 is running.
    browser.click("#restart");
    wait_for("the refusal", Duration::from_secs(60), || browser.text("#reply").contains("restart refused"));
    assert_eq!(browser.attr("#reply", "class"), "refused");
    // Up again.
    wait_for("a step past the link-down", Duration::from_secs(60), || browser.step() > down + 1);
    browser.click("#hit-0-1");
    wait_for("the reply", Duration::from_secs(60), || browser.text("#reply").contains("link-up"));
    let up = effective_step(&browser.text("#reply"));
    wait_for("the link drawn up", Duration::from_secs(60), || browser.attr("#link-0-1", "class") == "link up");
    let shot = browser.call("GET", "/screenshot", None);
    let png = orchestrator::export::foxglove::unbase64(shot.as_str().unwrap()).unwrap();
    assert!(png.starts_with(b"\x89PNG"));
    std::fs::write(base.with_file_name("live.png"), png).unwrap();
    drop(browser);

    // Long enough for a loaded machine; stopped once seen (SIGTERM: the
    // record is closed as on Ctrl-C, and swarm says it stopped early).
    // SAFETY: kill(2) on the child's own pid.
    unsafe { libc::kill(run.id() as i32, libc::SIGTERM) };
    let status = run.wait().unwrap();
    assert_eq!(status.code(), Some(3), "swarm run: {status}");
    assert_eq!(json(&out.join("summary.json"))["stopped_early"], true);
    let events = events(&out);
    let control = |action: &str| events.iter().find(|e| e["event"] == "control" && e["action"] == action).cloned();
    let d = control("link-down").expect("a link-down event");
    assert_eq!((d["source"].as_str(), d["effective_step"].as_u64(), d["step"].as_u64()), (Some("ctl"), Some(down.into()), Some(down.into())));
    assert_eq!(d["detail"], json!({ "LinkDown": { "a": 0, "b": 1, "oneway": false } }));
    let u = control("link-up").expect("a link-up event");
    assert_eq!(u["effective_step"].as_u64(), Some(up.into()));
    let refused = events.iter().find(|e| e["event"] == "control_refused").expect("the refusal is recorded");
    assert_eq!(refused["action"], "restart");
    assert!(refused["reason"].as_str().unwrap().contains("still running"), "{refused}");

    let topology = topology(&out);
    let pair = [(0, 1), (1, 0)];
    let has = |k: u32| links_at(&topology, k);
    assert!(pair.iter().all(|l| has(down - 1).contains(l)), "up before step {down}");
    for k in down..up {
        assert!(pair.iter().all(|l| !has(k).contains(l)), "down at step {k}");
    }
    assert!(pair.iter().all(|l| has(up).contains(l)), "up again at step {up}");
    // The record holds only the PDFs it was asked for, live view or not.
    let steps: std::collections::BTreeSet<u32> = RecordDir::new(&out).pdfs().unwrap().keys().map(|k| k.2).collect();
    let last = json(&out.join("summary.json"))["steps_completed"].as_u64().unwrap() as u32;
    assert!(steps.iter().all(|s| [1, 10, 30, last].contains(s)), "{steps:?}");
}
