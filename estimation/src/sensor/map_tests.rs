//! The row-wise map against the per-cell oracle, for every model, with and
//! without a domain, over random poses and readings.

use proptest::prelude::*;
use protocol::sensor::{Reading, SensorDomain, SensorModel, SensorSpec};
use protocol::{GridSpec, Pose, Vec2};

use super::{add_log_likelihood, LikelihoodRows};
use crate::filter::Grid;
use crate::sensor::{log_likelihood, wrap_angle};

fn grid() -> Grid {
    // Non-square cells, off the origin.
    Grid::new(GridSpec { x_min: -3.0, x_max: 27.0, y_min: 1.0, y_max: 21.0, nx: 37, ny: 23 })
        .expect("valid grid")
}

fn model() -> impl Strategy<Value = SensorModel> {
    prop_oneof![
        (0.05..3.0).prop_map(|sigma| SensorModel::Range { sigma }),
        (0.01..1.0).prop_map(|sigma| SensorModel::Bearing { sigma }),
        (0.1..4.0, -0.5..0.5, 0.1..4.0).prop_map(|(a, b, c): (f64, f64, f64)| {
            let off = b * (a * c).sqrt(); // |correlation| <= 0.5
            SensorModel::RangeBearing { cov: [a, off, off, c] }
        }),
        (0.1..4.0, 0.1..4.0)
            .prop_map(|(a, c)| SensorModel::LinearFov { cov: [a, 0.3, 0.3, c + 0.1] }),
        (1.0..30.0, 0.2..1.0)
            .prop_map(|(s, peak)| SensorModel::Binary { det_cov: [s, 0.0, 0.0, 2.0 * s], peak }),
    ]
}

fn domain() -> impl Strategy<Value = SensorDomain> {
    (prop::option::of(1.0..15.0), prop::option::of(0.3..6.0), 0.05..1.0)
        .prop_map(|(max_range, fov, p_detect)| SensorDomain { max_range, fov, p_detect })
}

fn reading(model: SensorModel) -> impl Strategy<Value = Reading> {
    let scalar = match model {
        SensorModel::Range { .. } => (0.0..40.0).boxed(),
        SensorModel::Bearing { .. } => (-10.0..10.0).boxed(), // not wrapped on purpose
        SensorModel::Binary { .. } => Just(1.0).boxed(),
        _ => (-1.0..1.0).boxed(),
    };
    let planar = (-5.0..30.0, -5.0..25.0).prop_map(|(x, y)| Reading::Planar(Vec2::new(x, y)));
    match model {
        SensorModel::RangeBearing { .. } | SensorModel::LinearFov { .. } => {
            prop_oneof![9 => planar, 1 => Just(Reading::Miss)].boxed()
        }
        _ => prop_oneof![9 => scalar.prop_map(Reading::Scalar), 1 => Just(Reading::Miss)].boxed(),
    }
}

fn case() -> impl Strategy<Value = (SensorSpec, Pose, Reading)> {
    (model(), domain(), -5.0..30.0, 0.0..22.0, -4.0..4.0).prop_flat_map(
        |(model, domain, x, y, theta)| {
            let spec = SensorSpec { model, domain };
            (Just(spec), Just(Pose { x, y, theta }), reading(model))
        },
    )
}

/// Whether `x` is within a rounding error of the edge of `spec`'s domain,
/// where the two computations may disagree by design.
fn on_the_edge(spec: &SensorSpec, pose: Pose, x: Vec2) -> bool {
    let (dx, dy) = (x.x - pose.x, x.y - pose.y);
    let near_range = spec.domain.max_range.is_some_and(|r| (dx.hypot(dy) - r).abs() < 1e-9);
    let near_fov = spec
        .domain
        .fov
        .is_some_and(|f| (wrap_angle(dy.atan2(dx) - pose.theta).abs() - 0.5 * f).abs() < 1e-9);
    near_range || near_fov
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn the_map_is_the_per_cell_log_likelihood((spec, pose, reading) in case()) {
        let g = grid();
        let mut map = vec![0.0; g.cells()];
        add_log_likelihood(&mut map, &g, &spec, pose, &reading);
        for (cell, (&got, &x)) in map.iter().zip(g.centers()).enumerate() {
            if on_the_edge(&spec, pose, x) {
                continue;
            }
            let want = log_likelihood(&spec, pose, &reading, x);
            if want == f64::NEG_INFINITY && got < -700.0 {
                continue; // impossible, or (binary) negligible with its size said
            }
            // ln-likelihoods reach -1e5 with a sharp sensor far away: relative
            // there, absolute near 0 (the posterior's relative error).
            let tol = 1e-12 * want.abs().max(1.0);
            prop_assert!((got - want).abs() <= tol, "cell {}: {} vs oracle {}", cell, got, want);
        }
    }

    /// Any part of a row, asked for in any order, is the whole row's
    /// values there, bit for bit: the cut maps of the filters are the
    /// whole maps where they are made.
    #[test]
    fn a_part_of_a_row_is_that_part_of_the_whole_row(
        (spec, pose, reading) in case(),
        parts in prop::collection::vec((0usize..23, 0usize..37, 0usize..38), 1..30),
    ) {
        let g = grid();
        let mut whole = vec![0.0; g.cells()];
        add_log_likelihood(&mut whole, &g, &spec, pose, &reading);
        let mut rows = LikelihoodRows::new(&g, &spec, pose, &reading);
        for (iy, a, b) in parts {
            let cols = a.min(b)..a.max(b).min(g.nx());
            let got: Vec<u64> = rows.row(iy, cols.clone()).iter().map(|v| v.to_bits()).collect();
            let want: Vec<u64> =
                whole[iy * g.nx()..][cols].iter().map(|v| v.to_bits()).collect();
            prop_assert_eq!(got, want, "row {}", iy);
        }
    }
}

#[test]
fn a_reading_of_the_wrong_shape_or_a_bad_spec_is_impossible_everywhere() {
    let g = grid();
    let range =
        SensorSpec { model: SensorModel::Range { sigma: 1.0 }, domain: SensorDomain::default() };
    let mut map = vec![0.0; g.cells()];
    add_log_likelihood(
        &mut map,
        &g,
        &range,
        Pose::default(),
        &Reading::Planar(Vec2::new(1.0, 1.0)),
    );
    assert!(map.iter().all(|&l| l == f64::NEG_INFINITY));
    let bad =
        SensorSpec { model: SensorModel::Range { sigma: -1.0 }, domain: SensorDomain::default() };
    let mut map = vec![0.0; g.cells()];
    add_log_likelihood(&mut map, &g, &bad, Pose::default(), &Reading::Scalar(2.0));
    assert!(map.iter().all(|&l| l == f64::NEG_INFINITY));
}

#[test]
fn maps_add_up() {
    let g = grid();
    let spec =
        SensorSpec { model: SensorModel::Bearing { sigma: 0.3 }, domain: SensorDomain::default() };
    let pose = Pose { x: 2.0, y: 3.0, theta: 0.0 };
    let (mut one, mut two) = (vec![0.5; g.cells()], vec![0.5; g.cells()]);
    add_log_likelihood(&mut one, &g, &spec, pose, &Reading::Scalar(0.4));
    add_log_likelihood(&mut two, &g, &spec, pose, &Reading::Scalar(0.4));
    add_log_likelihood(&mut two, &g, &spec, pose, &Reading::Scalar(0.4));
    for ((a, b), x) in one.iter().zip(&two).zip(g.centers()) {
        let l = log_likelihood(&spec, pose, &Reading::Scalar(0.4), *x);
        assert!((a - 0.5 - l).abs() < 1e-12 && (b - 0.5 - 2.0 * l).abs() < 1e-11);
    }
}
