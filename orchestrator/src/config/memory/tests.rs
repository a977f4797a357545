use std::path::Path;

use super::machine::{cgroup_room, mem_available, GIB};
use super::*;
use crate::config::parse;

/// `robots` static robots and `targets` targets (`moving`: on a line) on an
/// `nx` x `nx` grid over 100 m x 100 m.
fn scenario(robots: usize, targets: usize, nx: u32, extra: &str) -> Scenario {
    let mut text = format!(
        "[run]\nsteps = 5\n[field]\nx = [0.0, 100.0]\ny = [0.0, 100.0]\nnx = {nx}\nny = {nx}\n\
         [network]\ntopology = \"complete\"\n{extra}\n"
    );
    for i in 0..targets {
        let at = 10.0 + (i % 80) as f64;
        text.push_str(&format!("[[targets]]\nmotion = {{ kind = \"static\", at = [{at}, 50.0] }}\n"));
    }
    for i in 0..robots {
        let at = 10.0 + (i % 80) as f64;
        text.push_str(&format!(
            "[[robots]]\nsensor = {{ kind = \"range\", sigma = 5.0 }}\nmotion = {{ kind = \"static\", at = [{at}, 20.0] }}\n"
        ));
    }
    parse(&text, Path::new("memory-test.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn term<'a>(e: &'a MemoryEstimate, starts: &str) -> &'a Term {
    e.terms.iter().find(|t| t.what.starts_with(starts)).unwrap_or_else(|| panic!("no term {starts:?} in {e:#?}"))
}

/// Two robots, one static target, 10 x 10 cells, LIFO, complete links, 5
/// steps, the PDFs of the last step recorded: every term by hand.
#[test]
fn a_small_scenario_by_hand() {
    let e = estimate(&scenario(2, 1, 10, ""));
    let cells = 100;
    let agent = 3 * MIB / 2              // the process
        + 96 * KIB                       // one peer's ports
        + 2 * cells * 16                 // the agent's grid and LIFO's
        + cells * 8                      // one PDF: the target is static
        + 6 * cells * 8                  // predict's two buffers, an update's sum (2), map and masses
        + 2 * (64 + 32)                  // LIFO's buffer: a pair per robot
        + 3 * 2 * (16 + 24)              // the message sent, the peer's raw and decoded
        + 4 * 4096 + 2 * (16 + 24)       // its publisher's 2 + 2 samples (one reader), the peer's message read
        + 2 * (4096 + 160 + cells * 8)   // the report with its PDF, built and encoded
        + 4 * 8192; //                      in 4 samples of 8 KiB (as the report without its PDF: none replaced)
    let orchestrator = 2 * MIB           // the process
        + 2 * 256 * KIB                  // its ports to two agents
        + cells * 16 + 5 * cells * 8     // CF: grid, PDF, recorded copy, 3 for a step
        + 2 * 3 * cells * 8              // two reports' PDFs, read, raw and decoded
        + 5 * (96 * 2 + 24 * 2); //         5 steps of two robots and two links
    assert_eq!(e.agents, 2);
    assert_eq!(e.per_agent(), agent, "{e:#?}");
    assert_eq!(e.orchestrator(), orchestrator, "{e:#?}");
    assert_eq!(e.total(), 2 * agent + orchestrator);
    assert_eq!(agent, 1_739_744, "the sum above, added up by hand");
    // Two agent processes of 1.5 MiB outweigh the orchestrator's 2 MiB.
    let big = e.biggest().unwrap();
    assert_eq!((big.what.as_str(), big.key().as_str()), ("the agent process", "robots"));
}

/// FIFO keeps 3 + 13 beliefs per target once the run is long enough to
/// fill its cache, fewer before; particles add their sets.
#[test]
fn fifo_counts_its_replay_cache() {
    let short = estimate(&scenario(1, 2, 100, "[estimation]\nestimators = [\"fifo\"]"));
    // 5 steps: no more than 5 cached times.
    assert_eq!(term(&short, "fifo:").bytes, 2 * (3 + 5) * 10_000 * 8);
    let mut long = scenario(1, 2, 100, "[estimation]\nestimators = [\"fifo\", \"fifo-pf\"]");
    long.steps = 50;
    let e = estimate(&long);
    let fifo = term(&e, "fifo:");
    assert_eq!(fifo.bytes, 2 * 16 * 10_000 * 8);
    assert!(fifo.what.contains("2 targets x 16 PDFs x 10,000 cells x 8 bytes"), "{}", fifo.what);
    assert_eq!(fifo.key(), "targets");
    assert_eq!(term(&e, "fifo-pf:").bytes, 2 * 16 * (10_000 * 8 + 4000 * 24));
    assert_eq!(term(&e, "3 grids").bytes, 3 * 10_000 * 16);
}

/// A moving target's grid DBF keeps its replays' sums: two arrays per
/// time, at most the cache's bound plus one, no more times than the run.
#[test]
fn grid_dbfs_count_their_replay_sums() {
    let moving = "[[targets]]\nmotion = { kind = \"linear\", start = [10.0, 10.0], velocity = [0.5, 0.0] }\n";
    let mut s = scenario(1, 0, 100, &format!("[estimation]\nestimators = [\"lifo\", \"fifo\", \"fifo-pf\"]\n{moving}"));
    let sum = 2 * 10_000 * 8;
    assert_eq!(term(&estimate(&s), "lifo: 1 moving targets x up to").bytes, 6 * sum, "5 steps + 1");
    s.steps = 1000;
    let e = estimate(&s);
    let fifo = term(&e, "fifo: 1 moving targets x up to");
    assert_eq!(fifo.bytes, estimation::filter::REPLAY_SUMS_BYTES as u64 + sum);
    assert!(!e.terms.iter().any(|t| t.what.starts_with("fifo-pf: 1 moving")), "particles keep no sums");
    let still = estimate(&scenario(1, 1, 100, "[estimation]\nestimators = [\"fifo\"]"));
    assert!(!still.terms.iter().any(|t| t.what.contains("replay sums")), "a static target keeps none");
}

/// The case of issue #11: 1,024 targets on a 2000 x 2000 grid passed every
/// bound. An agent's PDFs alone are 32.8 GB; CF holds two per target at
/// its last step (the filter's and the recorded copy).
#[test]
fn many_targets_on_a_fine_grid_are_refused_naming_the_figure() {
    let s = scenario(1, 1024, 2000, "[record]\npdf_steps = []");
    let e = estimate(&s);
    assert_eq!(term(&e, "lifo:").bytes, 1024 * 4_000_000 * 8, "one PDF per static target");
    let big = e.biggest().unwrap();
    assert_eq!((big.whose, big.key()), (Whose::Orchestrator, "targets".to_owned()));
    assert_eq!(big.bytes, 4_000_000 * 16 + (2 * 1024 + 3) * 4_000_000 * 8);
    // 32.9 GB for the agent, 65.7 GB for the orchestrator.
    assert!(e.total() > 91 * GIB && e.total() < 93 * GIB, "{e}");

    let small = Available { bytes: 22 * GIB, source: "MemAvailable" };
    let p = check(&s, &small).unwrap_err();
    assert_eq!(p.key.to_string(), "targets");
    assert!(p.reason.starts_with("the scenario needs about 92.0 GiB (1 agent x 30.8 GiB + the orchestrator's 61.2 GiB)"), "{}", p.reason);
    assert!(p.reason.contains("more than this machine has available, 22.0 GiB (MemAvailable)"), "{}", p.reason);
    assert!(p.reason.contains("CF: 1,024 targets x 2 PDFs"), "{}", p.reason);
    assert!(check(&s, &Available { bytes: 100 * GIB, source: "test" }).is_ok());

    // Recording the PDFs (by default, of the last step) puts all 1,024 of
    // them in one report: that is the biggest term then.
    let recorded = scenario(1, 1024, 2000, "");
    let p = check(&recorded, &small).unwrap_err();
    assert_eq!(p.key.to_string(), "record.pdf_steps", "{}", p.reason);
}

/// A large swarm is bounded by its transport ports (quadratic), at `robots`.
#[test]
fn a_large_swarm_is_refused_at_robots() {
    let s = scenario(600, 1, 10, "");
    let p = check(&s, &Available { bytes: 22 * GIB, source: "MemAvailable" }).unwrap_err();
    assert_eq!(p.key.to_string(), "robots");
    assert!(p.reason.contains("599 peers x 96 KiB of transport ports"), "{}", p.reason);
    assert!(p.reason.contains("per agent"), "{}", p.reason);
    // 600 agents x 599 peers x 96 KiB is 32.9 GiB; their messages (every
    // peer's buffer, raw and decoded, and read in shared memory) add 25.
    let e = estimate(&s);
    assert!(e.total() > 55 * GIB && e.total() < 62 * GIB, "{e}");
}

#[test]
fn a_grid_alone_is_refused_at_field() {
    let s = scenario(1, 1, 2000, "[estimation]\nestimators = [\"fifo\"]");
    let p = check(&s, &Available { bytes: 100 * MIB, source: "test" }).unwrap_err();
    assert_eq!(p.key.to_string(), "field", "{}", p.reason);
}

#[test]
fn available_memory_is_read_from_meminfo_and_cgroups() {
    let meminfo = "MemTotal:       24576000 kB\nMemFree:  1 kB\nMemAvailable:   24004984 kB\n";
    assert_eq!(mem_available(meminfo), Some(24_004_984 * 1024));
    assert_eq!(mem_available("MemTotal: 5 kB\n"), None);
    assert_eq!(mem_available("MemAvailable: lots kB\n"), None);
    assert_eq!(mem_available("MemAvailable: 5 MB\n"), None, "an unknown unit is not guessed");
    assert_eq!(cgroup_room(Some("max\n"), Some("100\n")), None);
    assert_eq!(cgroup_room(Some("1000\n"), Some("100\n")), Some(900));
    assert_eq!(cgroup_room(Some("1000\n"), None), None);
    let a = available();
    assert!(a.bytes > 0, "{a}");
}

#[test]
fn figures_are_written_for_people() {
    assert_eq!(count(0), "0");
    assert_eq!(count(999), "999");
    assert_eq!(count(4_000_000), "4,000,000");
    assert_eq!(count(1024), "1,024");
    assert_eq!(bytes(512), "512 bytes");
    assert_eq!(bytes(800 * KIB), "800.0 KiB");
    assert_eq!(bytes(3 * MIB / 2), "1.5 MiB");
    assert_eq!(bytes(34_359_738_368), "32.0 GiB");
    assert_eq!(bytes(u64::MAX), "16777216.0 TiB");
    assert_eq!(slice(10), 4096);
    assert_eq!(slice(5000), 8192);
    assert_eq!(slice(u64::MAX), u64::MAX);
    assert_eq!(mul(&[u64::MAX, 2]), u64::MAX);
}
