use super::*;
use crate::gmm::{gaussian, Component};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

fn random_spd(rng: &mut StdRng, lo: f64, hi: f64) -> Matrix2<f64> {
    let a: f64 = rng.random_range(0.0..std::f64::consts::PI);
    let r = Matrix2::new(a.cos(), -a.sin(), a.sin(), a.cos());
    let d = Matrix2::new(rng.random_range(lo..hi), 0.0, 0.0, rng.random_range(lo..hi));
    r * d * r.transpose()
}

fn random_case(rng: &mut StdRng, n: usize, h: usize) -> (Gmm, BinarySensor, Vec<Vector2<f64>>) {
    let raw: Vec<f64> = (0..n).map(|_| rng.random_range(0.2..1.0)).collect();
    let total: f64 = raw.iter().sum();
    let components = raw
        .iter()
        .map(|w| Component {
            weight: w / total,
            mean: Vector2::new(rng.random_range(-4.0..4.0), rng.random_range(-4.0..4.0)),
            cov: random_spd(rng, 0.3, 3.0),
        })
        .collect();
    let sensor = BinarySensor { peak: rng.random_range(0.5..0.95), cov: random_spd(rng, 0.5, 4.0) };
    let pos = (0..h).map(|_| Vector2::new(rng.random_range(-4.0..4.0), rng.random_range(-4.0..4.0))).collect();
    (Gmm { components }, sensor, pos)
}

/// Midpoint rule on a 0.04 m grid over [-20, 20]^2: every density here
/// has standard deviation below 1.8 and mean within 4 of the origin, so
/// the truncated tail is below 1e-12 and the rule is accurate to far
/// better than the 1e-6 asserted.
fn quadrature(g: &Gmm, s: &BinarySensor, pos: &[Vector2<f64>]) -> f64 {
    let step = 0.04;
    let n = (40.0 / step) as usize;
    let mut acc = 0.0;
    for i in 0..n {
        for j in 0..n {
            let x = Vector2::new(-20.0 + (i as f64 + 0.5) * step, -20.0 + (j as f64 + 0.5) * step);
            let dens: f64 = g.components.iter().map(|c| c.weight * gaussian(&x, &c.mean, &c.cov)).sum();
            if dens < 1e-16 {
                continue;
            }
            acc += dens * pos.iter().map(|p| 1.0 - s.detect(p, &x)).product::<f64>();
        }
    }
    acc * step * step
}

#[test]
fn closed_form_matches_quadrature() {
    let mut rng = StdRng::seed_from_u64(11);
    for case in 0..20 {
        let (n, h) = (1 + case % 4, 1 + case % 5);
        let (g, s, pos) = random_case(&mut rng, n, h);
        let exact = non_detection(&g, &s, &pos);
        let quad = quadrature(&g, &s, &pos);
        assert!((exact - quad).abs() < 1e-6, "case {case} (n {n}, H {h}): {exact} vs {quad}");
        assert!((0.0..=1.0).contains(&exact));
    }
}

/// 4e6 samples of a quantity in [0, 1]: standard error at most
/// 0.5 / 2000 = 2.5e-4, so 1e-3 is four standard errors.
#[test]
fn closed_form_matches_monte_carlo() {
    let mut rng = StdRng::seed_from_u64(12);
    for case in 0..6 {
        let (n, h) = (1 + case % 4, 1 + case % 5);
        let (g, s, pos) = random_case(&mut rng, n, h);
        let exact = non_detection(&g, &s, &pos);
        let mc = non_detection_monte_carlo(&g, &s, &pos, 4_000_000, &mut rng);
        assert!((exact - mc).abs() < 1e-3, "case {case} (n {n}, H {h}): {exact} vs {mc}");
    }
}

#[test]
fn simple_limits() {
    let g = Gmm { components: vec![Component { weight: 1.0, mean: Vector2::zeros(), cov: Matrix2::identity() * 1e-6 }] };
    let s = BinarySensor { peak: 0.8, cov: Matrix2::identity() };
    // A point target under the sensor: two independent misses.
    let p = non_detection(&g, &s, &[Vector2::zeros(), Vector2::zeros()]);
    assert!((p - 0.04).abs() < 1e-5, "{p}");
    assert_eq!(non_detection(&g, &s, &[]), 1.0);
    assert!((non_detection(&g, &s, &[Vector2::new(100.0, 0.0)]) - 1.0).abs() < 1e-12);
    let singular = BinarySensor { cov: Matrix2::zeros(), ..s };
    assert!(non_detection(&g, &singular, &[Vector2::zeros()]).is_nan());
    assert!(non_detection(&g, &s, &vec![Vector2::zeros(); MAX_HORIZON + 1]).is_nan());
    let p8 = non_detection(&g, &s, &[Vector2::new(0.5, 0.0); 8]);
    assert!((p8 - (1.0 - 0.8 * (-0.125f64).exp()).powi(8)).abs() < 1e-5, "horizon 8: {p8}");
}

/// The analytic gradient against central differences on random mixtures.
#[test]
fn gradient_matches_finite_differences() {
    let mut rng = StdRng::seed_from_u64(11);
    for case in 0..20 {
        let (g, s, pos) = random_case(&mut rng, 1 + case % 4, 1 + case % 6);
        let mut grad = vec![Vector2::zeros(); pos.len()];
        let v = non_detection_grad(&g, &s, &pos, &mut grad);
        assert!((v - non_detection(&g, &s, &pos)).abs() < 1e-14);
        let h = 1e-6;
        for i in 0..pos.len() {
            for k in 0..2 {
                let (mut up, mut dn) = (pos.clone(), pos.clone());
                up[i][k] += h;
                dn[i][k] -= h;
                let fd = (non_detection(&g, &s, &up) - non_detection(&g, &s, &dn)) / (2.0 * h);
                assert!((grad[i][k] - fd).abs() < 1e-7, "case {case} position {i} axis {k}: {} vs {fd}", grad[i][k]);
            }
        }
    }
}
