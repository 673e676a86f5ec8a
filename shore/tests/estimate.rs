//! The field estimates against fields known in closed form: the GP beats
//! inverse distance on a smooth field, knows where it has not looked,
//! finds the noise it was given, and the scores are the textbook ones.

use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64Mcg;
use shore::estimate::{
    EstimateError, Method, Observation, gaussian_process, inverse_distance, rmse_r2,
};

/// A smooth field over a 15 × 10 km lake.
fn field(x: f64, y: f64) -> f64 {
    7.5 + (x / 3000.0).sin() + 0.6 * (y / 2500.0).cos()
}

fn samples(n: usize, noise: f64, seed: u64) -> Vec<Observation> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let normal = Normal::new(0.0, noise.max(1e-12)).unwrap();
    (0..n)
        .map(|_| {
            let (x, y) = (
                rng.random_range(0.0..15_000.0),
                rng.random_range(0.0..10_000.0),
            );
            Observation {
                x_m: x,
                y_m: y,
                value: field(x, y) + normal.sample(&mut rng),
            }
        })
        .collect()
}

fn grid() -> Vec<(f64, f64)> {
    (0..15)
        .flat_map(|c| (0..10).map(move |r| (c as f64 * 1000.0 + 500.0, r as f64 * 1000.0 + 500.0)))
        .collect()
}

#[test]
fn the_gp_beats_inverse_distance_on_a_smooth_field() {
    let obs = samples(60, 0.02, 1);
    let points = grid();
    let truth: Vec<f64> = points.iter().map(|&(x, y)| field(x, y)).collect();
    let gp = gaussian_process(&obs, &points).unwrap();
    let idw = inverse_distance(&obs, &points, 2.0).unwrap();
    let (gp_rmse, gp_r2) = rmse_r2(&gp.mean, &truth);
    let (idw_rmse, _) = rmse_r2(&idw.mean, &truth);
    assert!(
        gp_rmse < 0.1 && gp_r2 > 0.97,
        "GP RMSE {gp_rmse}, R² {gp_r2}"
    );
    assert!(
        gp_rmse < idw_rmse / 2.0,
        "GP {gp_rmse} against IDW {idw_rmse}"
    );
    // The field's features are kilometres wide: so is the fitted scale.
    let Method::GaussianProcess { length_scale_m, .. } = gp.method else {
        panic!("{:?}", gp.method)
    };
    assert!(
        (1000.0..10_000.0).contains(&length_scale_m),
        "{length_scale_m} m"
    );
}

#[test]
fn the_gp_is_uncertain_where_nobody_sampled() {
    // Samples only in the west half; ask in the west and far east.
    let obs: Vec<Observation> = samples(80, 0.02, 2)
        .into_iter()
        .filter(|o| o.x_m < 6000.0)
        .collect();
    let e = gaussian_process(&obs, &[(3000.0, 5000.0), (14_500.0, 5000.0)]).unwrap();
    assert!(e.sd[0] < 0.1, "near samples: {}", e.sd[0]);
    assert!(
        e.sd[1] > 5.0 * e.sd[0],
        "far: {} against near {}",
        e.sd[1],
        e.sd[0]
    );
    assert!(inverse_distance(&obs, &[(0.0, 0.0)], 2.0).unwrap().sd[0].is_nan());
}

#[test]
fn the_gp_finds_the_noise_it_was_given() {
    let obs = samples(120, 0.2, 3);
    let e = gaussian_process(&obs, &grid()).unwrap();
    let Method::GaussianProcess { noise, .. } = e.method else {
        panic!()
    };
    assert!(
        (0.1..0.4).contains(&noise),
        "fitted noise {noise}, given 0.2"
    );
}

#[test]
fn inverse_distance_is_exact_at_a_sample_and_between_two_is_their_mean() {
    let obs = [
        Observation {
            x_m: 0.0,
            y_m: 0.0,
            value: 1.0,
        },
        Observation {
            x_m: 2000.0,
            y_m: 0.0,
            value: 3.0,
        },
    ];
    let e = inverse_distance(&obs, &[(0.0, 0.0), (1000.0, 0.0)], 2.0).unwrap();
    assert!((e.mean[0] - 1.0).abs() < 1e-6);
    assert!((e.mean[1] - 2.0).abs() < 1e-12);
}

#[test]
fn scores_and_refusals() {
    assert_eq!(rmse_r2(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]), (0.0, 1.0));
    // The truth's mean everywhere: R² 0; RMSE is the truth's spread.
    let (rmse, r2) = rmse_r2(&[2.0, 2.0, 2.0], &[1.0, 2.0, 3.0]);
    assert!((rmse - (2.0f64 / 3.0).sqrt()).abs() < 1e-12 && r2.abs() < 1e-12);
    // By hand: estimate [3, 2, 1]: SSE 8, SST 2, R² = 1 − 4 = −3.
    let (rmse, r2) = rmse_r2(&[3.0, 2.0, 1.0], &[1.0, 2.0, 3.0]);
    assert!((rmse - (8.0f64 / 3.0).sqrt()).abs() < 1e-12 && (r2 + 3.0).abs() < 1e-12);
    assert_eq!(
        gaussian_process(&[], &[(0.0, 0.0)]),
        Err(EstimateError::NoSamples)
    );
    let nan = Observation {
        x_m: 0.0,
        y_m: 0.0,
        value: f64::NAN,
    };
    assert_eq!(
        inverse_distance(&[nan], &[(0.0, 0.0)], 2.0),
        Err(EstimateError::NotFinite)
    );
    // One sample, or samples that agree: their value, no fit.
    let one = Observation {
        x_m: 10.0,
        y_m: 0.0,
        value: 4.0,
    };
    assert_eq!(
        gaussian_process(&[one, one], &[(0.0, 0.0)]).unwrap().mean,
        vec![4.0]
    );
}
