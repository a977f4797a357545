//! The two studies of chapter 6 as tests (each well under a minute in a
//! release build). `--nocapture` prints the figures.

use teamwork::plan::Solver;
use teamwork::robot::RobotKind;
use teamwork::study::{allocation, predictability};
use teamwork::{LayoutGen, PersonModel};

/// Over 200 seeded layouts with simulated people (noisily rational in the
/// team sense, swerving paths): the dissertation's ordering of completion
/// times (fixed > reactive > Bayesian-predictive >= oracle-predictive) and
/// of the robot's help (one-agent tasks it did that the person was not
/// heading for): fixed < reactive < both predictive robots.
#[test]
fn completion_time_falls_and_robot_help_rises_with_adaptivity() {
    let s = allocation(
        &LayoutGen::default(),
        200,
        PersonModel::default(),
        Solver::Exhaustive,
    );
    for r in &s {
        println!(
            "{:20} completion {:.2} s (se {:.2}), robot one-agent {:.2}, person {:.2}, contested {:.1}%, belief error {:.1}%, plans {:.1}, solve mean {:.0} us worst {} us",
            r.robot.name(), r.completion, r.completion_se, r.robot_one_agent, r.person_one_agent, 100.0 * r.contested_share, 100.0 * r.belief_error, r.plans, r.mean_solve_us, r.worst_solve_us
        );
    }
    let by = |k: RobotKind| s.iter().find(|r| r.robot == k).unwrap();
    let (f, r, b, o) = (
        by(RobotKind::Fixed),
        by(RobotKind::Reactive),
        by(RobotKind::BayesianPredictive),
        by(RobotKind::OraclePredictive),
    );
    assert!(
        f.completion > r.completion && r.completion > b.completion && b.completion >= o.completion
    );
    assert!(f.robot_one_agent < r.robot_one_agent);
    assert!(r.robot_one_agent < b.robot_one_agent && r.robot_one_agent < o.robot_one_agent);
    // The competition for one-agent tasks falls with adaptivity, as in the
    // dissertation's footnote 4 (18.1%, 14.6%, 8.6%, 1.5%).
    assert!(
        f.contested_share > r.contested_share
            && r.contested_share > b.contested_share
            && b.contested_share >= o.contested_share
    );
}

/// The same study with the MILP re-planning every time the robot re-plans
/// (fewer layouts: microlp takes tens of milliseconds a solve): the same
/// ordering of completion times.
#[test]
fn the_milp_robots_keep_the_ordering() {
    let s = allocation(
        &LayoutGen::default(),
        40,
        PersonModel::default(),
        Solver::Milp,
    );
    for r in &s {
        println!(
            "{:20} completion {:.2} s, plans {:.1}, solve mean {:.1} ms worst {:.1} ms",
            r.robot.name(),
            r.completion,
            r.plans,
            r.mean_solve_us / 1e3,
            r.worst_solve_us as f64 / 1e3
        );
    }
    assert!(
        s[0].completion > s[1].completion
            && s[1].completion > s[2].completion
            && s[2].completion >= s[3].completion
    );
}

/// 270 seeded TSP layouts of 5 or 6 targets: the l = 2 approximation picks
/// the exact t-predictable sequence in at least 242 (t = 1) and 263 (t = 2)
/// of them, the dissertation's counts. beta = 7 per metre in a 10 m field
/// (the dissertation does not give its beta; agreement rises with it).
#[test]
fn l_best_approximation_agrees_with_exact_t_predictability() {
    for (t, need) in [(1, 242), (2, 263)] {
        let s = predictability(270, t, 2, 7.0);
        println!(
            "t = {t}: agree {}/270, worst ratio {:.1}%, mean over disagreeing {:.1}%, mean over all {:.2}%",
            s.agree, 100.0 * s.worst_ratio, 100.0 * s.mean_ratio_disagreeing, 100.0 * s.mean_ratio_all
        );
        assert!(s.agree >= need, "t = {t}: {} < {need}", s.agree);
        assert!(s.worst_ratio > 0.85 && s.mean_ratio_disagreeing > 0.95);
    }
    // t = 0: the denominator is the same for every plan, so all agree.
    assert_eq!(predictability(270, 0, 2, 7.0).agree, 270);
}
