//! The innovation form: Riccati solver, identified Kalman gain against the generating system's,
//! held-out prediction against the true predictor, validation tools, initial state, missing
//! samples, and the errors for models without a stable predictor.

mod common;

use common::*;
use cvasoccer_core::Error;
use cvasoccer_core::cva::{CvaParams, IoData, IoSegment, fit};
use cvasoccer_core::kalman::{dare, spectral_radius};
use cvasoccer_core::model::{EstimatorKind, StateSpaceModel, X0Form};
use cvasoccer_core::order::{SearchParams, identify};
use cvasoccer_core::validation::{compare, residuals};
use faer::Mat;

const SIGMA: f64 = 0.3;

fn mm(a: &Mat<f64>, b: &Mat<f64>) -> Mat<f64> {
    a * b
}

fn max_abs(a: &Mat<f64>) -> f64 {
    (0..a.nrows())
        .flat_map(|i| (0..a.ncols()).map(move |j| (i, j)))
        .map(|(i, j)| a[(i, j)].abs())
        .fold(0.0, f64::max)
}

#[test]
fn dare_matches_the_scalar_closed_form_and_the_iterated_riccati() {
    // x⁺ = a x + w, y = x + e: P = a²P + q − a²P²/(P + r), the positive root.
    let (a, q, r) = (0.9, 0.5, 2.0);
    let one = |v: f64| Mat::from_fn(1, 1, |_, _| v);
    let sol = dare(
        one(a).as_ref(),
        one(1.0).as_ref(),
        one(q).as_ref(),
        one(0.0).as_ref(),
        one(r).as_ref(),
    )
    .expect("dare");
    // P² + P(r − a² r − q) − q r = 0
    let bq = r - a * a * r - q;
    let p = (-bq + (bq * bq + 4.0 * q * r).sqrt()) / 2.0;
    assert!((sol.p[(0, 0)] - p).abs() < 1e-12, "P {} vs {p}", sol.p[(0, 0)]);
    assert!((sol.k[(0, 0)] - a * p / (p + r)).abs() < 1e-12);
    // A random MIMO system: the doubling solution equals the benchmark crate's iteration.
    let mut rg = rng(3);
    let sys = random_stable_system(4, 3, 2, SIGMA, SIGMA, &mut rg);
    let (k_iter, innovation) = kalman(&sys);
    let zero = Mat::<f64>::zeros(4, 3);
    let sol = dare(
        sys.a.as_ref(),
        sys.c.as_ref(),
        sys.q_noise.as_ref(),
        zero.as_ref(),
        sys.r_noise.as_ref(),
    )
    .expect("dare");
    assert!(max_abs(&(&sol.k - &k_iter)) < 1e-9, "K differs from the iterated Riccati");
    assert!(max_abs(&(&sol.innovation - &innovation)) < 1e-9);
    let closed = &sys.a - mm(&sol.k, &sys.c);
    assert!(spectral_radius(closed.as_ref()).expect("eig") < 1.0);
}

#[test]
fn dare_rejects_a_singular_r_and_an_undetectable_model() {
    let one = |v: f64| Mat::from_fn(1, 1, |_, _| v);
    let e = dare(
        one(0.5).as_ref(),
        one(1.0).as_ref(),
        one(1.0).as_ref(),
        one(0.0).as_ref(),
        one(0.0).as_ref(),
    )
    .unwrap_err();
    assert!(matches!(&e, Error::Numerical(s) if s.contains("singular")), "{e}");
    // An unstable mode the output cannot see: no stabilising solution.
    let a = Mat::from_fn(2, 2, |i, j| if i == j { [0.5, 1.5][i] } else { 0.0 });
    let c = Mat::from_fn(1, 2, |_, j| if j == 0 { 1.0 } else { 0.0 });
    let q = Mat::<f64>::identity(2, 2);
    let s = Mat::<f64>::zeros(2, 1);
    let e = dare(a.as_ref(), c.as_ref(), q.as_ref(), s.as_ref(), one(1.0).as_ref()).unwrap_err();
    assert!(matches!(&e, Error::Numerical(s) if s.contains("no stabilising solution")), "{e}");
    // A NaN in A is named.
    let bad = Mat::from_fn(1, 1, |_, _| f64::NAN);
    let e = dare(
        bad.as_ref(),
        one(1.0).as_ref(),
        one(1.0).as_ref(),
        one(0.0).as_ref(),
        one(1.0).as_ref(),
    )
    .unwrap_err();
    assert!(e.to_string().contains('A'), "{e}");
}

/// C A^j K of a model in original units (q × q), basis-free.
fn noise_markov(model: &StateSpaceModel, j: usize) -> Mat<f64> {
    let s = model.scaling();
    let mut x = model.k();
    for _ in 0..j {
        x = mm(&model.a(), &x);
    }
    let h = mm(&model.c(), &x);
    Mat::from_fn(h.nrows(), h.ncols(), |r, c| {
        h[(r, c)] * s.y_std[s.kept_outputs[r]] / s.y_std[s.kept_outputs[c]]
    })
}

#[test]
fn identified_kalman_gain_matches_the_generating_system() {
    for seed in [11u64, 12, 13] {
        let mut rg = rng(seed);
        let sys = random_stable_system(3, 4, 2, SIGMA, SIGMA, &mut rg);
        let (u, y) = generate(&sys, 20_000, &mut rg);
        let id = identify(&io(&u, &y), &SearchParams::default()).expect("identify");
        assert_eq!(id.model.order(), 3, "seed {seed}");
        assert_eq!(id.model.estimator_kind(), EstimatorKind::Kalman);
        let (k_true, _) = kalman(&sys);
        let scale = max_abs(&mm(&sys.c, &k_true));
        for j in 0..3 {
            let mut t = Mat::<f64>::identity(3, 3);
            for _ in 0..j {
                t = mm(&sys.a, &t);
            }
            let truth = mm(&sys.c, &mm(&t, &k_true));
            let got = noise_markov(&id.model, j);
            // Relative to the size of the noise path, max |C K|.
            let err = max_abs(&(&got - &truth)) / scale;
            println!("seed {seed} j {j}: error of C A^j K relative to max|C K| {err:.4}");
            assert!(err < 0.08, "seed {seed}, j = {j}: C A^j K off by {err:.3} (relative)");
        }
        let closed = &id.model.a() - mm(&id.model.k(), &id.model.c());
        assert!(spectral_radius(closed.as_ref()).expect("eig") < 1.0);
    }
}

/// Held-out log det of the one-step error covariance above the true predictor's.
fn held_out_excess(sys: &System, model: &StateSpaceModel, ut: &Mat<f64>, yt: &Mat<f64>) -> f64 {
    let pred = &model.predict(&io(ut, yt), 1).expect("predict")[0];
    let from = 100;
    let model_ld = log_det(error_covariance(yt.as_ref(), pred.as_ref(), from).as_ref());
    let kal = kalman_predict(sys, ut.as_ref(), yt.as_ref());
    let true_ld = log_det(error_covariance(yt.as_ref(), kal.as_ref(), from).as_ref());
    model_ld - true_ld
}

#[test]
fn the_kalman_predictor_is_within_reach_of_the_true_one_and_beats_the_window() {
    for seed in [21u64, 22] {
        let mut rg = rng(seed);
        let sys = random_stable_system(4, 5, 2, SIGMA, SIGMA, &mut rg);
        let (u, y) = generate(&sys, 10_000, &mut rg);
        let (ut, yt) = generate(&sys, 10_000, &mut rg);
        let id = identify(&io(&u, &y), &SearchParams::default()).expect("identify");
        let kalman_excess = held_out_excess(&sys, &id.model, &ut, &yt);
        let window = SearchParams::paper();
        let paper = identify(&io(&u, &y), &window).expect("identify");
        assert_eq!(paper.model.estimator_kind(), EstimatorKind::Window);
        let window_excess = held_out_excess(&sys, &paper.model, &ut, &yt);
        println!(
            "seed {seed}: Δ log det Kalman {kalman_excess:.4}, paper's window {window_excess:.4}"
        );
        assert!(kalman_excess < 0.02, "seed {seed}: Δ log det {kalman_excess}");
        assert!(kalman_excess < window_excess, "seed {seed}: {kalman_excess} vs {window_excess}");
    }
}

#[test]
fn residual_tests_pass_the_true_order_and_fail_one_order_too_small() {
    let mut rg = rng(31);
    let sys = random_stable_system(3, 3, 2, SIGMA, SIGMA, &mut rg);
    let (u, y) = generate(&sys, 8000, &mut rg);
    let (ut, yt) = generate(&sys, 8000, &mut rg);
    let data = io(&u, &y);
    let right = fit(&data, 10, 3, &CvaParams::default()).expect("fit");
    let small = fit(&data, 10, 2, &CvaParams::default()).expect("fit");
    let good = residuals(&right, ut.as_ref(), yt.as_ref(), 20).expect("residuals");
    let bad = residuals(&small, ut.as_ref(), yt.as_ref(), 20).expect("residuals");
    println!(
        "order 3: Q {:.1} (limit {:.1}), cross {:.4}/{:.4}; order 2: Q {:.1}, cross {:.4}",
        good.portmanteau,
        good.portmanteau_limit,
        good.cross_max,
        good.cross_limit,
        bad.portmanteau,
        bad.cross_max
    );
    assert!(good.white && good.independent);
    assert!(!bad.white, "order 2 residuals passed the whiteness test: Q {}", bad.portmanteau);
    assert_eq!(good.portmanteau_dof, 9 * 20);
    assert!((good.band - 2.575_829 / (good.samples as f64).sqrt()).abs() < 1e-6);
    assert_eq!(good.autocorrelation.len(), 21 * 9);
    // Lag-0 autocorrelation of each channel is 1.
    for i in 0..3 {
        assert!((good.autocorrelation[i * 3 + i] - 1.0).abs() < 1e-12);
    }
}

#[test]
fn compare_reports_fit_and_names_bad_input() {
    let mut rg = rng(41);
    let sys = random_stable_system(3, 3, 2, SIGMA, SIGMA, &mut rg);
    let (u, y) = generate(&sys, 6000, &mut rg);
    let (ut, yt) = generate(&sys, 4000, &mut rg);
    let data = io(&u, &y);
    let right = fit(&data, 10, 3, &CvaParams::default()).expect("fit");
    let one = fit(&data, 10, 1, &CvaParams::default()).expect("fit");
    let c = compare(&right, ut.as_ref(), yt.as_ref(), 1).expect("compare");
    let c1 = compare(&one, ut.as_ref(), yt.as_ref(), 1).expect("compare");
    let c5 = compare(&right, ut.as_ref(), yt.as_ref(), 5).expect("compare");
    println!(
        "fit 1-step {:?}, simulation {:?}, 5-step {:?}, order 1 {:?}",
        c.fit_prediction, c.fit_simulation, c5.fit_prediction, c1.fit_prediction
    );
    for ch in 0..3 {
        assert!(c.fit_prediction[ch] > c1.fit_prediction[ch]);
        assert!(c.fit_prediction[ch] >= c5.fit_prediction[ch] - 0.5);
        assert!(c5.fit_prediction[ch] >= c.fit_simulation[ch] - 0.5);
    }
    assert_eq!(c5.first_row, 4);
    assert_eq!((c.predicted.nrows(), c.simulated.ncols()), (4000, 3));
    let mut bad = yt.clone();
    bad[(17, 2)] = f64::NAN;
    let e = compare(&right, ut.as_ref(), bad.as_ref(), 1).unwrap_err();
    assert!(matches!(e, Error::NonFinite { row: 17, col: 2, .. }), "{e}");
}

#[test]
fn estimate_x0_recovers_a_known_initial_state() {
    let mut rg = rng(51);
    let sys = random_stable_system(3, 3, 2, SIGMA, SIGMA, &mut rg);
    let (u, y) = generate(&sys, 4000, &mut rg);
    let model = fit(&io(&u, &y), 8, 3, &CvaParams::default()).expect("fit");
    let x0 = [1.5, -0.7, 0.3];
    let u0 = u.as_ref().subrows(0, 300).to_owned();
    let y0 = model.simulate(u0.as_ref(), Some(&x0)).expect("simulate");
    for form in [X0Form::Simulation, X0Form::Predictor] {
        let est = model.estimate_x0(u0.as_ref(), y0.as_ref(), form, None).expect("x0");
        for (a, b) in est.iter().zip(&x0) {
            assert!((a - b).abs() < 1e-6 * (1.0 + b.abs()), "{form:?}: {est:?} vs {x0:?}");
        }
    }
}

#[test]
fn a_record_split_at_missing_rows_identifies_like_explicit_segments() {
    let mut rg = rng(61);
    let sys = random_stable_system(2, 3, 2, SIGMA, SIGMA, &mut rg);
    let (u, y) = generate(&sys, 3000, &mut rg);
    let (a, b) = (1200, 1260);
    let mut y_nan = y.clone();
    for t in a..b {
        y_nan[(t, t % 3)] = f64::NAN;
    }
    let (split, gaps) = IoData::split_missing(u.as_ref(), y_nan.as_ref()).expect("split");
    assert_eq!(gaps.len(), 1);
    assert_eq!((gaps[0].start, gaps[0].end), (a, b));
    let explicit = IoData::new(vec![
        IoSegment {
            u: u.as_ref().subrows(0, a).to_owned(),
            y: y.as_ref().subrows(0, a).to_owned(),
        },
        IoSegment {
            u: u.as_ref().subrows(b, 3000 - b).to_owned(),
            y: y.as_ref().subrows(b, 3000 - b).to_owned(),
        },
    ])
    .expect("segments");
    let p = SearchParams::default();
    let m1 = identify(&split, &p).expect("identify");
    let m2 = identify(&explicit, &p).expect("identify");
    assert_eq!(m1.model, m2.model);
    // The default keeps NaN an error that names where it is.
    let e = IoData::single(u.clone(), y_nan).unwrap_err();
    assert!(matches!(e, Error::NonFinite { row: 1200, .. }), "{e}");
    let all_nan = Mat::from_fn(5, 1, |_, _| f64::NAN);
    assert!(matches!(
        IoData::split_missing(all_nan.as_ref(), all_nan.as_ref()),
        Err(Error::Empty(_))
    ));
}

#[test]
fn an_unstable_model_is_an_error_not_a_nan() {
    let mut rg = rng(71);
    let sys = random_stable_system(2, 2, 1, SIGMA, SIGMA, &mut rg);
    let (u, y) = generate(&sys, 2000, &mut rg);
    let model = fit(&io(&u, &y), 5, 2, &CvaParams::default()).expect("fit");
    // Scale A outside the unit circle through the serialised form.
    let mut v: serde_json::Value = serde_json::to_value(&model).expect("json");
    for x in v["a"]["data"].as_array_mut().expect("a") {
        *x = serde_json::json!(x.as_f64().expect("number") * 3.0);
    }
    let bad: StateSpaceModel = serde_json::from_value(v).expect("model");
    bad.validate().expect("shapes still fit");
    let long = Mat::from_fn(5000, 1, |t, _| if t % 7 < 3 { 1.0 } else { -1.0 });
    let e = bad.simulate(long.as_ref(), None).unwrap_err();
    assert!(
        matches!(&e, Error::Numerical(s) if s.contains("diverged") && s.contains("spectral radius")),
        "{e}"
    );
    let e = model.simulate(long.as_ref(), Some(&[f64::NAN, 0.0])).unwrap_err();
    assert!(matches!(e, Error::NonFinite { what: "x0", .. }), "{e}");
    // Markov parameters of any index come back at once (repeated squaring).
    let h = model.markov_parameters(1 << 62);
    assert!(h[(0, 0)].abs() < 1e-12);
}

#[test]
fn a_time_series_without_inputs_keeps_the_search_order() {
    // With m = 0 every zero-state simulation is zero, so the simulation criterion cannot tell
    // orders apart; the lag search's order is kept.
    let mut rg = rng(81);
    let sys = random_stable_system(2, 3, 1, SIGMA, SIGMA, &mut rg);
    let (_, y) = generate(&sys, 6000, &mut rg);
    let u = Mat::<f64>::zeros(6000, 0);
    let id = identify(&io(&u, &y), &SearchParams::default()).expect("identify");
    assert_eq!(id.model.order(), id.search_order);
    assert!(id.order_criterion.is_empty());
    assert_eq!(id.model.n_inputs(), 0);
}

#[test]
fn many_short_segments_fall_back_to_the_search_fit() {
    // 60 segments of 30 rows: the lag search fits, a long refitted past would not.
    let mut rg = rng(91);
    let sys = random_stable_system(2, 2, 2, SIGMA, SIGMA, &mut rg);
    let segments = (0..60)
        .map(|_| {
            let (u, y) = generate(&sys, 30, &mut rg);
            IoSegment { u, y }
        })
        .collect();
    let data = IoData::new(segments).expect("segments");
    let p = SearchParams {
        past: cvasoccer_core::order::PastRule::Fixed(20),
        ..SearchParams::default()
    };
    let id = identify(&data, &p).expect("identify");
    assert_eq!(id.model.lag(), id.search_lag, "the search's own fit was kept");
    assert_eq!(id.order_past, id.search_lag, "and chose the order");
}

/// Log det of the covariance of y(t) − ŷ(t) at the frames t ≡ 0 (mod `every`) from 99 on, with
/// `est` measuring only those frames (and coasting through the others): ŷ(t) is predicted from
/// the measurements up to t − `every`. Infinite when the estimate diverges.
fn measured_frame_log_det(
    mut est: cvasoccer_core::model::StateEstimator,
    every: usize,
    u: &Mat<f64>,
    y: &Mat<f64>,
) -> f64 {
    let row = |m: &Mat<f64>, t: usize| (0..m.ncols()).map(|j| m[(t, j)]).collect::<Vec<_>>();
    let mut errors = Vec::new();
    for t in 0..y.nrows() {
        let (ut, yt) = (row(u, t), row(y, t));
        if t % every == 0 {
            if t >= 99 {
                let pred = est.predict_output(&ut).expect("predict");
                errors.push(yt.iter().zip(&pred).map(|(a, b)| a - b).collect::<Vec<_>>());
            }
            if est.push(&ut, &yt).is_err() {
                return f64::INFINITY;
            }
        } else if est.coast(&ut).is_err() {
            return f64::INFINITY;
        }
    }
    let q = y.ncols();
    let cov = Mat::from_fn(q, q, |i, j| {
        errors.iter().map(|e| e[i] * e[j]).sum::<f64>() / errors.len() as f64
    });
    log_det(cov.as_ref())
}

#[test]
fn an_estimator_measuring_one_frame_in_three_gets_the_gain_of_that_rhythm() {
    let every = 3;
    for (seed, sv) in [(41u64, 0.3), (42, 0.1), (43, 0.5), (44, 0.05)] {
        let mut rg = rng(seed);
        let sys = rolling_ball(0.3, sv);
        let (u, y) = generate(&sys, 20_000, &mut rg);
        let (ut, yt) = generate(&sys, 60_000, &mut rg);
        let model = identify(&io(&u, &y), &SearchParams::default()).expect("identify").model;
        // The true predictor of that rhythm: the Kalman predictor of the system seen every
        // third frame (A³, the process noise of three frames), whose innovation covariance is
        // the smallest error any estimator measuring those frames can have there.
        let mut lifted = sys.clone();
        let n = sys.a.nrows();
        let mut power = Mat::<f64>::identity(n, n);
        let mut noise = Mat::<f64>::zeros(n, n);
        for _ in 0..every {
            noise = &noise + &mm(&mm(&power, &sys.q_noise), &power.transpose().to_owned());
            power = mm(&sys.a, &power);
        }
        lifted.a = power;
        lifted.q_noise = noise;
        let (_, innovation) = kalman(&lifted);
        let best = log_det(innovation.as_ref());
        let own = model.estimator_measuring_every(every).expect("gain of the rhythm");
        let rhythm = measured_frame_log_det(own, every, &ut, &yt) - best;
        let plain = measured_frame_log_det(model.estimator(), every, &ut, &yt) - best;
        println!(
            "seed {seed}: Δ log det at the measured frames: rhythm's gain {rhythm:.4}, K {plain:.4}"
        );
        assert!(rhythm.abs() < 0.1, "seed {seed}: the rhythm's gain is {rhythm:.4} from the best");
        assert!(rhythm < plain - 0.1, "seed {seed}: {rhythm:.4} against K's {plain:.4}");
    }
}

#[test]
fn measuring_every_frame_is_the_plain_estimator_and_zero_is_an_error() {
    let mut rg = rng(43);
    let sys = random_stable_system(3, 4, 2, SIGMA, SIGMA, &mut rg);
    let (u, y) = generate(&sys, 5_000, &mut rg);
    let model = identify(&io(&u, &y), &SearchParams::default()).expect("identify").model;
    let (mut a, mut b) = (model.estimator(), model.estimator_measuring_every(1).expect("every 1"));
    for t in 0..200 {
        let ut = [u[(t, 0)], u[(t, 1)]];
        let yt: Vec<f64> = (0..4).map(|j| y[(t, j)]).collect();
        assert_eq!(a.push(&ut, &yt).expect("push"), b.push(&ut, &yt).expect("push"));
    }
    let err = model.estimator_measuring_every(0).expect_err("every = 0");
    assert!(matches!(err, Error::InvalidParameter { name: "every", .. }), "{err}");
}
