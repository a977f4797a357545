use super::*;
use crate::links::topology;

const N: usize = 6;

fn ctl(actions: &[Action]) -> LinkControl {
    let mut c = LinkControl::new(N, 1);
    for a in actions {
        c.apply(a, N).unwrap_or_else(|e| panic!("{a:?}: {e}"));
    }
    c
}

fn down(a: AgentId, b: AgentId, oneway: bool) -> Action {
    Action::LinkDown { a, b, oneway }
}

fn up(a: AgentId, b: AgentId, oneway: bool) -> Action {
    Action::LinkUp { a, b, oneway }
}

fn ring() -> LinkSet {
    topology::ring(N)
}

#[test]
fn nothing_applied_is_the_base() {
    let c = LinkControl::new(N, 1);
    assert!(c.is_clear());
    assert_eq!(c.effective(&ring(), 3), ring());
}

#[test]
fn link_down_both_ways_or_one() {
    let e = ctl(&[down(1, 2, false)]).effective(&ring(), 1);
    assert!(!e.is_up(1, 2) && !e.is_up(2, 1));
    assert_eq!(e.len(), ring().len() - 2);
    let e = ctl(&[down(1, 2, true)]).effective(&ring(), 1);
    assert!(!e.is_up(1, 2) && e.is_up(2, 1));
}

#[test]
fn link_up_adds_a_missing_link_or_releases_a_downed_one() {
    // 0-3 is not in the ring: link-up adds it.
    let e = ctl(&[up(0, 3, false)]).effective(&ring(), 1);
    assert!(e.is_up(0, 3) && e.is_up(3, 0));
    let e = ctl(&[up(0, 3, true)]).effective(&ring(), 1);
    assert!(e.is_up(0, 3) && !e.is_up(3, 0));
    // Down then up: back to the base, not forced up.
    let c = ctl(&[down(1, 2, false), up(1, 2, false)]);
    assert!(c.is_clear());
    assert_eq!(c.effective(&ring(), 1), ring());
    assert!(!c.effective(&LinkSet::new(N), 1).is_up(1, 2), "the base decides again");
    // Up then down: down.
    assert!(!ctl(&[up(0, 3, false), down(0, 3, false)]).effective(&ring(), 1).is_up(0, 3));
    // A oneway up releases only that direction.
    let e = ctl(&[down(1, 2, false), up(1, 2, true)]).effective(&ring(), 1);
    assert!(e.is_up(1, 2) && !e.is_up(2, 1));
}

#[test]
fn isolate_cuts_every_link_of_the_robot() {
    let e =
        ctl(&[Action::Isolate { agent: 0 }, up(0, 3, false)]).effective(&topology::complete(N), 1);
    assert!(
        e.in_neighbours(0).is_empty() && e.out_neighbours(0).is_empty(),
        "isolation beats link-up"
    );
    assert_eq!(e.len(), 5 * 4);
}

#[test]
fn partition_keeps_links_inside_groups() {
    let groups = vec![vec![0, 1, 2], vec![3, 4]];
    let e = ctl(&[Action::Partition { groups }]).effective(&topology::complete(N), 1);
    assert_eq!(e.out_neighbours(0), vec![1, 2]);
    assert_eq!(e.out_neighbours(3), vec![4]);
    assert!(e.out_neighbours(5).is_empty() && e.in_neighbours(5).is_empty(), "5 is in no group");
    // A new partition replaces the old.
    let c = ctl(&[
        Action::Partition { groups: vec![vec![0], vec![1, 2, 3, 4, 5]] },
        Action::Partition { groups: vec![vec![0, 1, 2, 3, 4, 5]] },
    ]);
    assert_eq!(c.effective(&ring(), 1), ring());
}

#[test]
fn heal_clears_everything_but_loss() {
    let c = ctl(&[
        down(1, 2, false),
        up(0, 3, false),
        Action::Isolate { agent: 4 },
        Action::Partition { groups: vec![vec![0, 1], vec![2, 3, 4, 5]] },
        Action::Loss { p: 1.0, link: Some((5, 0)), oneway: true },
        Action::Heal,
    ]);
    assert!(!c.is_clear());
    let e = c.effective(&ring(), 1);
    let mut expect = ring();
    expect.remove(5, 0);
    assert_eq!(e, expect);
    let c = ctl(&[
        Action::Loss { p: 1.0, link: Some((5, 0)), oneway: true },
        Action::Loss { p: 0.0, link: Some((5, 0)), oneway: true },
    ]);
    assert!(c.is_clear(), "loss 0 on a link lifts it");
}

#[test]
fn loss_global_and_per_link() {
    let full = topology::complete(N);
    let c = ctl(&[Action::Loss { p: 0.5, link: None, oneway: false }]);
    let kept: usize = (1..=100).map(|k| c.effective(&full, k).len()).sum();
    // 3000 links kept with probability 1/2: sd ~ 27.
    assert!((1_360..=1_640).contains(&kept), "{kept}");
    assert_eq!(c.effective(&full, 7), c.effective(&full, 7), "deterministic per step");
    assert_eq!(
        ctl(&[Action::Loss { p: 1.0, link: None, oneway: false }]).effective(&full, 2).len(),
        0
    );
    let c = ctl(&[
        Action::Loss { p: 0.5, link: None, oneway: false },
        Action::Loss { p: 0.0, link: None, oneway: false },
    ]);
    assert!(c.is_clear());
    // One link, both ways.
    let c = ctl(&[Action::Loss { p: 1.0, link: Some((0, 1)), oneway: false }]);
    let e = c.effective(&full, 3);
    assert!(!e.is_up(0, 1) && !e.is_up(1, 0));
    assert_eq!(e.len(), full.len() - 2);
    // Different seeds lose different links.
    let a = LinkControl::new(N, 1);
    let mut b = LinkControl::new(N, 2);
    let mut a = a;
    let half = Action::Loss { p: 0.5, link: None, oneway: false };
    a.apply(&half, N).unwrap();
    b.apply(&half, N).unwrap();
    assert!((1..20).any(|k| a.effective(&full, k) != b.effective(&full, k)));
}

#[test]
fn refusals_name_what_is_wrong() {
    let refuse = |a: Action| {
        let mut c = LinkControl::new(N, 1);
        let e = c.apply(&a, N).unwrap_err();
        assert!(c.is_clear(), "a refused action changes nothing");
        e
    };
    assert_eq!(refuse(down(1, 6, false)), Refusal::NoSuchRobot { agent: 6, n: N });
    assert_eq!(refuse(up(3, 3, true)), Refusal::SelfLink { agent: 3 });
    assert_eq!(refuse(Action::Isolate { agent: 9 }), Refusal::NoSuchRobot { agent: 9, n: N });
    assert_eq!(refuse(Action::Kill { agent: 6 }), Refusal::NoSuchRobot { agent: 6, n: N });
    assert_eq!(refuse(Action::Restart { agent: 60 }), Refusal::NoSuchRobot { agent: 60, n: N });
    for p in [f64::NAN, -0.1, 1.5, f64::INFINITY] {
        let e = refuse(Action::Loss { p, link: None, oneway: false });
        assert!(matches!(e, Refusal::BadProbability { .. }), "{p}");
    }
    assert_eq!(
        refuse(Action::Loss { p: 0.5, link: None, oneway: true }),
        Refusal::OnewayWithoutLink
    );
    assert_eq!(
        refuse(Action::Loss { p: 0.5, link: Some((2, 2)), oneway: false }),
        Refusal::SelfLink { agent: 2 }
    );
    assert_eq!(refuse(Action::Partition { groups: vec![] }), Refusal::NoGroups);
    assert_eq!(
        refuse(Action::Partition { groups: vec![vec![0], vec![]] }),
        Refusal::EmptyGroup { group: 1 }
    );
    assert_eq!(
        refuse(Action::Partition { groups: vec![vec![0, 1], vec![2, 1]] }),
        Refusal::InTwoGroups { agent: 1, first: 0, second: 1 }
    );
    assert_eq!(
        refuse(Action::Partition { groups: vec![vec![0, 0]] }),
        Refusal::InTwoGroups { agent: 0, first: 0, second: 0 }
    );
    assert_eq!(
        refuse(Action::Partition { groups: vec![vec![0, 7]] }),
        Refusal::NoSuchRobot { agent: 7, n: N }
    );
    assert_eq!(
        Refusal::NoSuchRobot { agent: 6, n: N }.to_string(),
        "robot 6 does not exist (robots are 0 to 5)"
    );
}

#[test]
fn other_actions_are_checked_but_change_no_link() {
    for a in [
        Action::Kill { agent: 2 },
        Action::Restart { agent: 2 },
        Action::Pause,
        Action::Resume,
        Action::Status,
    ] {
        assert!(!is_link_action(&a));
        assert!(ctl(&[a]).is_clear());
    }
    assert!(is_link_action(&Action::Heal));
    assert!(is_link_action(&down(0, 1, false)));
}
