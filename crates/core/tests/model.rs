//! The identified model: online estimator against batch states, determinism, serde round trip,
//! constant channels, prediction and simulation.

mod common;

use common::*;
use cvasoccer_core::Error;
use cvasoccer_core::cva::{CvaParams, IoData, fit};
use cvasoccer_core::model::{EstimatorKind, StateSpaceModel};
use cvasoccer_core::order::{SearchParams, identify};
use faer::Mat;

fn data_and_model(seed: u64) -> (Mat<f64>, Mat<f64>, StateSpaceModel) {
    let mut r = rng(seed);
    let sys = random_stable_system(4, 5, 2, 0.3, 0.3, &mut r);
    let (u, y) = generate(&sys, 2000, &mut r);
    let model = fit(&io(&u, &y), 3, 4, &CvaParams::default()).expect("fit");
    (u, y, model)
}

fn row(m: &Mat<f64>, t: usize) -> Vec<f64> {
    (0..m.ncols()).map(|j| m[(t, j)]).collect()
}

#[test]
fn streaming_states_equal_batch_states() {
    let (u, y, model) = data_and_model(1);
    let states = &model.states(&io(&u, &y)).expect("states")[0];
    let mut est = model.estimator();
    assert_eq!(est.state_dim(), 4);
    assert!(!est.is_ready());
    assert!(est.state().iter().all(|&x| x == 0.0));
    for t in 0..u.nrows() - 1 {
        let mu = est.push(&row(&u, t), &row(&y, t)).expect("push").to_vec();
        assert_eq!(est.is_ready(), t + 1 >= model.lag());
        for i in 0..4 {
            let b = states[(t + 1, i)];
            assert!((mu[i] - b).abs() <= 1e-12 * (1.0 + b.abs()), "t = {t}: {} vs {b}", mu[i]);
        }
    }
    // After a reset the estimator starts from the mean past again.
    est.reset();
    assert!(!est.is_ready());
    let mu = est.push(&row(&u, 0), &row(&y, 0)).expect("push").to_vec();
    for i in 0..4 {
        assert!((mu[i] - states[(1, i)]).abs() < 1e-12);
    }
}

#[test]
fn estimator_is_deterministic_and_checks_dimensions() {
    let (u, y, model) = data_and_model(2);
    let run = || {
        let mut est = model.estimator();
        let mut bits = Vec::new();
        for t in 0..500 {
            bits.extend(
                est.push(&row(&u, t), &row(&y, t)).expect("push").iter().map(|x| x.to_bits()),
            );
        }
        bits
    };
    assert_eq!(run(), run());
    let mut est = model.estimator();
    assert_eq!(
        est.push(&[0.0], &[0.0; 5]).unwrap_err(),
        Error::DimensionMismatch { what: "u", expected: 2, got: 1 }
    );
    assert_eq!(
        est.push(&[0.0; 2], &[0.0; 4]).unwrap_err(),
        Error::DimensionMismatch { what: "y", expected: 5, got: 4 }
    );
    assert!(matches!(
        est.push(&[0.0; 2], &[0.0, 0.0, f64::NAN, 0.0, 0.0]).unwrap_err(),
        Error::NonFinite { what: "y", col: 2, .. }
    ));
}

#[test]
fn identification_is_deterministic() {
    let mut r = rng(3);
    let sys = random_stable_system(3, 4, 2, 0.3, 0.3, &mut r);
    let (u, y) = generate(&sys, 2000, &mut r);
    let a = identify(&io(&u, &y), &SearchParams::default()).expect("identify");
    let b = identify(&io(&u, &y), &SearchParams::default()).expect("identify");
    assert_eq!(a, b);
    let bits = |m: &Mat<f64>| {
        (0..m.nrows())
            .flat_map(|i| (0..m.ncols()).map(move |j| (i, j)))
            .map(|(i, j)| m[(i, j)].to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&a.model.a()), bits(&b.model.a()));
}

#[test]
fn serde_round_trip_gives_identical_predictions() {
    let (u, y, model) = data_and_model(4);
    let json = serde_json::to_string(&model).expect("serialise");
    let back: StateSpaceModel = serde_json::from_str(&json).expect("deserialise");
    // serde_json parses decimal floats to within one unit in the last place unless its
    // `float_roundtrip` feature is on, so compare to that precision.
    let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs());
    assert_eq!(
        (back.order(), back.lag(), back.horizon()),
        (model.order(), model.lag(), model.horizon())
    );
    assert_eq!(back.scaling().kept_outputs, model.scaling().kept_outputs);
    assert_eq!(back.method(), model.method());
    let data = io(&u, &y);
    for steps in [1, 3] {
        let p1 = &model.predict(&data, steps).expect("predict")[0];
        let p2 = &back.predict(&data, steps).expect("predict")[0];
        let first = model.first_predicted_row(steps);
        // Both kinds predict from the first full past on (the Kalman recursion starts there).
        assert_eq!(first, model.lag() + steps - 1);
        let window = model.clone().with_estimator(EstimatorKind::Window);
        assert_eq!(window.first_predicted_row(steps), model.lag() + steps - 1);
        for t in 0..u.nrows() {
            for c in 0..5 {
                if t < first {
                    assert!(p1[(t, c)].is_nan() && p2[(t, c)].is_nan());
                } else {
                    let (a, b) = (p1[(t, c)], p2[(t, c)]);
                    assert!((a - b).abs() <= 1e-12 * (1.0 + a.abs()), "t = {t}: {a} vs {b}");
                }
            }
        }
    }
    let (a1, a2) = (model.a(), back.a());
    for i in 0..4 {
        for j in 0..4 {
            assert!(close(a1[(i, j)], a2[(i, j)]));
        }
    }
    // A second round trip is exact: the decimal text is now a fixed point.
    let again: StateSpaceModel =
        serde_json::from_str(&serde_json::to_string(&back).expect("json")).expect("parse");
    assert_eq!(
        serde_json::to_string(&again).expect("json"),
        serde_json::to_string(&back).expect("json")
    );
}

#[test]
fn constant_input_and_output_channels_are_dropped_and_reported() {
    let mut r = rng(5);
    let sys = random_stable_system(3, 4, 2, 0.3, 0.3, &mut r);
    let (u, y) = generate(&sys, 3000, &mut r);
    // A third motor that is never used, and a fifth feature that never moves.
    let u3 = Mat::from_fn(3000, 3, |t, j| if j < 2 { u[(t, j)] } else { 0.0 });
    let y5 = Mat::from_fn(3000, 5, |t, j| if j < 4 { y[(t, j)] } else { 240.0 });
    let data = IoData::single(u3.clone(), y5.clone()).expect("data");
    let id = identify(&data, &SearchParams::default()).expect("identify");
    let m = &id.model;
    assert_eq!(m.dropped_inputs(), &[2]);
    assert_eq!(m.dropped_outputs(), &[4]);
    assert_eq!(m.order(), 3);
    assert!(id.table.iter().all(|r| r.criterion.is_finite() && r.log_det_r.is_finite()));
    let pred = &m.predict(&data, 1).expect("predict")[0];
    for t in m.lag()..3000 {
        assert_eq!(pred[(t, 4)], 240.0);
        assert!(pred[(t, 0)].is_finite());
    }
    let h = m.markov_parameters(1);
    assert_eq!((h.nrows(), h.ncols()), (5, 3));
    assert!((0..5).all(|i| h[(i, 2)] == 0.0) && (0..3).all(|j| h[(4, j)] == 0.0));
    // Same model quality as without the constant channels.
    let plain = identify(&io(&u, &y), &SearchParams::default()).expect("identify");
    assert!((plain.model.log_det_r() - m.log_det_r()).abs() < 1e-9);
    // An all-constant output set has nothing to identify.
    let flat = IoData::single(u3, Mat::from_fn(3000, 2, |_, _| 1.0)).expect("data");
    assert!(matches!(identify(&flat, &SearchParams::default()).unwrap_err(), Error::Empty(_)));
}

#[test]
fn simulation_follows_the_true_noise_free_response() {
    let mut r = rng(6);
    let sys = random_stable_system(4, 6, 2, 0.3, 0.3, &mut r);
    let (u, y) = generate(&sys, 5000, &mut r);
    let model = identify(&io(&u, &y), &SearchParams::default()).expect("identify").model;
    // Step response of the true noise-free system from rest (outputs relative to the response
    // to the mean input), compared with the model's.
    let steps = 60;
    let mean_u: Vec<f64> = model.scaling().u_mean.clone();
    let step_u = Mat::from_fn(steps, 2, |_, j| mean_u[j] + if j == 0 { 1.0 } else { 0.0 });
    let base_u = Mat::from_fn(steps, 2, |_, j| mean_u[j]);
    let sim = &model.simulate(step_u.as_ref(), None).expect("simulate")
        - &model.simulate(base_u.as_ref(), None).expect("simulate");
    // True response to a unit step on input 0: Σ_j h_j.
    let mut max_err: f64 = 0.0;
    let mut scale: f64 = 0.0;
    let mut acc = Mat::<f64>::zeros(6, 2);
    for t in 0..steps {
        acc = &acc + &markov(&sys, t);
        for c in 0..6 {
            max_err = max_err.max((sim[(t, c)] - acc[(c, 0)]).abs());
            scale = scale.max(acc[(c, 0)].abs());
        }
    }
    assert!(max_err < 0.05 * scale, "max error {max_err}, scale {scale}");
    assert_eq!(
        model.simulate(Mat::<f64>::zeros(3, 1).as_ref(), None).unwrap_err(),
        Error::DimensionMismatch { what: "input columns", expected: 2, got: 1 }
    );
    assert!(matches!(
        model.simulate(step_u.as_ref(), Some(&[0.0; 2])).unwrap_err(),
        Error::DimensionMismatch { what: "x0", .. }
    ));
}

#[test]
fn multi_step_prediction_degrades_gracefully() {
    let (u, y, model) = data_and_model(7);
    let data = io(&u, &y);
    let mse = |steps| {
        let p = &model.predict(&data, steps).expect("predict")[0];
        let from = model.first_predicted_row(steps);
        let mut s = 0.0;
        for t in from..u.nrows() {
            for c in 0..5 {
                s += (y[(t, c)] - p[(t, c)]).powi(2);
            }
        }
        s / (u.nrows() - from) as f64
    };
    let (e1, e2, e5) = (mse(1), mse(2), mse(5));
    assert!(e1 < e2 && e2 < e5, "{e1} {e2} {e5}");
    assert!(matches!(
        model.predict(&data, 0).unwrap_err(),
        Error::InvalidParameter { name: "steps", .. }
    ));
    let wrong = IoData::single(Mat::zeros(50, 2), Mat::zeros(50, 3)).expect("data");
    assert!(matches!(model.states(&wrong).unwrap_err(), Error::DimensionMismatch { .. }));
}

/// A point that rolls and is pushed: p⁺ = 0.98 p + v, v⁺ = 0.97 v + 0.05 u, y = p + noise.
fn rolling_point(n: usize, seed: u64) -> (Mat<f64>, Mat<f64>) {
    use rand::Rng;
    let mut r = rng(seed);
    let (mut p, mut v) = (0.0_f64, 0.0_f64);
    let mut u = Mat::<f64>::zeros(n, 1);
    let mut y = Mat::<f64>::zeros(n, 1);
    let mut hold = 0;
    let mut cmd = 0.0;
    for t in 0..n {
        if hold == 0 {
            cmd = f64::from(r.random_range(-1_i32..=1));
            hold = r.random_range(3..10);
        }
        hold -= 1;
        u[(t, 0)] = cmd;
        y[(t, 0)] = p + 0.01 * r.random_range(-1.0..1.0);
        p = 0.98 * p + v;
        v = 0.97 * v + 0.05 * cmd;
    }
    (u, y)
}

#[test]
fn coasting_carries_the_motion_through_missing_observations() {
    let (u, y) = rolling_point(3000, 11);
    let model = fit(&io(&u, &y), 2, 4, &CvaParams::default()).expect("fit");
    let one_step = &model.predict(&io(&u, &y), 1).expect("predict")[0];
    let (mut coast_err, mut hold_err, mut moved) = (0.0, 0.0, 0.0);
    let gaps = 20;
    for g in 0..gaps {
        let start = 200 + 130 * g;
        let mut est = model.estimator();
        for t in start - 30..start {
            est.push(&row(&u, t), &row(&y, t)).expect("push");
        }
        // The first missing sample gets exactly the model's one-step prediction.
        let first = est.predict_output(&row(&u, start)).expect("predict")[0];
        assert!((first - one_step[(start, 0)]).abs() < 1e-9 * (1.0 + first.abs()));
        let last_seen = y[(start - 1, 0)];
        for t in start..start + 10 {
            let yhat = est.predict_output(&row(&u, t)).expect("predict")[0];
            est.coast(&row(&u, t)).expect("coast");
            coast_err += (yhat - y[(t, 0)]).powi(2);
            hold_err += (last_seen - y[(t, 0)]).powi(2);
            moved += 1.0;
        }
    }
    let (coast_rms, hold_rms) = ((coast_err / moved).sqrt(), (hold_err / moved).sqrt());
    // Coasting follows the motion over 10 unseen steps; holding the last value does not.
    assert!(coast_rms < 0.25 * hold_rms, "coast rms {coast_rms} vs hold rms {hold_rms}");
    let mut est = model.estimator();
    assert!(matches!(
        est.coast(&[f64::NAN]).unwrap_err(),
        Error::NonFinite { what: "u", col: 0, .. }
    ));
    assert_eq!(
        est.predict_output(&[0.0, 1.0]).unwrap_err(),
        Error::DimensionMismatch { what: "u", expected: 1, got: 2 }
    );
}

#[test]
fn a_coasted_step_is_a_push_of_the_predicted_output_with_dropped_channels() {
    // 2 moving inputs and a constant third, 5 outputs and a constant sixth: both constant
    // channels are dropped, so C and D act on the kept channels only.
    let (u2, y5, _) = data_and_model(5);
    let n = u2.nrows();
    let u = Mat::from_fn(n, 3, |t, j| if j < 2 { u2[(t, j)] } else { 4.0 });
    let y = Mat::from_fn(n, 6, |t, j| if j < 5 { y5[(t, j)] } else { -2.0 });
    let model = fit(&io(&u, &y), 3, 4, &CvaParams::default()).expect("fit");
    assert_eq!(model.dropped_inputs(), &[2]);
    assert_eq!(model.dropped_outputs(), &[5]);
    let mut a = model.estimator();
    for t in 0..20 {
        a.push(&row(&u, t), &row(&y, t)).expect("push");
    }
    let one_step = &model.predict(&io(&u, &y), 1).expect("predict")[0];
    for t in 20..35 {
        let mut b = a.clone();
        let yhat = b.predict_output(&row(&u, t)).expect("predict");
        assert_eq!(yhat.len(), 6);
        assert_eq!(yhat[5], -2.0, "a dropped output is predicted as its mean");
        if t == 20 {
            // From a state on real data, the prediction is the batch one-step prediction.
            for c in 0..6 {
                assert!((yhat[c] - one_step[(20, c)]).abs() < 1e-9 * (1.0 + yhat[c].abs()));
            }
        }
        let pushed = b.push(&row(&u, t), &yhat).expect("push").to_vec();
        let before = a.state().to_vec();
        let coasted = a.coast(&row(&u, t)).expect("coast").to_vec();
        for (p, c) in pushed.iter().zip(&coasted) {
            assert!((p - c).abs() < 1e-12 * (1.0 + c.abs()), "step {t}: {p} vs {c}");
        }
        // The coasted state moves on: it is not the state before the step.
        assert!(norm_diff(&coasted, &before) > 1e-6);
    }
}

fn norm_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt()
}

#[test]
fn a_deserialised_model_that_does_not_fit_together_is_rejected_by_validate() {
    let (_, _, model) = data_and_model(6);
    model.validate().expect("a fitted model is consistent");
    let mut json: serde_json::Value = serde_json::to_value(&model).expect("serialise");
    // Drop one row of C: the output map no longer matches the kept outputs.
    json["c"]["rows"] = serde_json::json!(4);
    let data = json["c"]["data"].as_array().unwrap().clone();
    json["c"]["data"] = serde_json::Value::Array(data[..data.len() - 4].to_vec());
    let broken: StateSpaceModel = serde_json::from_value(json.clone()).expect("still parses");
    let err = broken.validate().unwrap_err();
    assert!(matches!(err, Error::InvalidParameter { name: "c", .. }), "{err:?}");
    // A kept channel that does not exist.
    let mut json2: serde_json::Value = serde_json::to_value(&model).expect("serialise");
    json2["scaling"]["kept_outputs"][0] = serde_json::json!(99);
    let broken: StateSpaceModel = serde_json::from_value(json2).expect("still parses");
    assert!(matches!(
        broken.validate().unwrap_err(),
        Error::InvalidParameter { name: "scaling", .. }
    ));
}
