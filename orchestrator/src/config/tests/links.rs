//! Time-varying networks, scheduled actions, FIFO options and the realtime
//! clock in configs.

use protocol::control::Action;
use protocol::orchestrator_to_agent::TransportLimits;
use protocol::{Pose, Step, SwarmId};

use super::*;
use crate::links::switching::{fig3_12, Order};
use crate::links::{fjsc, LinkSet};
use crate::scenario::ScheduledAction;

/// BASE with three more robots (six in all) and `network` in place of the
/// ring.
fn six(network: &str) -> String {
    let extra = "\n[[robots]]\nsensor = { kind = \"range\", sigma = 5.0 }\nmotion = { kind = \"static\", at = [20.0, 40.0] }\n";
    with(r#"topology = "ring""#, network) + &extra.repeat(3)
}

fn with_actions(actions: &str) -> String {
    BASE.to_owned() + actions
}

fn refused(text: &str, key: &str, reason: &str) {
    let e = err(text);
    assert_eq!(e.key(), Some(key), "{e}");
    assert!(e.to_string().contains(reason), "wanted {reason:?} in {e}");
}

fn poses(n: usize) -> Vec<Pose> {
    vec![Pose { x: 0.0, y: 0.0, theta: 0.0 }; n]
}

#[test]
fn switching_preset_fig3_12() {
    let s = ok(&six("topology = \"switching\"\ngraphs = \"fig3.12\""));
    let Topology::Switching(sw) = &s.network.topology else { panic!("{:?}", s.network) };
    assert_eq!((sw.preset.as_deref(), sw.dwell, sw.order), (Some("fig3.12"), 1, Order::Shuffled));
    assert_eq!(sw.graphs, fig3_12());
    let seq: Vec<LinkSet> = s.network.sequence(s.steps, |_| poses(6));
    let t = fjsc::interval_bound(&seq).expect("FJSC");
    assert!(t <= 7, "{t}");
    // The seed comes from the run seed unless given.
    let other =
        parse_with(&six("topology = \"switching\"\ngraphs = \"fig3.12\""), file(), Some(5), None)
            .unwrap();
    assert_ne!(other.network, s.network);
    let fixed = |seed: Option<u64>| {
        let text = six("topology = \"switching\"\ngraphs = \"fig3.12\"\nseed = 77\ndwell = 3\norder = \"cycle\"");
        parse_with(&text, file(), seed, None).unwrap().network
    };
    assert_eq!(fixed(Some(1)), fixed(Some(2)), "an explicit seed ignores --seed");
    let Topology::Switching(sw) = fixed(None).topology else { unreachable!() };
    assert_eq!((sw.seed, sw.dwell, sw.order), (77, 3, Order::Cycle));
}

#[test]
fn switching_explicit_graphs() {
    let s = ok(&with(
        r#"topology = "ring""#,
        "topology = \"switching\"\ngraphs = [[[0, 1]], [[1, 2], [2, 0]]]\norder = \"random\"",
    ));
    let Topology::Switching(sw) = &s.network.topology else { panic!() };
    assert_eq!(sw.graphs, vec![vec![[0, 1], [1, 0]], vec![[1, 2], [2, 1], [2, 0], [0, 2]]]);
    assert_eq!(sw.preset, None);
    let d = ok(&with(
        r#"topology = "ring""#,
        "topology = \"switching\"\ngraphs = [[[0, 1]], []]\ndirected = true",
    ));
    let Topology::Switching(sw) = &d.network.topology else { panic!() };
    assert_eq!(sw.graphs, vec![vec![[0, 1]], vec![]]);
}

#[test]
fn switching_refusals() {
    let net = |t: &str| with(r#"topology = "ring""#, t);
    refused(&net("topology = \"switching\""), "network.graphs", "required");
    refused(
        &net("topology = \"switching\"\ngraphs = \"fig3.12\""),
        "network.graphs",
        "drawn for 6 robots; this team has 3",
    );
    refused(
        &net("topology = \"switching\"\ngraphs = \"fig9\""),
        "network.graphs",
        "unknown graph preset \"fig9\" (known: fig3.12)",
    );
    refused(&net("topology = \"switching\"\ngraphs = []"), "network.graphs", "at least one graph");
    refused(
        &net("topology = \"switching\"\ngraphs = [[[0, 1]], [[1, 3]]]"),
        "network.graphs[1][0][1]",
        "robot 3 does not exist",
    );
    refused(
        &net("topology = \"switching\"\ngraphs = [[[0, 1], [1, 0]]]"),
        "network.graphs[0][1]",
        "listed twice",
    );
    refused(
        &net("topology = \"switching\"\ngraphs = 3"),
        "network.graphs",
        "a preset name in quotes",
    );
    refused(
        &net("topology = \"switching\"\ngraphs = [[[0, 1]]]\ndwell = 0"),
        "network.dwell",
        "from 1",
    );
    refused(
        &net("topology = \"switching\"\ngraphs = [[[0, 1]]]\norder = \"sorted\""),
        "network.order",
        "unknown order",
    );
    refused(
        &six("topology = \"switching\"\ngraphs = \"fig3.12\"\ndirected = true"),
        "network.directed",
        "preset",
    );
    refused(
        &net("topology = \"ring\"\ndwell = 2"),
        "network.dwell",
        "not used by topology \"ring\"",
    );
}

#[test]
fn schedules() {
    let text = with(
        r#"topology = "ring""#,
        "topology = \"schedule\"\nschedule = [{ from = 1, links = [[0, 1]] }, { from = 10, links = [[1, 2], [2, 0]] }]",
    );
    let s = ok(&text);
    let links = |k| s.network.links_at(k, &poses(3)).edges();
    assert_eq!(links(9), vec![(0, 1), (1, 0)]);
    assert_eq!(links(10), vec![(0, 2), (1, 2), (2, 0), (2, 1)]);
    // --steps cuts entries past the new end.
    let cut = parse_with(&text, file(), None, Some(9)).unwrap();
    let Topology::Schedule(sch) = &cut.network.topology else { panic!() };
    assert_eq!(sch.schedule.len(), 1);
    let net = |t: &str| with(r#"topology = "ring""#, t);
    refused(&net("topology = \"schedule\""), "network.schedule", "required");
    refused(
        &net("topology = \"schedule\"\nschedule = []"),
        "network.schedule",
        "at least one entry",
    );
    refused(
        &net("topology = \"schedule\"\nschedule = [{ from = 2, links = [] }]"),
        "network.schedule[0].from",
        "must be 1 in the first entry",
    );
    refused(&net("topology = \"schedule\"\nschedule = [{ from = 1, links = [] }, { from = 1, links = [] }]"), "network.schedule[1].from", "later than the previous");
    refused(&net("topology = \"schedule\"\nschedule = [{ from = 1, links = [] }, { from = 21, links = [] }]"), "network.schedule[1].from", "from 1 to 20");
    refused(
        &net("topology = \"schedule\"\nschedule = [{ from = 1, links = [[0, 0]] }]"),
        "network.schedule[0].links[0]",
        "to itself",
    );
    refused(
        &net("topology = \"schedule\"\nschedule = [{ from = 1, links = [], to = 3 }]"),
        "network.schedule[0].to",
        "unknown key",
    );
}

#[test]
fn loss_on_any_topology() {
    let s = ok(&with(r#"topology = "ring""#, "topology = \"complete\"\nloss = 0.5\nloss_seed = 8"));
    assert_eq!(s.network.loss.map(|l| (l.p, l.seed)), Some((0.5, 8)));
    assert!(!s.network.is_fixed());
    assert_eq!(s.record_json()["network"]["loss"], json!({"p": 0.5, "seed": 8}));
    let derived = ok(&with(r#"topology = "ring""#, "topology = \"ring\"\nloss = 0.1"));
    assert!(derived.network.loss.is_some_and(|l| l.p == 0.1));
    let net = |t: &str| with(r#"topology = "ring""#, t);
    refused(&net("topology = \"ring\"\nloss = 1.5"), "network.loss", "a probability");
    refused(&net("topology = \"ring\"\nloss = nan"), "network.loss", "got NaN");
    refused(
        &net("topology = \"ring\"\nloss_seed = 3"),
        "network.loss_seed",
        "only used with `loss`",
    );
}

#[test]
fn actions_resolve_and_expand_for() {
    let s = ok(&with_actions(
        r#"
[[actions]]
at = 5
do = "link-down"
link = [1, 2]
for = 10

[[actions]]
at = 15
do = "link-down"
link = [0, 1]
oneway = true

[[actions]]
at = 3
do = "partition"
groups = [[0, 1], [2]]
for = 2

[[actions]]
at = 4
do = "loss"
p = 0.3

[[actions]]
at = 6
do = "loss"
p = 1
link = [2, 0]
oneway = true
for = 1

[[actions]]
at = 8
do = "kill"
agent = 2
for = 4

[[actions]]
at = 9
do = "isolate"
agent = 1

[[actions]]
at = 20
do = "heal"

[[actions]]
at = 1
do = "pause"
"#,
    ));
    let at = |at: Step, action: Action| ScheduledAction { at, action };
    assert_eq!(
        s.actions,
        vec![
            at(1, Action::Pause),
            at(3, Action::Partition { groups: vec![vec![0, 1], vec![2]] }),
            at(4, Action::Loss { p: 0.3, link: None, oneway: false }),
            at(5, Action::Heal),
            at(5, Action::LinkDown { a: 1, b: 2, oneway: false }),
            at(6, Action::Loss { p: 1.0, link: Some((2, 0)), oneway: true }),
            at(7, Action::Loss { p: 0.0, link: Some((2, 0)), oneway: true }),
            at(8, Action::Kill { agent: 2 }),
            at(9, Action::Isolate { agent: 1 }),
            at(12, Action::Restart { agent: 2 }),
            // The undoing comes before the new action of the same step.
            at(15, Action::LinkUp { a: 1, b: 2, oneway: false }),
            at(15, Action::LinkDown { a: 0, b: 1, oneway: true }),
            at(20, Action::Heal),
        ]
    );
    assert_eq!(s.actions_at(5).len(), 2);
    assert!(s.actions_at(2).is_empty());
    let v = s.record_json();
    assert_eq!(
        v["actions"][4],
        json!({"at": 5, "do": "link-down", "link": [1, 2], "oneway": false})
    );
    assert_eq!(v["actions"][1], json!({"at": 3, "do": "partition", "groups": [[0, 1], [2]]}));
    // --steps drops what falls past the new end, undoings included.
    let cut = parse_with(&with_actions("[[actions]]\nat = 5\ndo = \"isolate\"\nagent = 0\nfor = 10\n[[actions]]\nat = 12\ndo = \"heal\"\n"), file(), None, Some(10)).unwrap();
    assert_eq!(cut.actions, vec![at(5, Action::Isolate { agent: 0 })]);
}

#[test]
fn action_refusals() {
    let act = |body: &str| with_actions(&format!("[[actions]]\n{body}\n"));
    refused(&act("at = 1\ndo = \"explode\""), "actions[0].do", "unknown action \"explode\"");
    refused(&act("at = 1\ndo = \"status\""), "actions[0].do", "unknown action");
    refused(&act("at = 0\ndo = \"heal\""), "actions[0].at", "from 1 to 20");
    refused(&act("at = 21\ndo = \"heal\""), "actions[0].at", "from 1 to 20");
    refused(&act("do = \"heal\""), "actions[0].at", "required");
    refused(
        &act("at = 2\ndo = \"heal\"\nagent = 1"),
        "actions[0].agent",
        "not used by action \"heal\"",
    );
    refused(&act("at = 2\ndo = \"heal\"\ncolour = 1"), "actions[0].colour", "unknown key");
    refused(
        &act("at = 2\ndo = \"link-down\""),
        "actions[0].link",
        "required for action \"link-down\"",
    );
    refused(
        &act("at = 2\ndo = \"link-down\"\nlink = [1, 3]"),
        "actions[0].link[1]",
        "robot 3 does not exist",
    );
    refused(&act("at = 2\ndo = \"link-up\"\nlink = [1, 1]"), "actions[0].link", "to itself");
    refused(
        &act("at = 2\ndo = \"link-up\"\nlink = [0, 1]\nfor = 3"),
        "actions[0].for",
        "not used by action \"link-up\"",
    );
    refused(
        &act("at = 15\ndo = \"link-down\"\nlink = [0, 1]\nfor = 10"),
        "actions[0].for",
        "ends at step 25, after the last step 20",
    );
    refused(&act("at = 2\ndo = \"link-down\"\nlink = [0, 1]\nfor = 0"), "actions[0].for", "from 1");
    refused(&act("at = 2\ndo = \"kill\"\nagent = 3"), "actions[0].agent", "robot 3 does not exist");
    refused(&act("at = 2\ndo = \"isolate\""), "actions[0].agent", "required");
    refused(&act("at = 2\ndo = \"loss\""), "actions[0].p", "required");
    refused(&act("at = 2\ndo = \"loss\"\np = -0.1"), "actions[0].p", "a probability");
    refused(
        &act("at = 2\ndo = \"loss\"\np = 0.5\noneway = true"),
        "actions[0].oneway",
        "needs `link`",
    );
    refused(
        &act("at = 2\ndo = \"partition\"\ngroups = []"),
        "actions[0].groups",
        "at least one group",
    );
    refused(
        &act("at = 2\ndo = \"partition\"\ngroups = [[0], []]"),
        "actions[0].groups[1]",
        "empty group",
    );
    refused(
        &act("at = 2\ndo = \"partition\"\ngroups = [[0, 1], [2, 1]]"),
        "actions[0].groups[1][1]",
        "robot 1 is already in group 0",
    );
    refused(
        &act("at = 2\ndo = \"partition\"\ngroups = [[0, 5]]"),
        "actions[0].groups[0][1]",
        "robot 5 does not exist",
    );
    let second = with_actions(
        "[[actions]]\nat = 2\ndo = \"heal\"\n[[actions]]\nat = 2\ndo = \"restart\"\nagent = 9\n",
    );
    let e = err(&second);
    assert_eq!(e.key(), Some("actions[1].agent"), "{e}");
    assert!(e.line().is_some(), "{e}");
}

#[test]
fn fifo_options() {
    let est = |body: &str| BASE.to_owned() + "[estimation]\n" + body + "\n";
    let s = ok(&est("estimators = [\"fifo\", \"lifo\"]\nfifo = { trimming = false, window = 20 }"));
    assert_eq!(s.estimators, vec![EstimatorKind::Fifo, EstimatorKind::Lifo]);
    assert_eq!(s.fifo, FifoOptions { trimming: false, window: Some(20) });
    assert_eq!(s.record_json()["fifo"], json!({"trimming": false, "window": 20}));
    let d = ok(&est("estimators = [\"fifo\"]\nfifo = { window = 5 }"));
    assert_eq!(d.fifo, FifoOptions { trimming: true, window: Some(5) });
    assert_eq!(ok(BASE).record_json()["fifo"], json!({"trimming": true, "window": null}));
    refused(&est("fifo = { trimming = true }"), "estimation.fifo", "does not list \"fifo\"");
    // The particle-filter kinds by name; FIFO-PF takes the FIFO options too.
    let pf = ok(&est("estimators = [\"lifo\", \"lifo-pf\", \"fifo-pf\"]\nfifo = { window = 7 }"));
    assert_eq!(pf.estimators, vec![EstimatorKind::Lifo, EstimatorKind::LifoPf, EstimatorKind::FifoPf]);
    assert_eq!(pf.fifo, FifoOptions { trimming: true, window: Some(7) });
    refused(&est("estimators = [\"lifo-pf\"]\nfifo = { window = 7 }"), "estimation.fifo", "\"fifo-pf\"");
    refused(
        &est("estimators = [\"fifo\"]\nfifo = { window = 0 }"),
        "estimation.fifo.window",
        "from 1",
    );
    refused(
        &est("estimators = [\"fifo\"]\nfifo = { windows = 3 }"),
        "estimation.fifo.windows",
        "unknown key",
    );
}

#[test]
fn realtime_clock_and_rate() {
    let run = |body: &str| with("steps = 20", &format!("steps = 20\n{body}"));
    let s = ok(&run("clock = \"realtime\"\nrate = 10"));
    assert_eq!((s.clock, s.rate), (ClockMode::Realtime, Some(10.0)));
    let v = s.record_json();
    assert_eq!((v["clock"].clone(), v["rate"].clone()), (json!("realtime"), json!(10.0)));
    let spec = s.agent_spec(
        SwarmId(7),
        1,
        TransportLimits { max_message_bytes: 1 << 20, subscriber_buffer: 4 },
    );
    assert_eq!(
        (spec.clock, spec.fifo, spec.first_step),
        (ClockMode::Realtime, FifoOptions::default(), 1)
    );
    let capped = ok(&run("rate = 2.5"));
    assert_eq!((capped.clock, capped.rate), (ClockMode::Lockstep, Some(2.5)));
    assert!(ok(BASE).record_json().get("rate").is_none());
    refused(&run("clock = \"realtime\"\nrate = 0"), "run.rate", "(0, 10000]");
    refused(&run("clock = \"realtime\"\nrate = nan"), "run.rate", "got NaN");
    refused(&run("rate = 1e9"), "run.rate", "(0, 10000]");
}
