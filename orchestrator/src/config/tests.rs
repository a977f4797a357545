use std::f64::consts::PI;
use std::path::Path;

use protocol::model::{EstimatorKind, FifoOptions, TargetModel};
use protocol::sensor::{SensorDomain, SensorModel};
use protocol::Vec2;
use serde_json::json;

use super::*;
use crate::links::{Network, Topology};
use crate::scenario::{ClockMode, Prior};

mod links;
mod player;
mod literal;
mod truth;
use crate::world::Motion;

const BASE: &str = r#"
[run]
steps = 20

[field]
x = [0.0, 100.0]
y = [0.0, 50.0]
nx = 100
ny = 50

[network]
topology = "ring"

[[targets]]
motion = { kind = "static", at = [62.0, 38.0] }

[[robots]]
sensor = { kind = "bearing", sigma = 0.5 }
motion = { kind = "static", at = [10.0, 10.0] }

[[robots]]
sensor = { kind = "range", sigma = 5.0 }
motion = { kind = "static", at = [90.0, 10.0], heading = 1.0 }

[[robots]]
sensor = { kind = "range_bearing", cov = [4.0, 1.0, 1.0, 2.0], max_range = 30.0 }
motion = { kind = "circle", center = [50.0, 25.0], radius = 10.0, period = 20 }
"#;

fn file() -> &'static Path {
    Path::new("configs/test-base.toml")
}

fn ok(text: &str) -> Scenario {
    parse(text, file()).unwrap_or_else(|e| panic!("{e}"))
}

fn err(text: &str) -> ConfigError {
    match parse(text, file()) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e,
    }
}

/// `BASE` with one substring replaced (which must be there).
fn with(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "BASE lacks {from:?}");
    BASE.replacen(from, to, 1)
}

#[test]
fn base_fills_in_defaults() {
    let s = ok(BASE);
    assert_eq!(s.name, "test-base");
    assert_eq!((s.seed, s.steps), (0, 20));
    assert_eq!(s.clock, ClockMode::Lockstep);
    assert_eq!(s.step_timeout_ms, DEFAULT_STEP_TIMEOUT_MS);
    assert_eq!(s.estimators, vec![EstimatorKind::Lifo]);
    assert_eq!(s.prior, Prior::Uniform);
    assert_eq!(s.pdf_steps, vec![20]);
    assert_eq!(s.network, Network::from(Topology::Ring));
    assert!(s.actions.is_empty());
    assert_eq!(s.rate, None);
    assert_eq!(s.fifo, FifoOptions::default());
    assert_eq!((s.grid.nx, s.grid.ny, s.grid.y_max), (100, 50, 50.0));
    assert_eq!(s.robots.len(), 3);
    assert_eq!(s.robots[0].sensor.model, SensorModel::Bearing { sigma: 0.5 });
    assert_eq!(s.robots[0].sensor.domain, SensorDomain::default());
    assert_eq!(s.robots[0].motion, Motion::Static { at: Vec2::new(10.0, 10.0), heading: 0.0 });
    assert_eq!(s.robots[2].sensor.domain.max_range, Some(30.0));
    assert_eq!(s.targets[0].model, TargetModel::STATIC);
}

#[test]
fn everything_given_explicitly() {
    let text = BASE.replacen("[run]\nsteps = 20", "name = \"full\"\n[run]\nsteps = 20\nseed = 7\nclock = \"lockstep\"\nstep_timeout_ms = 250", 1)
        + "[estimation]\nestimators = [\"lifo\"]\nprior = \"uniform\"\n[record]\npdf_steps = [20, 1, 10, 10]\n";
    let s = ok(&text);
    assert_eq!(s.name, "full");
    assert_eq!(s.seed, 7);
    assert_eq!(s.step_timeout(), std::time::Duration::from_millis(250));
    assert_eq!(s.pdf_steps, vec![1, 10, 20], "sorted, duplicates merged");
    assert!(s.wants_pdf(10) && !s.wants_pdf(11));
}

#[test]
fn integers_serve_as_floats() {
    let s = ok(&with("at = [62.0, 38.0]", "at = [62, 38]"));
    assert_eq!(s.targets[0].motion.position_at(1), Vec2::new(62.0, 38.0));
}

#[test]
fn target_model_defaults_follow_the_path() {
    let linear = ok(&with(
        r#"{ kind = "static", at = [62.0, 38.0] }"#,
        r#"{ kind = "linear", start = [10.0, 10.0], velocity = [1.0, 1.0] }"#,
    ));
    assert_eq!(
        linear.targets[0].model,
        TargetModel { drift: Vec2::new(1.0, 1.0), sigma: DEFAULT_LINEAR_SIGMA }
    );
    let circle = ok(&with(
        r#"{ kind = "static", at = [62.0, 38.0] }"#,
        r#"{ kind = "circle", center = [50.0, 25.0], radius = 10.0, period = 4 }"#,
    ));
    let m = circle.targets[0].model;
    assert_eq!(m.drift, Vec2::default());
    // A quarter turn per step: the chord of 90 degrees on radius 10.
    assert!((m.sigma - 10.0 * 2f64.sqrt()).abs() < 1e-9, "{}", m.sigma);
    let given = ok(&with(
        r#"motion = { kind = "static", at = [62.0, 38.0] }"#,
        "motion = { kind = \"static\", at = [62.0, 38.0] }\nmodel = { drift = [0.5, 0.0], sigma = 0.1 }",
    ));
    assert_eq!(given.targets[0].model, TargetModel { drift: Vec2::new(0.5, 0.0), sigma: 0.1 });
}

#[test]
fn static_heading_is_wrapped() {
    let s = ok(&with("heading = 1.0", "heading = 7.0"));
    let Motion::Static { heading, .. } = s.robots[1].motion else { panic!() };
    assert!((heading - (7.0 - 2.0 * PI)).abs() < 1e-12);
}

#[test]
fn sensors_of_every_kind() {
    let s = ok(&with(
        r#"{ kind = "range", sigma = 5.0 }"#,
        r#"{ kind = "binary", det_cov = [25.0, 0.0, 0.0, 25.0], peak = 0.9, fov = 1.5, p_detect = 0.8 }"#,
    ));
    assert_eq!(
        s.robots[1].sensor.model,
        SensorModel::Binary { det_cov: [25.0, 0.0, 0.0, 25.0], peak: 0.9 }
    );
    assert_eq!(
        s.robots[1].sensor.domain,
        SensorDomain { max_range: None, fov: Some(1.5), p_detect: 0.8 }
    );
    let s = ok(&with(
        r#"{ kind = "range", sigma = 5.0 }"#,
        r#"{ kind = "linear_fov", cov = [1, 0, 0, 1], fov = 6.283185307179586 }"#,
    ));
    assert_eq!(s.robots[1].sensor.model, SensorModel::LinearFov { cov: [1.0, 0.0, 0.0, 1.0] });
}

#[test]
fn topologies() {
    let net = |t: &str| ok(&with(r#"topology = "ring""#, t)).network.topology;
    assert_eq!(net("topology = \"star\""), Topology::Star { hub: 0 });
    assert_eq!(net("topology = \"star\"\nhub = 2"), Topology::Star { hub: 2 });
    assert_eq!(net("topology = \"grid\"\ncols = 2"), Topology::Grid { cols: 2 });
    assert_eq!(net("topology = \"line\""), Topology::Line);
    assert_eq!(net("topology = \"complete\""), Topology::Complete);
    assert_eq!(
        net("topology = \"random_geometric\"\nradius = 40"),
        Topology::RandomGeometric { radius: 40.0 }
    );
    assert_eq!(
        net("topology = \"explicit\"\nlinks = [[0, 1], [2, 1]]"),
        Topology::Explicit { links: vec![[0, 1], [2, 1]], directed: false }
    );
    assert_eq!(
        net("topology = \"explicit\"\nlinks = [[0, 1], [1, 0]]\ndirected = true"),
        Topology::Explicit { links: vec![[0, 1], [1, 0]], directed: true }
    );
}

/// Each case: the config, the key the error must name, and a piece of its
/// reason.
#[test]
fn refusals_name_key_and_reason() {
    let static_target = r#"{ kind = "static", at = [62.0, 38.0] }"#;
    let cases: Vec<(String, &str, &str)> = vec![
        // Parse stage.
        (with("nx = 100", "nx = 100\nnz = 3"), "field.nz", "unknown key"),
        (with("ny = 50\n", ""), "field.ny", "is required but missing"),
        (with("[run]\nsteps = 20\n", "[run]\n"), "run.steps", "is required but missing"),
        (with("sigma = 0.5", "sigma = \"half\""), "robots[0].sensor.sigma", "invalid type"),
        (with("[4.0, 1.0, 1.0, 2.0]", "[4.0, 1.0, 1.0]"), "robots[2].sensor.cov", "length 3"),
        (with("[run]", "robot_count = 3\n[run]"), "robot_count", "unknown key"),
        (with("[[robots]]", "colour = 3\n[[robots]]"), "targets[0].colour", "unknown key"),
        (BASE.replace("[network]\ntopology = \"ring\"\n", ""), "network", "is required but missing"),
        // Run.
        (with("steps = 20", "steps = 0"), "run.steps", "from 1 to"),
        (with("steps = 20", "steps = 20\nclock = \"realtime\""), "run.rate", "required for clock"),
        (with("steps = 20", "steps = 20\nclock = \"fast\""), "run.clock", "unknown clock"),
        (with("steps = 20", "steps = 20\nstep_timeout_ms = 0"), "run.step_timeout_ms", "from 1"),
        (with("[run]", "name = \"a/b\"\n[run]"), "name", "letters"),
        // Field.
        (with("x = [0.0, 100.0]", "x = [0.0, 0.0]"), "field.x", "min < max"),
        (with("y = [0.0, 50.0]", "y = [50.0, 0.0]"), "field.y", "min < max"),
        (with("x = [0.0, 100.0]", "x = [0.0, inf]"), "field.x", "finite"),
        (with("nx = 100", "nx = 0"), "field.nx", "from 1 to 2000"),
        (with("ny = 50", "ny = 100000"), "field.ny", "from 1 to 2000"),
        // Sensors.
        (with("sigma = 0.5", "sigma = -1"), "robots[0].sensor.sigma", "must be a finite number > 0, got -1"),
        (with("sigma = 0.5", "sigma = nan"), "robots[0].sensor.sigma", "got NaN"),
        (with("sigma = 5.0", "sigma = inf"), "robots[1].sensor.sigma", "got inf"),
        (with(r#"kind = "bearing", sigma = 0.5"#, r#"kind = "bearing""#), "robots[0].sensor.sigma", "required"),
        (with(r#"kind = "bearing", sigma = 0.5"#, r#"kind = "bearing", sigma = 0.5, cov = [1, 0, 0, 1]"#), "robots[0].sensor.cov", "not used"),
        (with(r#"kind = "bearing""#, r#"kind = "sonar""#), "robots[0].sensor.kind", "unknown sensor kind"),
        (with("[4.0, 1.0, 1.0, 2.0]", "[1.0, 2.0, 2.0, 1.0]"), "robots[2].sensor.cov", "positive definite"),
        (with("[4.0, 1.0, 1.0, 2.0]", "[4.0, 1.0, 0.0, 2.0]"), "robots[2].sensor.cov", "symmetric"),
        (with("max_range = 30.0", "max_range = 0"), "robots[2].sensor.max_range", "> 0"),
        (with("max_range = 30.0", "fov = 7.0"), "robots[2].sensor.fov", "(0, 2 pi]"),
        (with("max_range = 30.0", "p_detect = 0"), "robots[2].sensor.p_detect", "(0, 1]"),
        (with(r#"{ kind = "range", sigma = 5.0 }"#, r#"{ kind = "binary", det_cov = [1, 0, 0, 1], peak = 1.5 }"#), "robots[1].sensor.peak", "(0, 1]"),
        // Motion.
        (with("at = [10.0, 10.0]", "at = [-1.0, 10.0]"), "robots[0].motion", "leaves the field at step 1"),
        (with("at = [62.0, 38.0]", "at = [62.0, 38.0], heading = 1.0"), "targets[0].motion.heading", "not used"),
        (with(r#"kind = "circle", center = [50.0, 25.0], radius = 10.0, period = 20"#, r#"kind = "circle", center = [50.0, 25.0], radius = 10.0"#), "robots[2].motion.period", "required"),
        (with("radius = 10.0, period = 20", "radius = -10.0, period = 20"), "robots[2].motion.radius", "> 0"),
        (with("radius = 10.0, period = 20", "radius = 30.0, period = 20"), "robots[2].motion", "leaves the field at step 5: at (59.27"),
        (with(r#"kind = "static", at = [10.0, 10.0]"#, r#"kind = "teleport", at = [10.0, 10.0]"#), "robots[0].motion.kind", "unknown motion kind"),
        (with(static_target, r#"{ kind = "linear", start = [60.0, 40.0], velocity = [1.0, 1.0] }"#), "targets[0].motion", "leaves the field at step 12: at (71, 51)"),
        (with(static_target, r#"{ kind = "sinusoid", start = [10.0, 10.0], velocity = [0, 0], amplitude = 1, period = 5 }"#), "targets[0].motion.velocity", "non-zero"),
        (with(static_target, "{ kind = \"static\", at = [62.0, 38.0] }\nmodel = { drift = [1, 1], sigma = -0.1 }"), "targets[0].model.sigma", ">= 0"),
        // Teams.
        (BASE.split("[[robots]]").next().unwrap().to_owned(), "robots", "at least one robot"),
        (with("[[targets]]\nmotion = { kind = \"static\", at = [62.0, 38.0] }\n", ""), "targets", "at least one target"),
        // Network.
        (with(r#"topology = "ring""#, r#"topology = "mesh""#), "network.topology", "unknown topology"),
        (with(r#"topology = "ring""#, "topology = \"ring\"\nhub = 1"), "network.hub", "not used"),
        (with(r#"topology = "ring""#, "topology = \"star\"\nhub = 3"), "network.hub", "robot 3 does not exist"),
        (with(r#"topology = "ring""#, "topology = \"grid\""), "network.cols", "required"),
        (with(r#"topology = "ring""#, "topology = \"grid\"\ncols = 4"), "network.cols", "from 1 to 3"),
        (with(r#"topology = "ring""#, "topology = \"random_geometric\"\nradius = -5"), "network.radius", "> 0"),
        (with(r#"topology = "ring""#, "topology = \"explicit\"\nlinks = [[0, 1], [1, 7]]"), "network.links[1][1]", "robot 7 does not exist"),
        (with(r#"topology = "ring""#, "topology = \"explicit\"\nlinks = [[0, 1], [1, 1]]"), "network.links[1]", "itself"),
        (with(r#"topology = "ring""#, "topology = \"explicit\"\nlinks = [[0, 1], [1, 0]]"), "network.links[1]", "twice"),
        (with(r#"topology = "ring""#, "topology = \"explicit\""), "network.links", "required"),
        // Estimation and record.
        (BASE.to_owned() + "[estimation]\nestimators = []\n", "estimation.estimators", "at least one"),
        (BASE.to_owned() + "[estimation]\nestimators = [\"lifo\", \"kalman\"]\n", "estimation.estimators[1]", "unknown estimator \"kalman\""),
        (BASE.to_owned() + "[estimation]\nestimators = [\"lifo\", \"lifo\"]\n", "estimation.estimators[1]", "twice"),
        (BASE.to_owned() + "[estimation]\nprior = \"gaussian\"\n", "estimation.prior", "unknown prior"),
        (BASE.to_owned() + "[record]\npdf_steps = [1, 21]\n", "record.pdf_steps[1]", "from 1 to 20"),
        (BASE.to_owned() + "[record]\npdf_steps = [0]\n", "record.pdf_steps[0]", "from 1 to 20"),
    ];
    for (text, key, reason) in cases {
        let e = err(&text);
        let shown = e.to_string();
        assert_eq!(e.key(), Some(key), "{shown}");
        assert!(shown.starts_with("configs/test-base.toml"), "{shown}");
        assert!(shown.contains(&format!(": {key}: ")), "{shown}");
        assert!(shown.contains(reason), "wanted {reason:?} in {shown}");
    }
}

#[test]
fn messages_carry_lines() {
    let e = err(&with("sigma = 5.0", "sigma = -5.0"));
    assert!(matches!(e, ConfigError::Invalid { .. }));
    // BASE starts with a blank line; robot 1's sensor is on line 22.
    assert_eq!(e.line(), Some(22), "{e}");
    assert_eq!(
        e.to_string(),
        "configs/test-base.toml:22: robots[1].sensor.sigma: must be a finite number > 0, got -5"
    );
    let e = err(&with("nx = 100", "nx = 100\nnz = 3"));
    assert!(matches!(e, ConfigError::Parse { .. }));
    assert_eq!(e.line(), Some(9), "{e}");
    let e = err("[run\nsteps = 1\n");
    assert!(matches!(e, ConfigError::Parse { key: None, .. }), "{e}");
    assert!(e.to_string().starts_with("configs/test-base.toml:1: "), "{e}");
}

#[test]
fn io_error_names_the_file() {
    let e = load(Path::new("/nonexistent/dir/x.toml")).unwrap_err();
    assert!(matches!(e, ConfigError::Io { .. }));
    assert!(e.to_string().starts_with("/nonexistent/dir/x.toml: cannot read"), "{e}");
}

#[test]
fn overrides_apply_before_validation() {
    let text = BASE.to_owned() + "[record]\npdf_steps = [1, 10, 20]\n";
    let s = parse_with(&text, file(), Some(9), Some(10)).unwrap();
    assert_eq!((s.seed, s.steps), (9, 10));
    assert_eq!(s.pdf_steps, vec![1, 10], "steps past the new end are dropped");
    let moving = with(
        r#"{ kind = "static", at = [62.0, 38.0] }"#,
        r#"{ kind = "linear", start = [60.0, 40.0], velocity = [1.0, 1.0] }"#,
    );
    assert!(parse_with(&moving, file(), None, Some(11)).is_ok());
    let e = parse_with(&moving, file(), None, Some(30)).unwrap_err();
    assert_eq!(e.key(), Some("targets[0].motion"), "{e}");
    let e = parse_with(BASE, file(), None, Some(0)).unwrap_err();
    assert!(e.to_string().contains("command line"), "{e}");
}

/// `--rate` has `run.rate`'s bounds, replaces it, stands in for it under a
/// realtime clock, and is what `run.json` records.
#[test]
fn rate_override_is_checked_and_recorded() {
    let rate = |r: f64| Overrides { rate: Some(r), ..Overrides::default() };
    let s = parse_overridden(BASE, file(), &rate(5.0)).unwrap();
    assert_eq!(s.rate, Some(5.0));
    assert_eq!(s.record_json()["rate"], json!(5.0));
    let capped = with("steps = 20", "steps = 20\nrate = 2.5");
    assert_eq!(parse_overridden(&capped, file(), &rate(7.0)).unwrap().record_json()["rate"], json!(7.0));
    assert_eq!(ok(&capped).record_json()["rate"], json!(2.5), "the config's, without --rate");
    let realtime = with("steps = 20", "steps = 20\nclock = \"realtime\"");
    assert_eq!(err(&realtime).key(), Some("run.rate"));
    assert_eq!(parse_overridden(&realtime, file(), &rate(10.0)).unwrap().rate, Some(10.0));
    assert_eq!(parse_overridden(BASE, file(), &rate(MAX_RATE)).unwrap().rate, Some(MAX_RATE));
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, MAX_RATE * 1.01, 1e9] {
        let e = parse_overridden(&capped, file(), &rate(bad)).unwrap_err();
        assert_eq!(e.key(), Some("run.rate"), "{e}");
        let shown = e.to_string();
        assert!(shown.contains("(0, 10000] (steps per second)") && shown.contains("(from the command line)"), "{shown}");
    }
    // One set of bounds for both.
    assert_eq!(check_rate(10.0), Ok(10.0));
    assert_eq!(check_rate(0.0), Err(RateError(0.0)));
    assert!(check_rate(f64::NAN).is_err());
    assert_eq!(
        check_rate(-2.0).unwrap_err().to_string(),
        "must be a number in (0, 10000] (steps per second), got -2"
    );
    let e = err(&with("steps = 20", "steps = 20\nrate = -2"));
    assert!(e.to_string().ends_with("run.rate: must be a number in (0, 10000] (steps per second), got -2"), "{e}");
}

#[test]
fn record_json_has_run_json_shapes() {
    let v = ok(BASE).record_json();
    assert_eq!(
        v["grid"],
        json!({"x_min": 0.0, "x_max": 100.0, "y_min": 0.0, "y_max": 50.0, "nx": 100, "ny": 50})
    );
    assert_eq!(v["clock"], "lockstep");
    assert_eq!(v["prior"], "uniform");
    assert_eq!(v["estimators"], json!(["lifo"]));
    assert_eq!(v["network"], json!({"topology": "ring"}));
    assert_eq!(v["record"], json!({"pdf_steps": [20]}));
    let agents = v["agents"].as_array().unwrap();
    assert_eq!(agents.len(), 3);
    assert_eq!(agents[0]["id"], 0);
    assert_eq!(agents[0]["sensor"], json!({"kind": "bearing", "sigma": 0.5}));
    assert_eq!(agents[0]["estimators"], json!(["lifo"]));
    assert_eq!(
        agents[2]["sensor"],
        json!({"kind": "range_bearing", "cov": [4.0, 1.0, 1.0, 2.0], "max_range": 30.0})
    );
    assert_eq!(agents[2]["motion"]["kind"], "circle");
    assert_eq!(
        v["targets"],
        json!([{"id": 0, "motion": {"kind": "static", "at": [62.0, 38.0], "heading": 0.0}, "model": {"drift": [0.0, 0.0], "sigma": 0.0}}])
    );
    assert_eq!(serde_json::to_value(ok(BASE)).unwrap(), v, "Serialize writes the same");
}

/// The follower may reverse (its safety layer backs off from a person who
/// turns back), down to minus its top speed; a planner that drives
/// forwards only refuses a negative low speed, naming the key.
#[test]
fn only_the_follower_may_reverse() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/follow-person.toml")).unwrap();
    let path = Path::new("configs/follow-person.toml");
    let s = parse(&text, path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.planning.map(|p| p.limits.v_min), Some(-3.0));
    assert!(text.contains("speed = [-3.0, 3.0]"));
    let e = parse(&text.replacen("speed = [-3.0, 3.0]", "speed = [-3.5, 3.0]", 1), path).unwrap_err().to_string();
    assert!(e.contains("planning.speed") && e.contains("low >= -high"), "{e}");
    let search = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/search-one-region.toml")).unwrap();
    let path = Path::new("configs/search-one-region.toml");
    assert!(parse(&search, path).is_ok());
    let e = parse(&search.replacen("speed = [0.0, 2.0]", "speed = [-1.0, 2.0]", 1), path).unwrap_err().to_string();
    assert!(e.contains("planning.speed") && e.contains("low >= 0"), "{e}");
}
