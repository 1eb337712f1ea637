//! Identification against systems of known order: selected order, poles, Markov parameters and
//! prediction error compared with the true Kalman predictor.

mod common;

use common::*;
use cvasoccer_core::cva::{CvaMethod, CvaParams, fit};
use cvasoccer_core::order::{LagRule, SearchParams, StopReason, identify};
use faer::Mat;

const SIGMA: f64 = 0.3;

fn order_hits(n: usize, q: usize, seed0: u64) -> (usize, Vec<f64>) {
    let mut hits = 0;
    let mut dists = Vec::new();
    for seed in 0..10 {
        let mut r = rng(seed0 + seed);
        let sys = random_stable_system(n, q, 2, SIGMA, SIGMA, &mut r);
        let (u, y) = generate(&sys, 5000, &mut r);
        let id = identify(&io(&u, &y), &SearchParams::default()).expect("identify");
        if id.model.order() == n {
            hits += 1;
            dists.push(pole_distance(&id.model.poles().expect("poles"), &sys.poles));
        }
    }
    (hits, dists)
}

#[test]
fn selected_order_equals_true_order_and_poles_match() {
    // Pole estimates have a standard error of order σ/√N; allow ten of those.
    let tol = 10.0 * SIGMA / (5000f64).sqrt();
    for &(n, q, seed0) in &[(2, 3, 100), (3, 4, 200), (5, 6, 300), (6, 11, 400), (8, 11, 500)] {
        let (hits, dists) = order_hits(n, q, seed0);
        assert!(hits >= 9, "n = {n}, q = {q}: true order selected in {hits}/10 seeds");
        for d in dists {
            assert!(d < tol, "n = {n}, q = {q}: pole distance {d} > {tol}");
        }
    }
}

#[test]
fn markov_parameters_match_the_true_system() {
    let mut r = rng(11);
    let sys = random_stable_system(4, 6, 2, SIGMA, SIGMA, &mut r);
    let (u, y) = generate(&sys, 5000, &mut r);
    let id = identify(&io(&u, &y), &SearchParams::default()).expect("identify");
    assert_eq!(id.model.order(), 4);
    let h0 = markov(&sys, 1).norm_l2();
    for j in 0..6 {
        let err = (&id.model.markov_parameters(j) - &markov(&sys, j)).norm_l2();
        assert!(err < 0.05 * h0, "Markov parameter {j}: error {err} vs scale {h0}");
    }
}

#[test]
fn held_out_prediction_error_matches_the_kalman_predictor() {
    for (seed, n, q) in [(21u64, 4usize, 6usize), (22, 6, 11)] {
        let mut r = rng(seed);
        let sys = random_stable_system(n, q, 2, SIGMA, SIGMA, &mut r);
        let (u, y) = generate(&sys, 10_000, &mut r);
        let (ut, yt) = generate(&sys, 10_000, &mut r);
        let id = identify(&io(&u, &y), &SearchParams::default()).expect("identify");
        let test = io(&ut, &yt);
        let cov = id.model.one_step_error_covariance(&test).expect("covariance");
        let (_, innovation) = kalman(&sys);
        // One-step error variance within 10 % of the true innovation variance, channel by channel.
        for c in 0..q {
            let ratio = cov[(c, c)] / innovation[(c, c)];
            assert!((ratio - 1.0).abs() < 0.1, "seed {seed} channel {c}: ratio {ratio}");
        }
        // log det of the held-out error covariance within 0.05 of the true predictor's.
        let kal = kalman_predict(&sys, ut.as_ref(), yt.as_ref());
        let from = id.model.lag();
        let true_ld = log_det(error_covariance(yt.as_ref(), kal.as_ref(), from).as_ref());
        let model_ld = log_det(cov.as_ref());
        assert!(
            (model_ld - true_ld).abs() < 0.05,
            "seed {seed}: model log det {model_ld}, Kalman {true_ld}"
        );
    }
}

#[test]
fn default_method_predicts_better_than_paper_literal() {
    let mut wins = 0;
    for seed in 0..3u64 {
        let mut r = rng(31 + seed);
        let sys = random_stable_system(4, 6, 2, SIGMA, SIGMA, &mut r);
        let (u, y) = generate(&sys, 5000, &mut r);
        let (ut, yt) = generate(&sys, 5000, &mut r);
        let (train, test) = (io(&u, &y), io(&ut, &yt));
        let ld = |method| {
            let p = CvaParams { method, ..CvaParams::default() };
            let model = fit(&train, 2, 4, &p).expect("fit");
            log_det(model.one_step_error_covariance(&test).expect("covariance").as_ref())
        };
        let (fir, lit) = (ld(CvaMethod::FutureInputsRemoved), ld(CvaMethod::PaperLiteral));
        println!("seed {seed}: FutureInputsRemoved {fir}, PaperLiteral {lit}");
        if fir < lit - 0.01 {
            wins += 1;
        }
    }
    assert_eq!(wins, 3, "the default method must predict better on every seed");
}

#[test]
fn rolling_ball_is_identified_with_four_states() {
    let sys = rolling_ball(0.3, 0.5);
    let mut r = rng(41);
    let (u, y) = generate(&sys, 5000, &mut r);
    let id = identify(&io(&u, &y), &SearchParams::default()).expect("identify");
    assert_eq!(
        id.model.order(),
        4,
        "table: {:?}",
        id.table.iter().map(|r| (r.lag, r.order, r.criterion)).collect::<Vec<_>>()
    );
    let d = pole_distance(&id.model.poles().expect("poles"), &sys.poles);
    assert!(d < 0.05, "pole distance {d}");
}

#[test]
fn common_sample_table_covers_every_lag_and_order() {
    let mut r = rng(51);
    let sys = random_stable_system(3, 4, 2, SIGMA, SIGMA, &mut r);
    let (u, y) = generate(&sys, 3000, &mut r);
    let id = identify(&io(&u, &y), &SearchParams::default()).expect("identify");
    assert_eq!(id.stop, StopReason::CommonSampleMinimum);
    // k(l) = max(l, ⌈10/4⌉ = 3); orders 1..=min(10, 6l, 4k).
    let expected: usize = (1..=5usize).map(|l| 10.min(6 * l).min(4 * l.max(3))).sum();
    assert_eq!(id.table.len(), expected);
    let n_eff = id.table[0].n_eff;
    assert!(id.table.iter().all(|row| row.n_eff == n_eff), "one common sample");
    assert_eq!(n_eff, 3000 - 5 - 5 + 1);
    let best = id.table.iter().map(|r| r.criterion).fold(f64::INFINITY, f64::min);
    let chosen = id
        .table
        .iter()
        .find(|r| r.lag == id.search_lag && r.order == id.search_order)
        .expect("chosen row");
    assert_eq!(chosen.criterion, best);
    assert_eq!(id.canonical_correlations.len(), 5);
    assert!(id.canonical_correlations.iter().flatten().all(|c| (0.0..=1.0 + 1e-9).contains(c)));
}

#[test]
fn paper_lag_rule_stops_and_reports_why() {
    let mut r = rng(61);
    let sys = random_stable_system(2, 3, 2, SIGMA, SIGMA, &mut r);
    let (u, y) = generate(&sys, 3000, &mut r);
    let params = SearchParams { lag_rule: LagRule::Paper, ..SearchParams::default() };
    let id = identify(&io(&u, &y), &params).expect("identify");
    // Standardised outputs with this noise level are predictable: log|R̂| < 0 already at l = 1.
    assert_eq!(id.stop, StopReason::LogDetNegative);
    assert_eq!(id.search_lag, 1);
    assert!(id.table.iter().all(|row| row.lag == 1));
    assert_eq!(id.table[0].n_eff, 3000 - id.table[0].horizon);
}

/// A one-input system whose output is its input delayed by `delay` steps, plus noise.
fn delay_line(delay: usize, sigma_v: f64) -> System {
    let n = delay;
    let a = Mat::from_fn(n, n, |i, j| if i == j + 1 { 1.0 } else { 0.0 });
    let b = Mat::from_fn(n, 1, |i, _| if i == 0 { 1.0 } else { 0.0 });
    let c = Mat::from_fn(1, n, |_, j| if j == n - 1 { 1.0 } else { 0.0 });
    let d = Mat::zeros(1, 1);
    let q_noise = Mat::zeros(n, n);
    let r_noise = Mat::from_fn(1, 1, |_, _| sigma_v * sigma_v);
    System { a, b, c, d, q_noise, r_noise, poles: vec![(0.0, 0.0); n] }
}

/// A slow first-order system seen through heavy measurement noise: its Kalman predictor has a
/// pole near 1, so every extra lag of past data still lowers the prediction error a little.
fn slow_noisy(q: usize) -> System {
    let a = Mat::from_fn(1, 1, |_, _| 0.97);
    let b = Mat::from_fn(1, 1, |_, _| 0.2);
    let c = Mat::from_fn(q, 1, |i, _| 1.0 + i as f64);
    let d = Mat::zeros(q, 1);
    let q_noise = Mat::from_fn(1, 1, |_, _| 0.01);
    let r_noise = Mat::from_fn(q, q, |i, j| if i == j { 1.0 } else { 0.0 });
    System { a, b, c, d, q_noise, r_noise, poles: vec![(0.97, 0.0)] }
}

/// The best log|R̂| at each lag (at the criterion's best order), from the search table.
fn best_log_det_per_lag(id: &cvasoccer_core::order::Identification) -> Vec<f64> {
    let l_max = id.table.iter().map(|r| r.lag).max().expect("rows");
    (1..=l_max)
        .map(|l| {
            let rows = id.table.iter().filter(|r| r.lag == l);
            rows.min_by(|a, b| a.criterion.total_cmp(&b.criterion)).expect("row").log_det_r
        })
        .collect()
}

#[test]
fn parsimonious_lag_rule_stops_where_longer_pasts_stop_paying() {
    let sys = slow_noisy(2);
    let mut r = rng(71);
    let (u, y) = generate(&sys, 40_000, &mut r);
    let data = io(&u, &y);
    let aic = identify(&data, &SearchParams::default()).expect("identify");
    let params = SearchParams { lag_rule: LagRule::Parsimonious, ..SearchParams::default() };
    let lean = identify(&data, &params).expect("identify");
    let ld = best_log_det_per_lag(&lean);
    println!(
        "log|R̂| per lag {ld:?}; AIC lag {}, parsimonious lag {}",
        aic.search_lag, lean.search_lag
    );
    assert_eq!(lean.stop, StopReason::WithinTolerance);
    // Both rules read one common-sample table, whose criterion minimum is AIC's model.
    assert_eq!(lean.table, aic.table);
    let min = lean.criterion_minimum().expect("a row");
    assert_eq!((min.lag, min.order), (aic.search_lag, aic.search_order));
    assert!(lean.table.iter().all(|r| r.criterion >= min.criterion));
    // AIC keeps taking longer pasts; the tolerance stops earlier, at its definition's lag.
    assert_eq!(aic.search_lag, 5);
    let l = lean.search_lag;
    assert!(l < 5, "parsimonious lag {l}");
    let best = ld.iter().copied().fold(f64::INFINITY, f64::min);
    let bound = best + 0.1 * 2.0;
    assert!(ld[l - 1] <= bound);
    assert!(ld[..l - 1].iter().all(|&v| v > bound), "a shorter lag was within the tolerance");
    // The order is the criterion's choice at that lag.
    let at_lag = lean.table.iter().filter(|r| r.lag == l);
    let n_best = at_lag.min_by(|a, b| a.criterion.total_cmp(&b.criterion)).expect("row").order;
    assert_eq!(lean.search_order, n_best);
    // A zero tolerance is the best lag's log|R̂|.
    let strict = SearchParams { lag_tolerance: 0.0, ..params };
    let strict = identify(&data, &strict).expect("identify");
    let argmin = ld.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)).expect("lags").0 + 1;
    assert_eq!(strict.search_lag, argmin);
}

#[test]
fn parsimonious_lag_rule_waits_for_a_delay() {
    // No lag below the delay predicts the output; the rule must not stop at the first small gain.
    let sys = delay_line(3, 0.1);
    let mut r = rng(81);
    let (u, y) = generate(&sys, 5000, &mut r);
    let params = SearchParams { lag_rule: LagRule::Parsimonious, ..SearchParams::default() };
    let id = identify(&io(&u, &y), &params).expect("identify");
    let ld = best_log_det_per_lag(&id);
    println!("log|R̂| per lag {ld:?}");
    assert_eq!(id.search_lag, 3, "log|R̂| per lag {ld:?}");
    assert!(ld[2] < ld[1] - 1.0, "the delay's lag must be the big step: {ld:?}");
}

#[test]
fn negative_or_nan_lag_tolerance_is_rejected() {
    let mut r = rng(91);
    let sys = random_stable_system(2, 3, 2, SIGMA, SIGMA, &mut r);
    let (u, y) = generate(&sys, 500, &mut r);
    for bad in [-0.1, f64::NAN, f64::INFINITY] {
        let params = SearchParams { lag_tolerance: bad, ..SearchParams::default() };
        let err = identify(&io(&u, &y), &params).expect_err("invalid tolerance");
        assert!(err.to_string().contains("lag_tolerance"), "{err}");
    }
}

#[test]
fn outputs_of_extreme_magnitude_are_identified_like_unit_ones() {
    let mut r = rng(41);
    let sys = random_stable_system(3, 4, 2, SIGMA, SIGMA, &mut r);
    let (u, y) = generate(&sys, 3000, &mut r);
    let base = identify(&io(&u, &y), &SearchParams::default()).expect("identify");
    assert_eq!(base.model.order(), 3);
    for scale in [1e200, 1e-200, 1e300] {
        let ys = Mat::from_fn(y.nrows(), y.ncols(), |i, j| y[(i, j)] * scale);
        let id = identify(&io(&u, &ys), &SearchParams::default()).expect("identify");
        // Every channel kept, the same order and poles as at unit scale.
        assert_eq!(id.model.scaling().kept_outputs.len(), 4, "scale {scale:e}");
        assert_eq!(id.model.order(), 3, "scale {scale:e}");
        let d =
            pole_distance(&id.model.poles().expect("poles"), &base.model.poles().expect("poles"));
        assert!(d < 1e-6, "scale {scale:e}: poles moved by {d}");
    }
    // A channel too small to standardise is an error naming it, not a dropped channel.
    let mut yt = y.clone();
    for i in 0..yt.nrows() {
        yt[(i, 2)] *= 1e-310;
    }
    let err = identify(&io(&u, &yt), &SearchParams::default()).expect_err("subnormal channel");
    assert!(err.to_string().contains("channel 2"), "{err}");
}

#[test]
fn a_single_sample_is_too_few_not_constant() {
    let u = Mat::from_fn(1, 1, |_, _| 1.0);
    let y = Mat::from_fn(1, 2, |_, j| j as f64 + 0.5);
    let err = identify(&io(&u, &y), &SearchParams::default()).expect_err("one sample");
    assert!(matches!(err, cvasoccer_core::Error::TooFewSamples { got: 1, .. }), "{err}");
}

#[test]
fn a_raised_cancel_flag_stops_identify() {
    use std::sync::atomic::AtomicBool;
    let mut r = rng(5);
    let sys = random_stable_system(2, 3, 1, SIGMA, SIGMA, &mut r);
    let (u, y) = generate(&sys, 2000, &mut r);
    let data = io(&u, &y);
    let raised = AtomicBool::new(true);
    let err =
        cvasoccer_core::order::identify_cancellable(&data, &SearchParams::default(), Some(&raised))
            .expect_err("cancelled");
    assert_eq!(err, cvasoccer_core::Error::Cancelled);
    let lowered = AtomicBool::new(false);
    let id = cvasoccer_core::order::identify_cancellable(
        &data,
        &SearchParams::default(),
        Some(&lowered),
    )
    .expect("runs");
    assert_eq!(
        id.model.order(),
        identify(&data, &SearchParams::default()).expect("runs").model.order()
    );
}
