//! The fast lagged-product covariances against explicit block-Hankel matrices, and every input
//! error.

mod common;

use common::*;
use cvasoccer_core::Error;
use cvasoccer_core::cva::{CvaParams, IoData, IoSegment, covariances, covariances_direct, fit};
use cvasoccer_core::order::{SearchParams, identify};
use faer::Mat;

fn rel_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    (a - b).norm_l2() / b.norm_l2().max(1e-300)
}

fn segments(lengths: &[usize], seed: u64) -> IoData {
    let mut r = rng(seed);
    let sys = random_stable_system(3, 4, 2, 0.3, 0.3, &mut r);
    let segs = lengths
        .iter()
        .map(|&n| {
            let (u, y) = generate(&sys, n, &mut r);
            IoSegment { u, y }
        })
        .collect();
    IoData::new(segs).expect("valid data")
}

#[test]
fn fast_covariances_equal_explicit_hankel_ones() {
    // Segments of different lengths, one too short for the larger windows.
    let data = segments(&[700, 9, 333, 41], 3);
    for (l, k) in [(1, 1), (2, 3), (3, 3), (5, 5), (4, 2)] {
        let fast = covariances(&data, l, k).expect("fast");
        let direct = covariances_direct(&data, l, k).expect("direct");
        assert_eq!(fast.n_eff, direct.n_eff);
        let expected: usize =
            [700usize, 9, 333, 41].iter().map(|&n| (n + 1).saturating_sub(l + k)).sum();
        assert_eq!(fast.n_eff, expected);
        for (name, a, b) in [
            ("pp", &fast.pp, &direct.pp),
            ("pf", &fast.pf, &direct.pf),
            ("ff", &fast.ff, &direct.ff),
            ("pu", &fast.pu, &direct.pu),
            ("uu", &fast.uu, &direct.uu),
            ("fu", &fast.fu, &direct.fu),
        ] {
            let d = rel_diff(a, b);
            assert!(d < 1e-9, "l = {l}, k = {k}, Σ{name}: relative difference {d}");
        }
    }
}

#[test]
fn covariance_entry_matches_a_hand_computation() {
    // Σpf[y1(t−1), y1(t)] for l = k = 1 on one segment, from raw data.
    let data = segments(&[500], 5);
    let seg = &data.segments()[0];
    let y = seg.y.col_as_slice(0);
    let n = y.len() as f64;
    let mean = y.iter().sum::<f64>() / n;
    let var = y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    let z: Vec<f64> = y.iter().map(|v| (v - mean) / var.sqrt()).collect();
    let lag1: f64 = (1..y.len()).map(|t| z[t - 1] * z[t]).sum::<f64>() / (y.len() - 1) as f64;
    let cov = covariances(&data, 1, 1).expect("covariances");
    // p(t) = [u1, u2, y1, …]: y1(t−1) is row 2; f(t) = y(t): y1(t) is column 0.
    assert!((cov.pf[(2, 0)] - lag1).abs() < 1e-12, "{} vs {lag1}", cov.pf[(2, 0)]);
}

#[test]
fn mismatched_lengths_are_reported() {
    let err = IoData::single(Mat::zeros(10, 2), Mat::zeros(9, 3)).unwrap_err();
    assert_eq!(err, Error::LengthMismatch { segment: 0, u_rows: 10, y_rows: 9 });
    let err = IoData::from_row_major(&[0.0; 7], &[0.0; 9], 2, 3).unwrap_err();
    assert!(matches!(err, Error::LengthMismatch { segment: 0, y_rows: 3, .. }), "{err:?}");
}

#[test]
fn non_finite_values_are_reported_with_position() {
    let mut y = Mat::<f64>::zeros(20, 3);
    y[(7, 2)] = f64::NAN;
    let ok = IoSegment { u: Mat::zeros(20, 2), y: Mat::zeros(20, 3) };
    let err = IoData::new(vec![ok, IoSegment { u: Mat::zeros(20, 2), y }]).unwrap_err();
    match err {
        Error::NonFinite { what, segment, row, col, value } => {
            assert_eq!((what, segment, row, col), ("y", 1, 7, 2));
            assert!(value.is_nan());
        }
        other => panic!("unexpected {other:?}"),
    }
    let mut u = Mat::<f64>::zeros(5, 2);
    u[(4, 1)] = f64::INFINITY;
    let err = IoData::single(u, Mat::zeros(5, 1)).unwrap_err();
    assert_eq!(
        err,
        Error::NonFinite { what: "u", segment: 0, row: 4, col: 1, value: f64::INFINITY }
    );
    // The first in row order is reported, not the first column's: the row scan runs once the
    // column pass has found something, whether in a column's 8-wide body or its tail.
    for (nan_at, inf_at) in [((33, 0), (9, 2)), ((9, 0), (34, 1)), ((36, 1), (35, 2))] {
        let mut y = Mat::<f64>::from_fn(37, 3, |i, j| (i * 3 + j) as f64 - 50.0);
        y[nan_at] = f64::NAN;
        y[inf_at] = f64::NEG_INFINITY;
        match IoData::single(Mat::zeros(37, 1), y).unwrap_err() {
            Error::NonFinite { what: "y", segment: 0, row, col, value } => {
                if inf_at.0 < nan_at.0 {
                    assert_eq!(((row, col), value), (inf_at, f64::NEG_INFINITY));
                } else {
                    assert_eq!((row, col), nan_at);
                    assert!(value.is_nan(), "{value}");
                }
            }
            other => panic!("unexpected {other:?}"),
        }
    }
}

#[test]
fn row_major_buffers_are_read_row_by_row() {
    let (n, m, q) = (11, 2, 3);
    let u: Vec<f64> = (0..n * m).map(|i| i as f64).collect();
    let y: Vec<f64> = (0..n * q).map(|i| -(i as f64)).collect();
    let data = IoData::from_row_major(&u, &y, m, q).unwrap();
    let seg = &data.segments()[0];
    for t in 0..n {
        for j in 0..m {
            assert_eq!(seg.u[(t, j)], u[t * m + j]);
        }
        for j in 0..q {
            assert_eq!(seg.y[(t, j)], y[t * q + j]);
        }
    }
    let data = IoData::from_row_major(&[], &y, 0, q).unwrap();
    assert_eq!((data.segments()[0].u.nrows(), data.n_inputs(), data.n_samples()), (n, 0, n));
}

#[test]
fn channel_mismatch_and_empty_data_are_reported() {
    let a = IoSegment { u: Mat::zeros(5, 2), y: Mat::zeros(5, 3) };
    let b = IoSegment { u: Mat::zeros(5, 2), y: Mat::zeros(5, 4) };
    let err = IoData::new(vec![a.clone(), b]).unwrap_err();
    assert_eq!(err, Error::ChannelMismatch { segment: 1, what: "output", expected: 3, got: 4 });
    let c = IoSegment { u: Mat::zeros(5, 1), y: Mat::zeros(5, 3) };
    assert!(matches!(
        IoData::new(vec![a.clone(), c]).unwrap_err(),
        Error::ChannelMismatch { segment: 1, what: "input", expected: 2, got: 1 }
    ));
    assert!(matches!(IoData::new(vec![]).unwrap_err(), Error::Empty(_)));
    let empty = IoSegment { u: Mat::zeros(0, 2), y: Mat::zeros(0, 3) };
    assert!(matches!(IoData::new(vec![a, empty]).unwrap_err(), Error::Empty(_)));
    assert!(matches!(
        IoData::single(Mat::zeros(5, 2), Mat::zeros(5, 0)).unwrap_err(),
        Error::Empty(_)
    ));
}

#[test]
fn too_few_samples_names_the_numbers() {
    let data = segments(&[30], 7);
    // l = k = 3, d = 6: 25 windows, 37 needed.
    let err = covariances(&data, 3, 3).unwrap_err();
    assert_eq!(err, Error::TooFewSamples { needed: 37, got: 25, lag: 3, horizon: 3 });
    let err =
        fit(&data, 3, 2, &CvaParams { horizon: Some(3), ..CvaParams::default() }).unwrap_err();
    assert_eq!(err, Error::TooFewSamples { needed: 37, got: 25, lag: 3, horizon: 3 });
    // Segments shorter than one window are skipped; none left → zero windows.
    let short = segments(&[4, 5], 8);
    let err = covariances(&short, 3, 3).unwrap_err();
    assert_eq!(err, Error::TooFewSamples { needed: 37, got: 0, lag: 3, horizon: 3 });
    // The search reports the common sample it needs (l_max = 5, k_max = 5).
    let err = identify(&data, &SearchParams::default()).unwrap_err();
    assert!(matches!(err, Error::TooFewSamples { lag: 5, horizon: 5, .. }), "{err:?}");
}

#[test]
fn order_out_of_range_is_reported() {
    let data = segments(&[400], 9);
    // l = 1, d = 6, k = 1, q = 4: at most min(6, 4) = 4 states.
    let p = CvaParams { horizon: Some(1), ..CvaParams::default() };
    assert_eq!(fit(&data, 1, 5, &p).unwrap_err(), Error::OrderOutOfRange { order: 5, max: 4 });
    assert_eq!(
        fit(&data, 1, 0, &CvaParams::default()).unwrap_err(),
        Error::OrderOutOfRange { order: 0, max: 0 }
    );
}

#[test]
fn invalid_parameters_are_rejected_before_numerics() {
    let data = segments(&[400], 10);
    let bad = [
        SearchParams { max_lag: 0, ..SearchParams::default() },
        SearchParams { max_order: Some(0), ..SearchParams::default() },
        SearchParams { horizon: Some(0), ..SearchParams::default() },
        SearchParams { regularization: -1.0, ..SearchParams::default() },
        SearchParams { regularization: f64::NAN, ..SearchParams::default() },
        SearchParams { drop_tolerance: 2.0, ..SearchParams::default() },
    ];
    for p in bad {
        assert!(p.validate().is_err(), "{p:?}");
        assert!(
            matches!(identify(&data, &p).unwrap_err(), Error::InvalidParameter { .. }),
            "{p:?}"
        );
    }
    assert!(SearchParams::default().validate().is_ok());
    assert!(matches!(
        fit(&data, 0, 1, &CvaParams::default()).unwrap_err(),
        Error::InvalidParameter { name: "lag", .. }
    ));
    assert!(matches!(
        covariances(&data, 1, 0).unwrap_err(),
        Error::InvalidParameter { name: "horizon", .. }
    ));
}

/// The canonical correlations and the estimator of a fit against a plain thin SVD of the
/// whitened cross-covariance built from the explicit covariances: the singular values agree and
/// the canonical states are white (K Σpp Kᵀ = I), for both methods' inputs to the CCA.
#[test]
fn canonical_correlations_equal_a_thin_svd_of_the_whitened_cross_covariance() {
    let data = segments(&[900, 400], 11);
    for (l, k, n) in [(1, 1, 2), (2, 2, 3), (3, 3, 4), (4, 2, 3)] {
        let params = CvaParams {
            method: cvasoccer_core::cva::CvaMethod::PaperLiteral,
            horizon: Some(k),
            // `covariances` centres every channel on its mean.
            centre: cvasoccer_core::cva::Centring::Always,
            ..CvaParams::default()
        };
        let model = fit(&data, l, n, &params).expect("fit");
        let c = covariances(&data, l, k).expect("covariances");
        let lpp = c.pp.llt(faer::Side::Lower).expect("Σpp > 0").L().to_owned();
        let lff = c.ff.llt(faer::Side::Lower).expect("Σff > 0").L().to_owned();
        let a = faer::linalg::solvers::Solve::solve(&lpp.as_ref().partial_piv_lu(), &c.pf);
        let w = faer::linalg::solvers::Solve::solve(&lff.as_ref().partial_piv_lu(), a.transpose());
        let svd = w.thin_svd().expect("svd");
        let expected: Vec<f64> = svd.S().column_vector().iter().copied().collect();
        let got = model.canonical_correlations();
        assert_eq!(got.len(), expected.len(), "l = {l}, k = {k}");
        for (g, e) in got.iter().zip(&expected) {
            assert!((g - e).abs() < 1e-8, "l = {l}, k = {k}: {g} vs {e}");
        }
        let kmat = model.estimator_matrix();
        let white = &kmat * &c.pp * kmat.transpose();
        let eye = Mat::<f64>::identity(n, n);
        assert!(rel_diff(&white, &eye) < 1e-7, "l = {l}: K Σpp Kᵀ = {white:?}");
    }
}
