//! Identification benchmarks: covariance formation, one (l, n) fit and the full identification
//! on q = 11 outputs, m = 2 inputs: the default (lag search l ≤ 5, VARX past, BIC on the
//! innovation residual for the order, Kalman gain) and the paper's model (the lag search's own
//! fit); and one step of the online estimator, Kalman and window kinds, with an observation
//! (`push`) and without (`coast`).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use cvasoccer_core::cva::{CvaParams, IoData, covariances, fit};
use cvasoccer_core::model::EstimatorKind;
use cvasoccer_core::order::{OrderRule, PastRule, SearchParams, identify};
use cvasoccer_testkit::bench_data;
use std::hint::black_box;

fn identification(c: &mut Criterion) {
    let mut group = c.benchmark_group("identification");
    group.sample_size(20);
    for &samples in &[10_000usize, 50_000] {
        let (u, y) = bench_data(samples, 11, 2, 7);
        let data = IoData::single(u, y).expect("valid data");
        group.throughput(Throughput::Elements(samples as u64));
        group.bench_with_input(BenchmarkId::new("covariances_l5", samples), &data, |b, d| {
            b.iter(|| covariances(black_box(d), 5, 5).expect("covariances"))
        });
        group.bench_with_input(BenchmarkId::new("fit_l3_n4", samples), &data, |b, d| {
            b.iter(|| fit(black_box(d), 3, 4, &CvaParams::default()).expect("fit"))
        });
        group.bench_with_input(BenchmarkId::new("full_search_l1to5", samples), &data, |b, d| {
            b.iter(|| identify(black_box(d), &SearchParams::default()).expect("identify"))
        });
        let search_only = SearchParams {
            past: PastRule::Search,
            order_rule: OrderRule::Search,
            ..SearchParams::default()
        };
        group.bench_with_input(BenchmarkId::new("lag_search_model", samples), &data, |b, d| {
            b.iter(|| identify(black_box(d), &search_only).expect("identify"))
        });
    }
    group.finish();
}

fn estimator(c: &mut Criterion) {
    let mut group = c.benchmark_group("estimator");
    let (u, y) = bench_data(5_000, 11, 2, 7);
    let data = IoData::single(u.clone(), y.clone()).expect("valid data");
    let model = fit(&data, 5, 10, &CvaParams::default()).expect("fit");
    let rows: Vec<(Vec<f64>, Vec<f64>)> = (0..u.nrows())
        .map(|t| ((0..2).map(|j| u[(t, j)]).collect(), (0..11).map(|j| y[(t, j)]).collect()))
        .collect();
    // One iteration: a fresh estimator sees 5 samples (a full past), then 20 more samples, with
    // observations (`push`) or without (`coast`); per-step time = iteration time / 25.
    group.throughput(Throughput::Elements(25));
    for (name, kind) in [("kalman", EstimatorKind::Kalman), ("window", EstimatorKind::Window)] {
        bench_estimator(&mut group, name, &model.clone().with_estimator(kind), &rows);
    }
    group.finish();
}

fn bench_estimator(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    model: &cvasoccer_core::model::StateSpaceModel,
    rows: &[(Vec<f64>, Vec<f64>)],
) {
    let mut est = model.estimator();
    let mut start = 0;
    let mut run = |coast: bool| {
        start = (start + 25) % (rows.len() - 25);
        est.reset();
        for (u, y) in &rows[start..start + 5] {
            est.push(u, y).expect("push");
        }
        for (u, y) in &rows[start + 5..start + 25] {
            if coast {
                est.coast(u).expect("coast");
            } else {
                est.push(u, y).expect("push");
            }
        }
        black_box(est.state()[0])
    };
    group.bench_function(format!("{name}_push_n10_q11"), |b| b.iter(|| run(false)));
    group.bench_function(format!("{name}_coast_n10_q11"), |b| b.iter(|| run(true)));
}

criterion_group!(benches, identification, estimator);
criterion_main!(benches);
