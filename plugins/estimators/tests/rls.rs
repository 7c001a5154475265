//! RLS against batch least squares and against an independent implementation.

use mmt_estimators::{BoundedRls, BoundedRlsConfig, Rls, RlsConfig};
use mmt_framework::plugin::{Estimator, EstimatorArgs};
use mmt_framework::registry::Configure;
use nalgebra::{DMatrix, DVector};
use rand::{rngs::StdRng, Rng, SeedableRng};

fn rls(n: usize, lambda: f64, p0: f64) -> Rls {
    Rls::configure(
        RlsConfig {
            lambda,
            initial_covariance: p0,
        },
        &EstimatorArgs {
            parameters: n,
            rate_hz: 1000.0,
        },
    )
    .unwrap()
}

#[test]
fn without_forgetting_rls_equals_batch_least_squares() {
    for n in [2usize, 4] {
        let mut rng = StdRng::seed_from_u64(7 + n as u64);
        let samples = 400;
        let truth: Vec<f64> = (0..n).map(|i| 0.3 + 0.2 * i as f64).collect();
        let phi = DMatrix::from_fn(samples, n, |_, _| rng.random_range(-2.0..2.0));
        let noise = DVector::from_fn(samples, |_, _| rng.random_range(-0.05..0.05));
        let y = &phi * DVector::from_vec(truth) + noise;

        let mut est = rls(n, 1.0, 1.0e6);
        for k in 0..samples {
            let row: Vec<f64> = phi.row(k).iter().copied().collect();
            est.update(&row, y[k]);
        }
        // Normal equations, solved by Cholesky.
        let gram = phi.transpose() * &phi;
        let batch = gram
            .cholesky()
            .expect("well conditioned")
            .solve(&(phi.transpose() * &y));
        let got = DVector::from_column_slice(est.theta());
        let rel = (&got - &batch).norm() / batch.norm();
        assert!(
            rel < 1e-8,
            "n = {n}: relative difference {rel:e}, rls {got}, batch {batch}"
        );
    }
}

struct Row {
    phi: [f64; 2],
    y: f64,
    e: f64,
    w: [f64; 2],
}

fn fixture() -> Vec<Row> {
    include_str!("fixtures/padasip_rls.csv")
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            Row {
                phi: [v[0], v[1]],
                y: v[2],
                e: v[3],
                w: [v[4], v[5]],
            }
        })
        .collect()
}

#[test]
fn with_forgetting_rls_matches_padasip_sample_by_sample() {
    let rows = fixture();
    assert_eq!(rows.len(), 3000);
    // padasip: mu = 0.999, R0 = I / eps with eps = 1e-3.
    let mut est = rls(2, 0.999, 1.0e3);
    let mut worst: f64 = 0.0;
    for (k, r) in rows.iter().enumerate() {
        let e = est.update(&r.phi, r.y);
        let th = est.theta();
        let d = (e - r.e)
            .abs()
            .max((th[0] - r.w[0]).abs())
            .max((th[1] - r.w[1]).abs());
        worst = worst.max(d);
        assert!(
            d < 1e-9,
            "sample {k}: e {e} vs {}, theta {th:?} vs {:?}",
            r.e,
            r.w
        );
    }
    assert!(worst < 1e-9);
}

#[test]
fn bounded_covariance_does_not_wind_up_without_excitation() {
    let args = EstimatorArgs {
        parameters: 2,
        rate_hz: 1000.0,
    };
    let mut plain = rls(2, 0.999, 1.0);
    let mut bounded = BoundedRls::configure(
        BoundedRlsConfig {
            lambda: 0.999,
            initial_covariance: 1.0,
            max_trace: 10.0,
        },
        &args,
    )
    .unwrap();
    // Identical while excited and below the bound.
    let mut rng = StdRng::seed_from_u64(3);
    for _ in 0..500 {
        let phi = [rng.random_range(-1.0..1.0), rng.random_range(-3.0..3.0)];
        let y = 0.35 * phi[0] + 0.23 * phi[1];
        assert_eq!(plain.update(&phi, y), bounded.update(&phi, y));
    }
    assert_eq!(plain.theta(), bounded.theta());
    // Twenty seconds of no excitation at 1 kHz: P grows by 0.999^-20000 ≈ 5e8.
    for _ in 0..20_000 {
        plain.update(&[0.0, 0.0], 0.0);
        bounded.update(&[0.0, 0.0], 0.0);
    }
    assert!(plain.covariance_trace() > 1.0e3 * bounded.covariance_trace());
    assert!(bounded.covariance_trace() <= 10.0 * (1.0 + 1e-12));
    // The next excitation step: the wound-up estimator jumps with one noisy
    // sample, the bounded one much less.
    let phi = [0.1, 0.2];
    let y = 0.35 * phi[0] + 0.23 * phi[1] + 0.05;
    plain.update(&phi, y);
    bounded.update(&phi, y);
    let jump = |t: &[f64]| ((t[0] - 0.35).powi(2) + (t[1] - 0.23).powi(2)).sqrt();
    assert!(
        jump(bounded.theta()) < jump(plain.theta()),
        "{:?} vs {:?}",
        bounded.theta(),
        plain.theta()
    );
}

#[test]
fn reset_hands_over_the_initial_estimate() {
    let mut est = rls(2, 0.999, 10.0);
    est.update(&[1.0, 1.0], 5.0);
    est.reset(&[0.35, 0.4]);
    assert_eq!(est.theta(), &[0.35, 0.4]);
    assert!((est.covariance_trace() - 20.0).abs() < 1e-12);
}

#[test]
fn non_finite_samples_leave_the_estimate_alone() {
    let mut est = rls(2, 0.999, 10.0);
    est.update(&[1.0, 2.0], 1.0);
    let before = est.theta().to_vec();
    est.update(&[f64::NAN, 1.0], 1.0);
    est.update(&[1.0, 1.0], f64::INFINITY);
    assert_eq!(est.theta(), &before[..]);
}

#[test]
fn too_many_parameters_is_a_configure_error() {
    let err = Rls::configure(
        RlsConfig::default(),
        &EstimatorArgs {
            parameters: 9,
            rate_hz: 1000.0,
        },
    )
    .unwrap_err();
    assert!(err.contains("1 to 4"), "{err}");
}

/// Plain RLS (every shipped system's estimator) excited for 5 s towards
/// [0.35, 0.2], then `gap_s` seconds at 1 kHz without excitation (φ = 0:
/// the operator holds still), then `after` samples towards [0.5, 0.3].
fn after_a_gap(gap_s: f64, after: usize) -> Rls {
    let mut est = rls(2, 0.999, 1000.0);
    let mut rng = StdRng::seed_from_u64(3);
    let mut excite = |est: &mut Rls, truth: [f64; 2], n: usize| {
        for _ in 0..n {
            let phi = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
            let y = phi[0] * truth[0] + phi[1] * truth[1] + rng.random_range(-0.01..0.01);
            est.update(&phi, y);
        }
    };
    excite(&mut est, [0.35, 0.2], 5000);
    for _ in 0..(gap_s * 1000.0) as usize {
        est.update(&[0.0, 0.0], 0.0);
    }
    excite(&mut est, [0.5, 0.3], after);
    est
}

#[test]
fn plain_rls_survives_excitation_gaps_of_any_length() {
    // Unguarded, P was indefinite on the first excited sample after long
    // gaps, collapsed to 0 after some (θ frozen), and overflowed to NaN
    // after 715 s (a 715 s gap left θ 0.02 off after 5 s of excitation).
    for gap_s in [50.0, 200.0, 715.0, 1800.0] {
        // Re-converged within 0.2 s of renewed excitation, and after 5 s.
        for (after, tolerance) in [(200, 0.02), (5000, 0.01)] {
            let est = after_a_gap(gap_s, after);
            let theta = est.theta();
            assert!(
                (theta[0] - 0.5).abs() < tolerance && (theta[1] - 0.3).abs() < tolerance,
                "gap {gap_s} s, {after} samples after: θ {theta:?}"
            );
            for i in 0..2 {
                let v = est.variance(i);
                assert!(v.is_finite() && v > 0.0, "gap {gap_s} s: P_{i}{i} = {v}");
            }
        }
    }
}
