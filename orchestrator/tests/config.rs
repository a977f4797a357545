//! Every shipped config validates; every config in
//! `tests/fixtures/bad_configs/` is refused with a message naming its file
//! and the offending key. A bad config states what it expects in its first
//! lines:
//!
//! ```toml
//! # expect: robots[2].sensor.sigma
//! # reason: must be a finite number > 0      (optional: part of the reason)
//! ```

use std::path::{Path, PathBuf};

use orchestrator::config::{self, ConfigError};
use orchestrator::links::Network;
use orchestrator::world::{Motion, World};
use protocol::sensor::SensorModel;
use protocol::Vec2;

fn toml_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| entry.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

fn shipped_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs")
}

#[test]
fn every_shipped_config_validates() {
    let files = toml_files(&shipped_dir());
    assert!(files.len() >= 3, "expected the section 3.3.5 configs in configs/");
    for f in files {
        let s = config::load(&f).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            Some(s.name.as_str()),
            f.file_stem().and_then(|s| s.to_str()),
            "{}",
            f.display()
        );
        // The record of the resolved scenario is plain JSON.
        serde_json::to_string(&s.record_json()).unwrap();
    }
}

/// The three configs reproduce the set-up of section 3.3.5: six robots on a
/// ring, a 100 m x 100 m field on a 100 x 100 grid, 50 steps.
#[test]
fn section_3_3_5_scenarios() {
    let load =
        |name: &str| config::load(&shipped_dir().join(name)).unwrap_or_else(|e| panic!("{e}"));
    let kinds = |s: &orchestrator::scenario::Scenario| -> Vec<&'static str> {
        s.robots.iter().map(|r| r.sensor.model.kind()).collect()
    };
    for name in
        ["ring6-static-bearing.toml", "ring6-static-hetero.toml", "ring6-moving-hetero.toml"]
    {
        let s = load(name);
        assert_eq!(s.robots.len(), 6, "{name}");
        assert_eq!(s.targets.len(), 1, "{name}");
        assert_eq!(s.network, Network::Ring, "{name}");
        assert_eq!(
            (s.grid.x_min, s.grid.x_max, s.grid.y_min, s.grid.y_max),
            (0.0, 100.0, 0.0, 100.0)
        );
        assert_eq!((s.grid.nx, s.grid.ny, s.steps), (100, 100, 50), "{name}");
        for r in &s.robots {
            match r.sensor.model {
                SensorModel::Bearing { sigma } => assert_eq!(sigma, 0.5),
                SensorModel::Range { sigma } => assert_eq!(sigma, 5.0),
                other => panic!("{name}: unexpected sensor {other:?}"),
            }
        }
    }

    let homogeneous = load("ring6-static-bearing.toml");
    assert_eq!(kinds(&homogeneous), vec!["bearing"; 6]);
    assert!(homogeneous.robots.iter().all(|r| r.motion.is_static()));
    let target = homogeneous.targets[0].motion;
    assert!(target.is_static());
    assert_ne!(target.position_at(1), Vec2::new(50.0, 50.0), "target not at the centre");

    let hetero = load("ring6-static-hetero.toml");
    let mut sorted = kinds(&hetero);
    sorted.sort();
    assert_eq!(sorted, [["bearing"; 3], ["range"; 3]].concat());
    assert!(hetero.robots.iter().all(|r| r.motion.is_static()));
    assert!(hetero.targets[0].motion.is_static());

    let moving = load("ring6-moving-hetero.toml");
    assert_eq!(kinds(&moving), kinds(&hetero));
    assert!(moving.robots.iter().all(|r| matches!(r.motion, Motion::Circle { .. })));
    assert!(matches!(
        moving.targets[0].motion,
        Motion::Linear { velocity: Vec2 { x: 1.0, y: 1.0 }, .. }
    ));
    assert_eq!(moving.targets[0].model.drift, Vec2::new(1.0, 1.0));
    assert!(moving.targets[0].model.sigma > 0.0 && moving.targets[0].model.sigma <= 1.0);
    // Robots really move, and the world keeps everything in the field.
    let world = World::new(&moving);
    assert_ne!(world.state(1).robots, world.state(2).robots);
    let g = moving.grid;
    for k in 1..=moving.steps {
        let st = world.state(k);
        let inside = |p: Vec2| p.x >= g.x_min && p.x <= g.x_max && p.y >= g.y_min && p.y <= g.y_max;
        assert!(st.targets.iter().all(|&p| inside(p)));
        assert!(st.robots.iter().all(|p| inside(p.position())));
    }
}

/// `(key, reason)` from a fixture's `# expect:` and `# reason:` lines.
fn expectations(text: &str, file: &Path) -> (String, Option<String>) {
    let mut key = None;
    let mut reason = None;
    for line in text.lines().take_while(|l| l.starts_with('#')) {
        if let Some(k) = line.strip_prefix("# expect:") {
            key = Some(k.trim().to_owned());
        } else if let Some(r) = line.strip_prefix("# reason:") {
            reason = Some(r.trim().to_owned());
        }
    }
    let key = key.unwrap_or_else(|| panic!("{}: no `# expect: KEY` line", file.display()));
    (key, reason)
}

#[test]
fn every_bad_config_is_refused_with_file_and_key() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/bad_configs");
    let files = toml_files(&dir);
    assert!(files.len() >= 10, "expected the bad-config fixtures");
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let (key, reason) = expectations(&text, &f);
        let e = match config::load(&f) {
            Ok(_) => panic!("{}: accepted, expected an error at {key}", f.display()),
            Err(e) => e,
        };
        assert!(!matches!(e, ConfigError::Io { .. }), "{e}");
        let shown = e.to_string();
        let file_name = f.file_name().unwrap().to_str().unwrap();
        assert!(shown.contains(file_name), "{file_name}: message lacks the file: {shown}");
        assert_eq!(e.key(), Some(key.as_str()), "{file_name}: {shown}");
        assert!(
            shown.contains(&format!(": {key}: ")),
            "{file_name}: message lacks the key: {shown}"
        );
        if let Some(reason) = reason {
            assert!(shown.contains(&reason), "{file_name}: wanted {reason:?} in {shown}");
        }
    }
}
