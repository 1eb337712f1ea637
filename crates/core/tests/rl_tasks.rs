//! A rolling-ball intercept task: the position of the ball alone does not say when to kick, the
//! position and the velocity do. Pins that (1) a learner on (pos, vel) clearly beats one on pos,
//! (2) the k-means quantizer matches or beats the quantile bins at the same state budget when
//! the features are redundant, as image features are, and (3) linear Q over tiles learns the
//! task too.

use cvasoccer_core::rl::{
    BinConfig, BinQuantizer, KMeansConfig, KMeansQuantizer, Learner, LinearTileQ, QConfig,
    TabularQ, TileCoder, TileConfig,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const DT: f64 = 0.05;
const ZONE: f64 = 0.15;
const MAX_STEPS: usize = 200;
const WAIT: usize = 0;
const KICK: usize = 1;

/// A ball rolling between walls at ±1 with constant speed; kicking ends the episode and succeeds
/// iff the ball is in the zone |p| < ZONE and rolls towards +x.
#[derive(Clone, Copy)]
struct Ball {
    p: f64,
    v: f64,
}

impl Ball {
    fn random(rng: &mut ChaCha8Rng) -> Self {
        let p = rng.random_range(-1.0..1.0);
        let speed = rng.random_range(0.5..1.0);
        let v = if rng.random::<bool>() { speed } else { -speed };
        Self { p, v }
    }

    fn roll(&mut self) {
        self.p += self.v * DT;
        if self.p > 1.0 {
            self.p = 2.0 - self.p;
            self.v = -self.v;
        } else if self.p < -1.0 {
            self.p = -2.0 - self.p;
            self.v = -self.v;
        }
    }

    fn success(&self) -> bool {
        self.p.abs() < ZONE && self.v > 0.0
    }
}

/// Observation builders: what the learner sees of the ball.
type Observe = fn(&Ball) -> Vec<f64>;

fn pos_only(b: &Ball) -> Vec<f64> {
    vec![b.p]
}

fn pos_vel(b: &Ball) -> Vec<f64> {
    vec![b.p, b.v]
}

/// Four redundant features of the two-dimensional state, as an image gives (a blob's centre,
/// its size and its motion all encode the same few quantities).
fn redundant(b: &Ball) -> Vec<f64> {
    vec![b.p, b.v, b.p + 0.3 * b.v, b.p - 0.3 * b.v]
}

/// Exploration data: random-walk rollouts of the ball.
fn exploration_data(observe: Observe, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut rows = Vec::new();
    for _ in 0..40 {
        let mut b = Ball::random(&mut rng);
        for _ in 0..50 {
            rows.push(observe(&b));
            b.roll();
        }
    }
    rows
}

fn train(learner: &mut dyn Learner, observe: Observe, episodes: usize, rng: &mut ChaCha8Rng) {
    for _ in 0..episodes {
        let mut b = Ball::random(rng);
        let mut x = observe(&b);
        for step in 0..MAX_STEPS {
            let a = learner.act(&x, rng).unwrap();
            if a == KICK {
                let r = if b.success() { 1.0 } else { 0.0 };
                learner.update(&x, a, r, None).unwrap();
                break;
            }
            assert_eq!(a, WAIT);
            b.roll();
            let xn = observe(&b);
            // A time-out is a truncation, not a terminal state: bootstrap.
            learner.update(&x, a, 0.0, Some(&xn)).unwrap();
            x = xn;
            if step + 1 == MAX_STEPS {
                break;
            }
        }
        learner.end_episode();
    }
}

/// Success rate of the greedy policy on fresh episodes.
fn success_rate(learner: &dyn Learner, observe: Observe, episodes: usize, seed: u64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut wins = 0;
    for _ in 0..episodes {
        let mut b = Ball::random(&mut rng);
        for _ in 0..MAX_STEPS {
            if learner.greedy(&observe(&b)).unwrap() == KICK {
                wins += usize::from(b.success());
                break;
            }
            b.roll();
        }
    }
    wins as f64 / episodes as f64
}

/// Optimistic initial values (1 = the largest return) make the learner try each action once in
/// each state before settling; with zero initial values a random kick ends most exploratory
/// episodes long before the rewarding states are reached.
fn config() -> QConfig {
    QConfig {
        alpha: 0.2,
        gamma: 0.98,
        lambda: 0.8,
        initial_q: 1.0,
        epsilon_start: 0.05,
        epsilon_end: 0.01,
        epsilon_decay_episodes: 1500,
        ..QConfig::default()
    }
}

const TRAIN: usize = 2000;
const EVAL: usize = 500;

fn run_bins(observe: Observe, bins: usize, seed: u64) -> f64 {
    let data = exploration_data(observe, seed);
    let q = BinQuantizer::fit_rows(&BinConfig { bins_per_dim: bins, leading_dims: None }, &data)
        .unwrap();
    let mut learner = TabularQ::new(q, 2, config()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 100);
    train(&mut learner, observe, TRAIN, &mut rng);
    success_rate(&learner, observe, EVAL, seed + 200)
}

fn run_kmeans(observe: Observe, k: usize, seed: u64) -> f64 {
    let data = exploration_data(observe, seed);
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 300);
    let cfg = KMeansConfig { k, max_iter: 50, leading_dims: None };
    let q = KMeansQuantizer::fit_rows(&cfg, &data, &mut rng).unwrap();
    let mut learner = TabularQ::new(q, 2, config()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 100);
    train(&mut learner, observe, TRAIN, &mut rng);
    success_rate(&learner, observe, EVAL, seed + 200)
}

fn run_tiles(observe: Observe, seed: u64) -> f64 {
    let data = exploration_data(observe, seed);
    let cfg = TileConfig {
        n_tilings: 8,
        tiles_per_dim: 8,
        leading_dims: None,
        memory_size: 4096,
        ..TileConfig::default()
    };
    let coder = TileCoder::fit_rows(&cfg, &data).unwrap();
    let mut learner = LinearTileQ::new(coder, 2, QConfig { alpha: 0.3, ..config() }).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 100);
    train(&mut learner, observe, TRAIN, &mut rng);
    success_rate(&learner, observe, EVAL, seed + 200)
}

const SEEDS: [u64; 5] = [1, 2, 3, 4, 5];

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn velocity_is_needed_to_intercept() {
    let with_vel: Vec<f64> = SEEDS.iter().map(|&s| run_bins(pos_vel, 10, s)).collect();
    let pos: Vec<f64> = SEEDS.iter().map(|&s| run_bins(pos_only, 10, s)).collect();
    eprintln!("pos+vel {with_vel:?}  pos {pos:?}");
    assert!(mean(&with_vel) > 0.85, "(pos, vel) learner succeeds only {with_vel:?}");
    assert!(mean(&pos) < 0.65, "pos-only learner cannot exceed ~0.6, got {pos:?}");
    assert!(mean(&with_vel) - mean(&pos) > 0.25, "gap too small: {with_vel:?} vs {pos:?}");
}

#[test]
fn kmeans_matches_or_beats_bins_at_the_same_budget() {
    // Budget 81 states: 3 bins on each of the 4 redundant features, or 81 codewords.
    let bins: Vec<f64> = SEEDS.iter().map(|&s| run_bins(redundant, 3, s)).collect();
    let km: Vec<f64> = SEEDS.iter().map(|&s| run_kmeans(redundant, 81, s)).collect();
    eprintln!("bins {bins:?}  kmeans {km:?}");
    assert!(mean(&km) >= mean(&bins) - 0.02, "k-means {km:?} worse than bins {bins:?}");
    assert!(mean(&km) > 0.9, "k-means learner succeeds only {km:?}");
}

#[test]
fn linear_tile_q_learns_to_intercept() {
    let rates: Vec<f64> = SEEDS.iter().map(|&s| run_tiles(pos_vel, s)).collect();
    eprintln!("tiles {rates:?}");
    assert!(mean(&rates) > 0.85, "tile-coded learner succeeds only {rates:?}");
}
