//! Learning step throughput (steps per second): quantize + act + update for each learner on a
//! 12-dimensional input with 7 actions, and the cost of fitting the k-means quantizer.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use cvasoccer_core::rl::{
    BinConfig, BinQuantizer, KMeansConfig, KMeansQuantizer, Learner, LinearTileQ, QConfig,
    TabularQ, TileCoder, TileConfig,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const DIM: usize = 12;
const ACTIONS: usize = 7;
const STEPS: usize = 1000;
const EPISODE: usize = 200;

/// A smooth 12-dimensional trajectory (independent AR(1) channels, coefficient 0.95), like a
/// sequence of estimated states.
fn trajectory(len: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x = vec![0.0; DIM];
    (0..len)
        .map(|_| {
            for v in &mut x {
                *v = 0.95 * *v + rng.random_range(-0.3..0.3);
            }
            x.clone()
        })
        .collect()
}

/// One batch of `STEPS` learning steps along the trajectory; reward 1 every 97th step, episodes
/// of `EPISODE` steps. Sarsa chooses the next action before its update and bootstraps on it;
/// Q-learning chooses it after (an exploratory choice may cut the traces).
fn run(learner: &mut dyn Learner, traj: &[Vec<f64>], rng: &mut ChaCha8Rng) -> usize {
    let sarsa = learner.q_config().sarsa;
    let mut acc = 0;
    let mut a = learner.act(&traj[0], rng).expect("valid input");
    for t in 0..STEPS {
        let r = if t % 97 == 96 { 1.0 } else { 0.0 };
        let end = t % EPISODE == EPISODE - 1;
        let (x, xn) = (traj[t].as_slice(), traj[t + 1].as_slice());
        let b = if sarsa {
            let b = learner.act(xn, rng).expect("valid input");
            learner.update_sarsa(x, a, r, (!end).then_some((xn, b))).expect("valid input");
            b
        } else {
            learner.update(x, a, r, (!end).then_some(xn)).expect("valid input");
            learner.act(xn, rng).expect("valid input")
        };
        if end {
            learner.end_episode();
        }
        acc += a;
        a = b;
    }
    acc
}

fn learners(data: &[Vec<f64>]) -> Vec<(String, Box<dyn Learner>)> {
    let rng = ChaCha8Rng::seed_from_u64(3);
    let base = QConfig::default();
    let traced = QConfig { lambda: 0.8, ..QConfig::default() };
    let sarsa = QConfig { sarsa: true, ..traced.clone() };
    let bins4 = BinQuantizer::fit_rows(&BinConfig { bins_per_dim: 6, leading_dims: Some(4) }, data)
        .expect("bins");
    let bins12 = BinQuantizer::fit_rows(&BinConfig { bins_per_dim: 3, leading_dims: None }, data)
        .expect("bins");
    let km = |k| {
        KMeansQuantizer::fit_rows(
            &KMeansConfig { k, max_iter: 30, leading_dims: None },
            data,
            &mut rng.clone(),
        )
        .expect("k-means")
    };
    let (km64, km256) = (km(64), km(256));
    let tiles = TileCoder::fit_rows(
        &TileConfig {
            n_tilings: 8,
            tiles_per_dim: 4,
            leading_dims: None,
            memory_size: 1 << 16,
            ..TileConfig::default()
        },
        data,
    )
    .expect("tiles");
    let boxed = |l: Box<dyn Learner>| l;
    vec![
        (
            "tabular_bins_6x4d".into(),
            boxed(Box::new(TabularQ::new(bins4, ACTIONS, base.clone()).expect("learner"))),
        ),
        (
            "tabular_bins_3x12d".into(),
            boxed(Box::new(TabularQ::new(bins12, ACTIONS, base.clone()).expect("learner"))),
        ),
        (
            "tabular_kmeans64".into(),
            boxed(Box::new(TabularQ::new(km64, ACTIONS, base.clone()).expect("learner"))),
        ),
        (
            "tabular_kmeans256".into(),
            boxed(Box::new(TabularQ::new(km256.clone(), ACTIONS, base.clone()).expect("learner"))),
        ),
        (
            "tabular_kmeans256_lambda0.8".into(),
            boxed(Box::new(
                TabularQ::new(km256.clone(), ACTIONS, traced.clone()).expect("learner"),
            )),
        ),
        (
            "tabular_kmeans256_sarsa0.8".into(),
            boxed(Box::new(TabularQ::new(km256, ACTIONS, sarsa.clone()).expect("learner"))),
        ),
        (
            "linear_tiles8_hashed".into(),
            boxed(Box::new(LinearTileQ::new(tiles.clone(), ACTIONS, base).expect("learner"))),
        ),
        (
            "linear_tiles8_hashed_lambda0.8".into(),
            boxed(Box::new(LinearTileQ::new(tiles.clone(), ACTIONS, traced).expect("learner"))),
        ),
        (
            "linear_tiles8_hashed_sarsa0.8".into(),
            boxed(Box::new(LinearTileQ::new(tiles, ACTIONS, sarsa).expect("learner"))),
        ),
    ]
}

fn bench_steps(c: &mut Criterion) {
    let data = trajectory(5000, 1);
    let traj = trajectory(STEPS + 1, 2);
    let mut group = c.benchmark_group("learning_step_12d");
    group.throughput(Throughput::Elements(STEPS as u64));
    for (name, mut learner) in learners(&data) {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        group.bench_function(BenchmarkId::from_parameter(name), |b| {
            b.iter(|| run(learner.as_mut(), black_box(&traj), &mut rng))
        });
    }
    group.finish();
}

fn bench_kmeans_fit(c: &mut Criterion) {
    let data = trajectory(5000, 1);
    let mut group = c.benchmark_group("kmeans_fit_12d");
    group.sample_size(10);
    group.throughput(Throughput::Elements(data.len() as u64));
    for &k in &[64usize, 256] {
        let cfg = KMeansConfig { k, max_iter: 30, leading_dims: None };
        group.bench_with_input(BenchmarkId::new("n5000", k), &cfg, |b, cfg| {
            b.iter(|| {
                let mut rng = ChaCha8Rng::seed_from_u64(3);
                KMeansQuantizer::fit_rows(cfg, black_box(&data), &mut rng).expect("k-means")
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_steps, bench_kmeans_fit);
criterion_main!(benches);
