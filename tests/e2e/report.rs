//! `swarm report` on a real run: every figure and the summary exist, every
//! SVG is well-formed XML with its title, both axis texts and one legend
//! entry per series, and summary.md agrees with summary.json.

use std::path::Path;

use crate::common::*;

const AGENTS: usize = 6;
const ESTIMATORS: [&str; 2] = ["fifo", "lifo"];

/// Every `<text>` of an SVG, parsed as XML (so a malformed file fails).
fn texts(path: &Path) -> Vec<String> {
    let svg = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let doc = roxmltree::Document::parse(&svg).unwrap_or_else(|e| panic!("{}: not XML: {e}", path.display()));
    assert_eq!(doc.root_element().tag_name().name(), "svg", "{}", path.display());
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or_default().trim().to_owned())
        .collect()
}

/// Checks `file` has a text starting with `title`, the two axis texts, and
/// exactly `legend` among its texts, each once.
fn check_svg(dir: &Path, file: &str, title: &str, axes: [&str; 2], legend: &[String]) -> Vec<String> {
    let path = dir.join(file);
    let t = texts(&path);
    assert!(t.iter().any(|s| s.starts_with(title)), "{file}: no title {title:?} in {t:?}");
    for axis in axes {
        // A y axis over decades is logarithmic, and says so.
        let log = format!("{axis} (log scale)");
        assert!(t.iter().any(|s| *s == axis || *s == log), "{file}: no axis text {axis:?} in {t:?}");
    }
    for entry in legend {
        assert_eq!(t.iter().filter(|s| *s == entry).count(), 1, "{file}: legend entry {entry:?} in {t:?}");
    }
    t
}

#[test]
fn report_draws_every_figure_of_a_two_estimator_run() {
    let out = out_dir("report-switching6");
    run("switching6-static.toml", &out, &["--steps", "20"]);
    let started = std::time::Instant::now();
    let output = swarm(&["report", out.to_str().unwrap()]).output().expect("swarm starts");
    let took = started.elapsed();
    assert!(
        output.status.success(),
        "swarm report failed: {}\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    eprintln!("swarm report took {:.3} s", took.as_secs_f64());
    let dir = out.join("report");

    // Legends: one entry per series. Error and entropy: one per estimator
    // (the mean over agents) and CF, and in *_agents.svg every agent's
    // estimator and CF; bytes: one per estimator; CB: max and mean per
    // estimator and the bound.
    let per_estimator: Vec<String> = ESTIMATORS.iter().map(|e| e.to_string()).chain(["CF".to_owned()]).collect();
    for (file, title, y) in
        [("error.svg", "MAP estimate error", "MAP error [m]"), ("entropy.svg", "Entropy of each PDF", "entropy [nats]")]
    {
        let t = check_svg(&dir, file, title, ["step", y], &per_estimator);
        let legend_like = t.iter().filter(|s| per_estimator.contains(s)).count();
        assert_eq!(legend_like, per_estimator.len(), "{file}: {t:?}");
    }
    let per_agent: Vec<String> =
        ESTIMATORS.iter().flat_map(|e| (0..AGENTS).map(move |a| format!("{e} {a}"))).chain(["CF".to_owned()]).collect();
    assert_eq!(per_agent.len(), AGENTS * ESTIMATORS.len() + 1);
    for (file, title, y) in [
        ("error_agents.svg", "MAP estimate error per agent", "MAP error [m]"),
        ("entropy_agents.svg", "Entropy of each PDF per agent", "entropy [nats]"),
    ] {
        let t = check_svg(&dir, file, title, ["step", y], &per_agent);
        let legend_like =
            t.iter().filter(|s| *s == "CF" || ESTIMATORS.iter().any(|e| s.starts_with(&format!("{e} ")))).count();
        assert_eq!(legend_like, per_agent.len(), "{file}: {t:?}");
    }
    let estimators: Vec<String> = ESTIMATORS.iter().map(|e| e.to_string()).collect();
    check_svg(&dir, "bytes.svg", "Bytes sent per link per step", ["step", "bytes per link [B]"], &estimators);

    let summary = json(&out.join("summary.json"));
    let t_u = summary["topology"]["interval_bound_t_u"].as_u64().expect("switching fig3.12 has a T_u");
    let bound = 2 * AGENTS as u64 * (AGENTS as u64 - 1) * t_u;
    let mut cb: Vec<String> = ESTIMATORS.iter().flat_map(|e| [format!("{e} max"), format!("{e} mean")]).collect();
    cb.push(format!("2N(N-1)T_u = {bound}"));
    check_svg(&dir, "cb_size.svg", "Communication buffer size", ["step", "CB size [pairs]"], &cb);

    // The raster labels every directed link that was ever up.
    let links: std::collections::BTreeSet<String> =
        topology(&out).iter().map(|r| format!("{}->{}", r.from, r.to)).collect();
    let links: Vec<String> = links.into_iter().collect();
    check_svg(&dir, "topology.svg", "Links up at each step", ["step", "directed link (from->to)"], &links);

    // PDFs: by default every step with a PDF of agent 0. With --steps 20
    // the scenario's pdf_steps [1, 10, 25, 50] leave 1 and 10.
    for k in [1, 10] {
        let t = check_svg(
            &dir,
            &format!("pdf_a0_k{k}.svg"),
            &format!("Agent 0's PDF at step {k}"),
            ["x [m]", "y [m]"],
            &[],
        );
        for panel in ESTIMATORS.iter().map(|e| format!("{e}, agent 0 (max ")).chain(["CF (max ".to_owned()]) {
            assert!(t.iter().any(|s| s.starts_with(&panel)), "pdf_a0_k{k}.svg: no panel {panel:?}");
        }
        assert!(t.iter().any(|s| s == "truth"), "pdf_a0_k{k}.svg: no truth in the legend");
    }
    assert!(!dir.join("pdf_a0_k25.svg").exists());
    // No planned robots: no planning figures or section.
    for file in ["trajectories.svg", "trace_p.svg", "clearance.svg"] {
        assert!(!dir.join(file).exists(), "{file} for a run without planned robots");
    }

    // summary.md: a row per estimator, agreeing with summary.json.
    let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    for est in ESTIMATORS.iter().chain(&["cf"]) {
        let row = md
            .lines()
            .find(|l| l.starts_with(&format!("| {est} |")))
            .unwrap_or_else(|| panic!("summary.md has no row for {est}:\n{md}"));
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        let s = &summary["estimators"][est];
        let close = |cell: &str, want: f64, tol: f64| {
            let got: f64 = cell.parse().unwrap_or_else(|_| panic!("{est}: `{cell}` in {row}"));
            assert!((got - want).abs() <= tol, "{est}: {got} vs summary.json {want} in {row}");
        };
        close(cells[2], s["final_mean_error"].as_f64().unwrap(), 5e-4);
        close(cells[4], s["final_mean_entropy"].as_f64().unwrap(), 5e-4);
        if *est != "cf" {
            close(cells[6], s["mean_bytes_per_link_per_step"].as_f64().unwrap(), 0.05);
            close(cells[7], s["peak_cb_pairs"].as_f64().unwrap(), 0.0);
        }
    }
    for fact in
        ["switching6-static", "| steps | 20 completed of 20 |", "| agents lost | none |", &format!("| T_u | {t_u} ")]
    {
        assert!(md.contains(fact), "summary.md lacks {fact:?}:\n{md}");
    }
    assert!(!md.contains("## Planning"), "{md}");
    check_figures_have_data_and_pngs(&dir);
}

/// Every SVG figure draws something (a curve, a raster, bars), heatmaps
/// are embedded pictures rather than a rectangle per cell, and each has a
/// PNG beside it that decodes to an image of the SVG's size.
fn check_figures_have_data_and_pngs(dir: &Path) {
    let mut svgs = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("svg") {
            continue;
        }
        svgs += 1;
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let svg = std::fs::read_to_string(&path).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let curves = doc.descendants().filter(|n| n.has_tag_name("polyline")).filter(|n| n.attribute("points").is_some_and(|p| p.split_whitespace().count() >= 2)).count();
        let images = doc.descendants().filter(|n| n.has_tag_name("image")).count();
        let rects = doc.descendants().filter(|n| n.has_tag_name("rect")).count();
        if name.starts_with("pdf_") {
            assert!(images >= 2, "{name}: the heatmaps are embedded pictures");
            assert!(rects < 300, "{name}: {rects} rectangles, not a raster");
            assert!(svg.len() < 400_000, "{name}: {} bytes", svg.len());
        } else if name == "topology.svg" {
            assert!(rects > 1, "{name}: no bars");
        } else {
            assert!(curves > 0, "{name}: no curve drawn");
        }
        let root = doc.root_element();
        let (w, h): (u32, u32) = (root.attribute("width").unwrap().parse().unwrap(), root.attribute("height").unwrap().parse().unwrap());
        let png = path.with_extension("png");
        let file = std::fs::File::open(&png).unwrap_or_else(|e| panic!("{}: {e}", png.display()));
        let mut reader = png::Decoder::new(std::io::BufReader::new(file)).read_info().unwrap_or_else(|e| panic!("{}: {e}", png.display()));
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap_or_else(|e| panic!("{}: {e}", png.display()));
        assert_eq!((info.width, info.height), (w, h), "{}", png.display());
        // Not a blank page: more than a handful of colours.
        let colours: std::collections::BTreeSet<&[u8]> = buf[..info.buffer_size()].chunks(3).collect();
        assert!(colours.len() > 4, "{}: {} colours", png.display(), colours.len());
    }
    assert!(svgs >= 5, "{svgs} figures");
}

#[test]
fn report_marks_events_and_leaves_out_what_has_no_data() {
    // Scheduled link-down, partition and kill: marked on the curves.
    let out = out_dir("report-scheduled");
    run_cfg(&repo().join("tests/e2e/configs/scheduled-ring6.toml"), &out, &["--steps", "25"]);
    let output = swarm(&["report", out.to_str().unwrap()]).output().unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let t = texts(&out.join("report/error.svg"));
    for label in ["link-down", "partition", "kill"] {
        assert!(t.iter().any(|s| s.starts_with(label)), "error.svg: no {label} mark in {t:?}");
    }
    check_figures_have_data_and_pngs(&out.join("report"));

    // One robot: no links, so no bytes or topology figure (and no empty one).
    let solo = out_dir("report-solo");
    run_cfg(&repo().join("tests/e2e/configs/solo.toml"), &solo, &[]);
    let output = swarm(&["report", solo.to_str().unwrap()]).output().unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let dir = solo.join("report");
    for file in ["bytes.svg", "bytes.png", "topology.svg", "topology.png"] {
        assert!(!dir.join(file).exists(), "{file} drawn for one robot");
    }
    let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    assert!(md.contains("`bytes.svg`: no agent had a link up") && md.contains("`topology.svg`"), "{md}");
    check_figures_have_data_and_pngs(&dir);
}

fn run_cfg(cfg: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec!["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let output = swarm(&args).output().unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// The planning row of `robot` in summary.md, checked against
/// summary.json's `planning.agents`.
fn check_planning_row(md: &str, summary: &serde_json::Value, robot: u64, planner: &str) {
    let row = md
        .lines()
        .find(|l| l.starts_with(&format!("| {robot} | {planner} |")))
        .unwrap_or_else(|| panic!("summary.md has no planning row for robot {robot}:\n{md}"));
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    let agents = summary["planning"]["agents"].as_array().expect("summary.json has planning.agents");
    let s = agents.iter().find(|a| a["agent"] == robot).expect("robot in planning.agents");
    let step = |v: &serde_json::Value| v.as_u64().map_or("never".to_owned(), |v| v.to_string());
    assert_eq!(cells[3], step(&s["first_detection"]), "{row}");
    assert_eq!(cells[4], step(&s["localised_at"]), "{row}");
    assert_eq!(cells[7], s["solve_us_median"].to_string(), "{row}");
    assert_eq!(cells[8], s["solve_us_p99"].to_string(), "{row}");
    assert_eq!(cells[9], s["fallbacks"].to_string(), "{row}");
    match s["min_clearance"].as_f64() {
        Some(c) => assert!((cells[6].parse::<f64>().unwrap() - c).abs() <= 5e-4, "{row}"),
        None => assert_eq!(cells[6], "-", "{row}"),
    }
}

#[test]
fn report_draws_the_planning_figures_of_a_tracking_run() {
    let out = out_dir("report-track-fov");
    run("track-fov.toml", &out, &["--steps", "30"]);
    let output = swarm(&["report", out.to_str().unwrap(), "--plan-steps", "1,10,30"]).output().unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let dir = out.join("report");
    let legend = strings(&["robot 0", "target 0", "sensing domain", "planned path"]);
    let t = check_svg(&dir, "trajectories.svg", "Trajectories: track-fov", ["x [m]", "y [m]"], &legend);
    for k in ["k=1", "k=10", "k=30"] {
        assert!(t.iter().any(|s| s == k), "trajectories.svg: no {k} in {t:?}");
    }
    assert!(!t.iter().any(|s| s == "obstacle"), "no obstacles in track-fov: {t:?}");
    // One robot: its single line needs no legend.
    check_svg(&dir, "trace_p.svg", "Trace of the Kalman covariance", ["step", "tr(P) [m^2]"], &[]);
    assert!(!dir.join("clearance.svg").exists(), "no obstacles, no clearance");
    let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    assert!(md.contains("## Planning"), "{md}");
    check_planning_row(&md, &json(&out.join("summary.json")), 0, "tracking");

    let output = swarm(&["report", out.to_str().unwrap(), "--plan-steps", "31"]).output().unwrap();
    assert!(!output.status.success());
    let err = String::from_utf8_lossy(&output.stderr);
    assert!(err.contains("no plan at step 31"), "{err}");
}

#[test]
fn report_draws_obstacles_and_clearance_of_a_search_run() {
    let out = out_dir("report-search-one-region");
    run("search-one-region.toml", &out, &["--steps", "30"]);
    let output = swarm(&["report", out.to_str().unwrap()]).output().unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let dir = out.join("report");
    let legend =
        strings(&["robot 0", "target 0", "obstacle", "obstacle path", "sensing domain", "planned path"]);
    let t = check_svg(&dir, "trajectories.svg", "Trajectories: search-one-region", ["x [m]", "y [m]"], &legend);
    // Four evenly spaced steps by default: 1, 11, 20, 30.
    for k in ["k=1", "k=11", "k=20", "k=30"] {
        assert!(t.iter().any(|s| s == k), "trajectories.svg: no {k} in {t:?}");
    }
    let legend = strings(&["robot 0", "safe distance"]);
    check_svg(&dir, "clearance.svg", "Distance to the nearest obstacle", ["step", "clearance [m]"], &legend);
    assert!(!dir.join("trace_p.svg").exists(), "the search planner has no Kalman filter");
    let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    check_planning_row(&md, &json(&out.join("summary.json")), 0, "search");
}

#[test]
fn report_refuses_a_step_without_pdfs_and_a_folder_without_a_record() {
    let out = out_dir("report-refusals");
    std::fs::create_dir_all(&out).unwrap();
    let output = swarm(&["report", out.to_str().unwrap()]).output().unwrap();
    assert!(!output.status.success());
    let err = String::from_utf8_lossy(&output.stderr);
    assert!(err.contains("not a run record"), "{err}");

    run("switching6-static.toml", &out.join("trial-000"), &["--steps", "3"]);
    let output = swarm(&["report", out.to_str().unwrap(), "--steps", "2"]).output().unwrap();
    assert!(!output.status.success());
    let err = String::from_utf8_lossy(&output.stderr);
    assert!(err.contains("no PDF of agent 0 at step 2"), "{err}");

    // Two trials: averaged, PDFs of the first, for the agent asked for.
    run("switching6-static.toml", &out.join("trial-001"), &["--steps", "3", "--seed", "2"]);
    let output = swarm(&["report", out.to_str().unwrap(), "--agent", "3", "--steps", "1"]).output().unwrap();
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let dir = out.join("report");
    assert!(dir.join("pdf_a3_k1.svg").exists());
    let t = texts(&dir.join("error.svg"));
    assert!(t.iter().any(|s| s.contains("mean of 2 trials")), "{t:?}");
    let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    assert!(md.contains("| trials | 2 (seeds 1, 2) |"), "{md}");
}
