use super::*;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};

fn truth() -> Gmm {
    Gmm {
        components: vec![
            Component { weight: 0.3, mean: Vector2::new(-5.0, 0.0), cov: Matrix2::new(1.0, 0.3, 0.3, 0.5) },
            Component { weight: 0.7, mean: Vector2::new(4.0, 3.0), cov: Matrix2::new(2.0, -0.5, -0.5, 1.0) },
        ],
    }
}

fn sample(g: &Gmm, n: usize, rng: &mut StdRng) -> Vec<(Vector2<f64>, f64)> {
    (0..n)
        .map(|_| {
            let u: f64 = rng.random();
            let mut acc = 0.0;
            let c = g.components.iter().find(|c| {
                acc += c.weight;
                u < acc
            });
            let c = c.unwrap_or(&g.components[g.components.len() - 1]);
            let l = c.cov.cholesky().unwrap().l();
            let z = Vector2::new(StandardNormal.sample(rng), StandardNormal.sample(rng));
            (c.mean + l * z, 1.0)
        })
        .collect()
}

#[test]
fn recovers_a_known_mixture() {
    let mut rng = StdRng::seed_from_u64(3);
    let pts = sample(&truth(), 4000, &mut rng);
    let g = fit(&pts, 2, &FitOptions::default()).unwrap();
    assert_eq!(g.components.len(), 2);
    for t in &truth().components {
        let c = g.components.iter().min_by(|a, b| {
            (a.mean - t.mean).norm().partial_cmp(&(b.mean - t.mean).norm()).unwrap()
        });
        let c = c.unwrap();
        // Tolerances about 4 standard errors at 1200-2800 samples.
        assert!((c.weight - t.weight).abs() < 0.03, "{c:?} vs {t:?}");
        assert!((c.mean - t.mean).norm() < 0.15, "{c:?} vs {t:?}");
        assert!((c.cov - t.cov).norm() < 0.25, "{c:?} vs {t:?}");
    }
    let auto = fit_auto(&pts, 4).unwrap();
    assert_eq!(auto.components.len(), 2, "BIC picks the true count");
}

#[test]
fn degenerate_inputs_give_errors_or_finite_fits() {
    let opts = FitOptions::default();
    let one = [(Vector2::new(1.0, 2.0), 1.0)];
    let g = fit(&one, 3, &opts).unwrap();
    assert_eq!(g.components.len(), 1);
    assert_eq!(g.components[0].mean, Vector2::new(1.0, 2.0));
    assert!(g.components[0].cov.determinant() > 0.0);
    // All mass in one grid cell among many empty ones.
    let mut grid: Vec<_> = (0..100).map(|i| (Vector2::new((i % 10) as f64, (i / 10) as f64), 0.0)).collect();
    grid[42].1 = 1.0;
    let g = fit_auto(&grid, 4).unwrap();
    assert!(g.components.iter().all(|c| c.mean.iter().chain(c.cov.iter()).all(|v| v.is_finite())));
    assert!((g.components[0].mean - Vector2::new(2.0, 4.0)).norm() < 1e-9);
    // Two identical points, asked for two components.
    let twin = [(Vector2::new(0.0, 0.0), 0.5), (Vector2::new(0.0, 0.0), 0.5)];
    let g = fit(&twin, 2, &opts).unwrap();
    assert!(g.components.iter().all(|c| c.cov.determinant() > 0.0 && c.weight.is_finite()));
    assert!((g.components.iter().map(|c| c.weight).sum::<f64>() - 1.0).abs() < 1e-12);
    assert_eq!(fit(&grid[..10], 2, &opts), Err(FitError::NoMass));
    assert_eq!(fit(&[], 2, &opts), Err(FitError::NoMass));
    assert_eq!(fit(&[(Vector2::new(f64::NAN, 0.0), 1.0)], 1, &opts), Err(FitError::NonFinite));
    assert_eq!(fit(&one, 0, &opts), Err(FitError::ZeroComponents));
}
