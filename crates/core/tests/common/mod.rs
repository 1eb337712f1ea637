//! Shared helpers for the identification tests: the system generators of `cvasoccer-testkit`
//! (which the benchmarks use too) and small conversions.
#![allow(dead_code)]

use cvasoccer_core::cva::IoData;
use faer::Mat;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

pub use cvasoccer_testkit::*;

/// A seeded generator.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Data of one segment.
pub fn io(u: &Mat<f64>, y: &Mat<f64>) -> IoData {
    IoData::single(u.clone(), y.clone()).expect("valid data")
}

/// Poles sorted by (re, im) for matching.
pub fn sorted(mut p: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    p
}

/// Largest distance from each true pole to its nearest identified pole (and vice versa).
pub fn pole_distance(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    let near = |p: &(f64, f64), set: &[(f64, f64)]| {
        set.iter()
            .map(|q| ((p.0 - q.0).powi(2) + (p.1 - q.1).powi(2)).sqrt())
            .fold(f64::INFINITY, f64::min)
    };
    let ab = a.iter().map(|p| near(p, b)).fold(0.0, f64::max);
    let ba = b.iter().map(|p| near(p, a)).fold(0.0, f64::max);
    ab.max(ba)
}
