//! Which offsets `Centring::Auto` removes: none on zero-mean records (whose channels fooled the
//! earlier per-channel test, an AR(1) estimate of each mean's standard error) nor when the
//! outputs' means follow from the inputs', every channel's when an output has an offset of its
//! own; and the held-out prediction that follows from each.

mod common;

use common::*;
use cvasoccer_core::cva::{CvaParams, fit};
use cvasoccer_core::data::{Centring, IoData, Scaling};
use cvasoccer_core::order::{SearchParams, identify};
use faer::Mat;

/// Order 2 with both poles near −0.7: the outputs' lag-one correlation is negative while the
/// held inputs give them low-frequency power, so an AR(1) fit underestimates the standard error
/// of their means.
fn oscillating_system(seed: u64) -> System {
    let mut r = rng(seed);
    let t = random_orthogonal(2, &mut r);
    let lam = Mat::from_fn(2, 2, |i, j| match (i, j) {
        (0, 0) => -0.75,
        (1, 1) => -0.7,
        (0, 1) => 0.2,
        _ => 0.0,
    });
    let a = &(&t * &lam) * t.transpose();
    let b = Mat::from_fn(2, 2, |i, j| [[1.0, -0.6], [0.4, 0.9]][i][j]);
    let c = Mat::from_fn(4, 2, |i, j| [[1.0, 0.3], [-0.5, 1.0], [0.8, -0.7], [0.2, 0.6]][i][j]);
    let d = Mat::zeros(4, 2);
    let q_noise = Mat::from_fn(2, 2, |i, j| if i == j { 0.09 } else { 0.0 });
    let r_noise = Mat::from_fn(4, 4, |i, j| if i == j { 0.09 } else { 0.0 });
    System { a, b, c, d, q_noise, r_noise, poles: vec![(-0.75, 0.0), (-0.7, 0.0)] }
}

fn record(sys: &System, samples: usize, seed: u64) -> (Mat<f64>, Mat<f64>) {
    let mut r = rng(seed);
    let u = motor_inputs(samples + 200, 2, 8, &mut r);
    let y = simulate(sys, u.as_ref(), &mut r);
    let keep = |m: &Mat<f64>| Mat::from_fn(samples, m.ncols(), |i, j| m[(i + 200, j)]);
    (keep(&u), keep(&y))
}

fn centred_channels(s: &Scaling) -> usize {
    s.u_mean.iter().chain(&s.y_mean).filter(|m| **m != 0.0).count()
}

/// Whether the offsets are the sample means (to rounding).
fn are_sample_means(offsets: &[f64], m: &Mat<f64>) -> bool {
    offsets.len() == m.ncols()
        && offsets
            .iter()
            .zip(sample_means(m))
            .all(|(o, s)| (o - s).abs() <= 1e-12 * (1.0 + s.abs()))
}

fn sample_means(m: &Mat<f64>) -> Vec<f64> {
    (0..m.ncols())
        .map(|j| (0..m.nrows()).map(|i| m[(i, j)]).sum::<f64>() / m.nrows() as f64)
        .collect()
}

/// Held-out one-step log det of `centre`'s model minus the true predictor's, on `(uv, yv)` whose
/// outputs carry `offset` (the true predictor adds it).
fn held_out_delta(
    sys: &System,
    data: &IoData,
    (uv, yv): (&Mat<f64>, &Mat<f64>),
    offset: &[f64],
    centre: Centring,
) -> (usize, f64) {
    let params = SearchParams { centre, ..SearchParams::default() };
    let model = identify(data, &params).expect("identify").model;
    let pred = model.predict(&io(uv, yv), 1).expect("predict").remove(0);
    let bare = Mat::from_fn(yv.nrows(), yv.ncols(), |i, j| yv[(i, j)] - offset[j]);
    let truth = kalman_predict(sys, uv.as_ref(), bare.as_ref());
    let truth = Mat::from_fn(yv.nrows(), yv.ncols(), |i, j| truth[(i, j)] + offset[j]);
    let true_ld = log_det(error_covariance(yv.as_ref(), truth.as_ref(), 100).as_ref());
    let ld = log_det(error_covariance(yv.as_ref(), pred.as_ref(), 100).as_ref());
    (model.order(), ld - true_ld)
}

fn auto_scaling(data: &IoData) -> Scaling {
    identify(data, &SearchParams::default()).expect("identify").model.scaling().clone()
}

#[test]
fn zero_mean_records_are_not_centred() {
    // The per-channel AR(1) rule centred some channel of 9 of these 40 records.
    let sys = oscillating_system(1);
    let records = 40;
    let centred: Vec<u64> = (0..records)
        .filter(|&k| {
            let (u, y) = record(&sys, 3000, 100 + k);
            centred_channels(&auto_scaling(&io(&u, &y))) > 0
        })
        .collect();
    assert!(centred.len() <= 1, "records centred: {centred:?} of {records}");
}

#[test]
fn an_output_offset_centres_every_channel_and_predicts_as_centring_does() {
    let sys = oscillating_system(2);
    let (u, mut y) = record(&sys, 5000, 7);
    let (uv, mut yv) = record(&sys, 20_000, 8);
    // A sensor bias of 0.3 standard deviations on two outputs.
    let sd: Vec<f64> = {
        let mean = sample_means(&y);
        (0..4)
            .map(|j| {
                let v = (0..y.nrows()).map(|i| (y[(i, j)] - mean[j]).powi(2)).sum::<f64>();
                (v / y.nrows() as f64).sqrt()
            })
            .collect()
    };
    let offset = [0.3 * sd[0], 0.0, -0.3 * sd[2], 0.0];
    for m in [&mut y, &mut yv] {
        for i in 0..m.nrows() {
            for (j, o) in offset.iter().enumerate() {
                m[(i, j)] += o;
            }
        }
    }
    let data = io(&u, &y);
    let s = auto_scaling(&data);
    // Every channel, the inputs and the outputs without an offset too, on its sample mean.
    assert!(are_sample_means(&s.u_mean, &u), "{s:?}");
    assert!(are_sample_means(&s.y_mean, &y), "{s:?}");
    let val = (&uv, &yv);
    let auto = held_out_delta(&sys, &data, val, &offset, Centring::Auto);
    let always = held_out_delta(&sys, &data, val, &offset, Centring::Always);
    let never = held_out_delta(&sys, &data, val, &offset, Centring::Never);
    assert_eq!(auto, always);
    assert_eq!(auto.0, 2, "order");
    assert!(auto.1 < 0.02, "Δ log det {}", auto.1);
    assert!(never.1 > auto.1 + 0.02, "uncentred {never:?} against {auto:?}");
    // A single fit decides as the search does.
    let one = fit(&data, 2, 2, &CvaParams::default()).expect("fit");
    assert!(are_sample_means(&one.scaling().y_mean, &y), "{:?}", one.scaling());
}

#[test]
fn an_input_with_a_mean_needs_no_offset_and_zero_mean_data_none() {
    let sys = oscillating_system(3);
    let (u, y) = record(&sys, 4000, 11);
    let (uv, yv) = record(&sys, 20_000, 12);
    let data = io(&u, &y);
    assert_eq!(centred_channels(&auto_scaling(&data)), 0);
    let val = (&uv, &yv);
    let auto = held_out_delta(&sys, &data, val, &[0.0; 4], Centring::Auto);
    let never = held_out_delta(&sys, &data, val, &[0.0; 4], Centring::Never);
    assert_eq!(auto, never);
    assert_eq!(auto.0, 2, "order");
    let one = fit(&data, 2, 2, &CvaParams::default()).expect("fit");
    assert_eq!(centred_channels(one.scaling()), 0);
    // Speed-like inputs in {0, 1, 2} on the first channel: its mean is 1 and the outputs' means
    // follow from it through the dynamics, which a model without offsets represents exactly.
    let shift = |u: &Mat<f64>| Mat::from_fn(u.nrows(), 2, |i, j| u[(i, j)] + [1.0, 0.0][j]);
    let (su, suv) = (shift(&u), shift(&uv));
    let (sy, syv) =
        (simulate(&sys, su.as_ref(), &mut rng(13)), simulate(&sys, suv.as_ref(), &mut rng(14)));
    let shifted = io(&su, &sy);
    assert!(sample_means(&su)[0] > 0.9, "{:?}", sample_means(&su));
    assert_eq!(centred_channels(&auto_scaling(&shifted)), 0);
    // Centring every channel costs prediction here.
    let val = (&suv, &syv);
    let auto = held_out_delta(&sys, &shifted, val, &[0.0; 4], Centring::Auto);
    let always = held_out_delta(&sys, &shifted, val, &[0.0; 4], Centring::Always);
    assert!(auto.1 < 0.03, "Δ log det {}", auto.1);
    assert!(always.1 >= auto.1, "{always:?} against {auto:?}");
}
