//! Unit tests of LIFO-DBF on small hand-made swarms.
use super::*;
use protocol::agent_to_agent::TargetReading;
use protocol::sensor::{Reading, SensorDomain, SensorModel};
use protocol::{GridSpec, Pose, Vec2};

fn grid() -> Grid {
    Grid::new(GridSpec { x_min: 0.0, x_max: 20.0, y_min: 0.0, y_max: 20.0, nx: 20, ny: 20 })
        .expect("valid grid")
}

fn range(sigma: f64, max_range: Option<f64>) -> SensorSpec {
    SensorSpec {
        model: SensorModel::Range { sigma },
        domain: SensorDomain { max_range, fov: None, p_detect: 1.0 },
    }
}

fn pair(agent: AgentId, step: Step, at: (f64, f64), readings: &[(TargetId, Reading)]) -> Pair {
    Pair {
        agent,
        step,
        pose: Pose { x: at.0, y: at.1, theta: 0.0 },
        readings: readings
            .iter()
            .map(|&(target, reading)| TargetReading { target, reading })
            .collect(),
    }
}

const MOVING: TargetModel = TargetModel { drift: Vec2::new(0.5, 0.0), sigma: 0.4 };

#[test]
fn counts_overwritten_and_late_pairs() {
    // Robot 0 of 3 hears nothing for six steps, so its stored PDF is
    // forced along to k - N = 3; then stale news arrives.
    let sensors = vec![range(1.0, None); 3];
    let mut f = LifoDbf::new(0, grid(), sensors, vec![MOVING]).expect("valid");
    for k in 1..=6 {
        f.step(k, pair(0, k, (1.0, 1.0), &[]), &[]).expect("runs");
    }
    assert_eq!(f.stored_time(), 3);
    let cb = [pair(1, 2, (5.0, 5.0), &[]), pair(2, 5, (9.0, 9.0), &[])];
    let out = f.step(7, pair(0, 7, (1.0, 1.0), &[]), &[&cb]).expect("runs");
    assert_eq!(out.fresh_pairs, 3);
    // Robot 1: its step 1 was overwritten on the way, step 2 came after
    // the stored time had passed it. Robot 2: steps 1-4 overwritten.
    assert_eq!(f.losses(), Losses { overwritten: 1 + 4, late: 1 });
    assert_eq!(f.stored_time(), 4);
    let cb = [pair(1, 6, (5.0, 5.0), &[])];
    f.step(8, pair(0, 8, (1.0, 1.0), &[]), &[&cb]).expect("runs");
    assert_eq!(f.losses(), Losses { overwritten: 5 + 3, late: 1 });
    assert_eq!(f.lost_pairs(), 9);
}

#[test]
fn static_targets_lose_nothing_to_lateness() {
    let sensors = vec![range(1.0, None); 3];
    let mut f = LifoDbf::new(0, grid(), sensors, vec![TargetModel::STATIC]).expect("valid");
    for k in 1..=6 {
        f.step(k, pair(0, k, (1.0, 1.0), &[]), &[]).expect("runs");
    }
    let cb = [pair(1, 1, (5.0, 5.0), &[(0, Reading::Scalar(3.0))])];
    f.step(7, pair(0, 7, (1.0, 1.0), &[]), &[&cb]).expect("runs");
    assert_eq!(f.losses(), Losses::default());
    let p = f.posterior(0).expect("one target");
    assert!(
        p.as_slice().iter().any(|&m| (m - p.as_slice()[0]).abs() > 1e-6),
        "reading was fused"
    );
}

#[test]
fn each_target_uses_only_its_readings() {
    let sensors = vec![range(1.5, None), range(0.8, None)];
    let models = vec![TargetModel::STATIC, MOVING, TargetModel::STATIC];
    let mut all = LifoDbf::new(0, grid(), sensors.clone(), models.clone()).expect("valid");
    let mut only_first =
        LifoDbf::new(0, grid(), sensors, vec![TargetModel::STATIC]).expect("valid");
    let mut peer_cb: Vec<Pair> = Vec::new();
    for k in 1..=5 {
        let z = f64::from(k);
        let own_readings = [(0, Reading::Scalar(4.0 + z)), (1, Reading::Scalar(9.0 - z))];
        let own = pair(0, k, (2.0 + z, 3.0), &own_readings);
        let own_first = pair(0, k, (2.0 + z, 3.0), &own_readings[..1]);
        let peer_first: Vec<Pair> = peer_cb
            .iter()
            .map(|p| Pair { readings: p.readings[..1].to_vec(), ..p.clone() })
            .collect();
        all.step(k, own, &[&peer_cb]).expect("runs");
        only_first.step(k, own_first, &[&peer_first]).expect("runs");
        peer_cb = vec![pair(
            1,
            k,
            (15.0, 12.0 - z),
            &[(0, Reading::Scalar(7.0)), (1, Reading::Scalar(5.0))],
        )];
    }
    assert_eq!(all.posterior(0), only_first.posterior(0));
    assert_ne!(all.posterior(1), all.posterior(0));
    assert_eq!(all.posteriors().count(), 3);
    // Nobody read target 2: it keeps its prior.
    assert_eq!(all.posterior(2), Some(&Pdf::uniform(&grid())));
}

#[test]
fn divergence_is_flagged_and_the_pdf_kept() {
    // Two sensors that see only 1 m around robots 18 m apart both
    // detect at the same step: no cell explains both.
    let sensors = vec![range(0.5, Some(1.0)), range(0.5, Some(1.0))];
    let mut f = LifoDbf::new(0, grid(), sensors, vec![TargetModel::STATIC]).expect("valid");
    f.step(1, pair(0, 1, (1.0, 1.0), &[]), &[]).expect("runs");
    let before = f.posterior(0).cloned();
    let cb = [pair(1, 1, (19.0, 19.0), &[(0, Reading::Scalar(0.5))])];
    let out =
        f.step(2, pair(0, 2, (1.0, 1.0), &[(0, Reading::Scalar(0.5))]), &[&cb]).expect("runs");
    assert_eq!(out.diverged, vec![true]);
    assert_eq!(f.posterior(0).cloned(), before);
    assert!(f.posterior(0).is_some_and(|p| p.as_slice().iter().all(|m| m.is_finite())));
}

#[test]
fn refuses_bad_steps_and_bad_buffers() {
    let sensors = vec![range(1.0, None); 2];
    let mut f = LifoDbf::new(1, grid(), sensors, vec![TargetModel::STATIC]).expect("valid");
    assert!(matches!(
        f.step(1, pair(0, 1, (0.0, 0.0), &[]), &[]),
        Err(StepError::OwnPair { .. })
    ));
    assert!(matches!(
        f.step(1, pair(1, 2, (0.0, 0.0), &[]), &[]),
        Err(StepError::OwnPair { .. })
    ));
    f.step(2, pair(1, 2, (0.0, 0.0), &[]), &[]).expect("steps may skip");
    assert_eq!(
        f.step(2, pair(1, 2, (0.0, 0.0), &[]), &[]),
        Err(StepError::NotIncreasing { step: 2, last: 2 })
    );
    let from_future = [pair(0, 3, (0.0, 0.0), &[])];
    let unknown = [pair(5, 1, (0.0, 0.0), &[])];
    let fine = [pair(0, 2, (0.0, 0.0), &[(0, Reading::Planar(Vec2::new(1.0, 1.0)))])];
    let out =
        f.step(3, pair(1, 3, (0.0, 0.0), &[]), &[&from_future, &unknown, &fine]).expect("runs");
    assert_eq!(out.rejected_buffers, 2);
    assert_eq!(f.buffer().len(), 2);
    assert_eq!(f.rejected_readings(), 1, "a planar reading from a range sensor");
}

#[test]
fn refuses_bad_construction() {
    let g = grid();
    assert_eq!(LifoDbf::new(0, g.clone(), vec![], vec![]).err(), Some(BuildError::NoAgents));
    assert!(matches!(
        LifoDbf::new(2, g.clone(), vec![range(1.0, None); 2], vec![]),
        Err(BuildError::OwnOutOfRange { own: 2, n: 2 })
    ));
    assert!(matches!(
        LifoDbf::new(0, g.clone(), vec![range(0.0, None)], vec![]),
        Err(BuildError::Sensor { agent: 0, .. })
    ));
    let bad_model = TargetModel { drift: Vec2::new(0.0, 0.0), sigma: -1.0 };
    assert!(matches!(
        LifoDbf::new(0, g.clone(), vec![range(1.0, None)], vec![bad_model]),
        Err(BuildError::Target { target: 0, .. })
    ));
    let mut f = LifoDbf::new(0, g, vec![range(1.0, None)], vec![MOVING]).expect("valid");
    assert!(matches!(f.set_prior(0, vec![0.0; 400]), Err(BuildError::Prior { .. })));
    assert_eq!(f.set_prior(1, vec![1.0; 400]), Err(BuildError::NoSuchTarget(1)));
    f.set_prior(0, vec![1.0; 400]).expect("valid prior");
    f.step(1, pair(0, 1, (0.0, 0.0), &[]), &[]).expect("runs");
    assert_eq!(f.set_prior(0, vec![1.0; 400]), Err(BuildError::AlreadyRunning(1)));
}
