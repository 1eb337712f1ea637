//! Identification benchmarks: covariance formation, one (l, n) fit and the full lag + order
//! search on q = 11 outputs, m = 2 inputs, l ≤ 5.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use cvasoccer_benches::bench_data;
use cvasoccer_core::cva::{CvaParams, IoData, covariances, fit};
use cvasoccer_core::order::{SearchParams, identify};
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
    }
    group.finish();
}

criterion_group!(benches, identification);
criterion_main!(benches);
