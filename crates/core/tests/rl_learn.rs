//! Q-learning on small MDPs with known optimal values, exploration policies, eligibility traces,
//! determinism and input validation of the learners.

use cvasoccer_core::Error;
use cvasoccer_core::rl::{
    BinConfig, BinQuantizer, Exploration, KMeansConfig, KMeansQuantizer, Learner, LinearTileQ,
    QConfig, Quantizer, TabularQ, TileCoder, TileConfig,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A chain of `N` states with actions left / stay / right. Right from the last state pays 1 and
/// ends the episode; left from the first pays 0.5 and ends it; every other move pays 0.
const N: usize = 5;
const LEFT: usize = 0;
const STAY: usize = 1;
const RIGHT: usize = 2;
const GAMMA: f64 = 0.9;

fn chain_step(s: usize, a: usize) -> (f64, Option<usize>) {
    match a {
        LEFT if s == 0 => (0.5, None),
        LEFT => (0.0, Some(s - 1)),
        RIGHT if s == N - 1 => (1.0, None),
        RIGHT => (0.0, Some(s + 1)),
        _ => (0.0, Some(s)),
    }
}

/// Q* by value iteration, independent of the learner.
fn chain_q_star() -> Vec<[f64; 3]> {
    let mut q = vec![[0.0; 3]; N];
    for _ in 0..1000 {
        let v: Vec<f64> = q.iter().map(|r| r.iter().copied().fold(f64::MIN, f64::max)).collect();
        for s in 0..N {
            for a in 0..3 {
                let (r, next) = chain_step(s, a);
                q[s][a] = r + next.map_or(0.0, |n| GAMMA * v[n]);
            }
        }
    }
    q
}

fn chain_learner(config: QConfig) -> TabularQ<BinQuantizer> {
    let data: Vec<Vec<f64>> = (0..10 * N).map(|i| vec![(i % N) as f64]).collect();
    let q =
        BinQuantizer::fit_rows(&BinConfig { bins_per_dim: N, leading_dims: None }, &data).unwrap();
    assert_eq!(q.n_states(), N);
    TabularQ::new(q, 3, config).unwrap()
}

/// Runs `episodes` episodes from uniformly random start states (at most 50 steps each).
fn run_chain(learner: &mut dyn Learner, episodes: usize, rng: &mut ChaCha8Rng) {
    for _ in 0..episodes {
        let mut s = rng.random_range(0..N);
        for _ in 0..50 {
            let x = [s as f64];
            let a = learner.act(&x, rng).unwrap();
            let (r, next) = chain_step(s, a);
            match next {
                Some(n) => {
                    learner.update(&x, a, r, Some(&[n as f64])).unwrap();
                    s = n;
                }
                None => {
                    learner.update(&x, a, r, None).unwrap();
                    break;
                }
            }
        }
        learner.end_episode();
    }
}

fn max_error(learner: &dyn Learner) -> f64 {
    let q_star = chain_q_star();
    let mut err: f64 = 0.0;
    for s in 0..N {
        let q = learner.q_values(&[s as f64]).unwrap();
        for a in 0..3 {
            err = err.max((q[a] - q_star[s][a]).abs());
        }
    }
    err
}

#[test]
fn chain_q_star_is_what_the_closed_form_says() {
    // V*(s) = γ^(N−1−s) (going right beats 0.5 at the left end: 0.9⁴ = 0.6561).
    let q = chain_q_star();
    for s in 0..N {
        assert!((q[s][RIGHT] - GAMMA.powi((N - 1 - s) as i32)).abs() < 1e-12);
    }
    assert!((q[0][LEFT] - 0.5).abs() < 1e-12);
    assert!((q[2][STAY] - GAMMA * 0.81).abs() < 1e-12);
}

#[test]
fn one_step_q_learning_converges_to_q_star() {
    let config = QConfig {
        alpha: 0.5,
        gamma: GAMMA,
        epsilon_start: 1.0,
        epsilon_end: 1.0,
        ..QConfig::default()
    };
    let mut learner = chain_learner(config);
    let mut r = rng(1);
    run_chain(&mut learner, 5, &mut r);
    let early = max_error(&learner);
    run_chain(&mut learner, 1995, &mut r);
    let err = max_error(&learner);
    assert!(err < 1e-6, "max |Q − Q*| = {err}");
    assert!(early > err, "no progress: {early} then {err}");
    for s in 0..N {
        assert_eq!(learner.greedy(&[s as f64]).unwrap(), RIGHT, "state {s}");
    }
    assert_eq!(learner.episode(), 2000);
    assert!(learner.visits().iter().all(|&v| v > 0));
}

#[test]
fn watkins_q_lambda_converges_to_q_star() {
    let config = QConfig {
        alpha: 0.3,
        gamma: GAMMA,
        lambda: 0.8,
        epsilon_start: 0.5,
        epsilon_end: 0.3,
        epsilon_decay_episodes: 1000,
        ..QConfig::default()
    };
    let mut learner = chain_learner(config);
    run_chain(&mut learner, 3000, &mut rng(2));
    let err = max_error(&learner);
    assert!(err < 1e-4, "max |Q − Q*| = {err}");
}

#[test]
fn boltzmann_exploration_converges_to_q_star() {
    let config = QConfig {
        alpha: 0.3,
        gamma: GAMMA,
        exploration: Exploration::Boltzmann,
        temperature_start: 1.0,
        temperature_end: 0.2,
        temperature_decay_episodes: 1000,
        ..QConfig::default()
    };
    let mut learner = chain_learner(config);
    run_chain(&mut learner, 3000, &mut rng(3));
    let err = max_error(&learner);
    assert!(err < 1e-4, "max |Q − Q*| = {err}");
    for s in 0..N {
        assert_eq!(learner.greedy(&[s as f64]).unwrap(), RIGHT);
    }
}

/// One state (a single bin), so the test sets and reads action values directly.
fn one_state(n_actions: usize, config: QConfig) -> TabularQ<BinQuantizer> {
    let q =
        BinQuantizer::fit_rows(&BinConfig { bins_per_dim: 1, leading_dims: None }, &[vec![0.0]])
            .unwrap();
    TabularQ::new(q, n_actions, config).unwrap()
}

fn action_frequencies(l: &mut TabularQ<BinQuantizer>, draws: usize, seed: u64) -> Vec<f64> {
    let mut r = rng(seed);
    let mut counts = vec![0usize; l.n_actions()];
    for _ in 0..draws {
        counts[l.act(&[0.0], &mut r).unwrap()] += 1;
    }
    counts.iter().map(|&c| c as f64 / draws as f64).collect()
}

#[test]
fn epsilon_greedy_and_boltzmann_choose_with_the_right_frequencies() {
    let eps = QConfig { alpha: 1.0, epsilon_start: 0.5, epsilon_end: 0.5, ..QConfig::default() };
    let mut l = one_state(2, eps);
    l.update(&[0.0], 1, 1.0, None).unwrap();
    assert_eq!(l.q_row(&[0.0]).unwrap(), &[0.0, 1.0]);
    // Greedy 1 with probability 1 − ε + ε/2 = 0.75.
    let f = action_frequencies(&mut l, 20_000, 1);
    assert!((f[1] - 0.75).abs() < 0.015, "{f:?}");

    let boltz = QConfig {
        alpha: 1.0,
        exploration: Exploration::Boltzmann,
        temperature_start: 0.5,
        temperature_end: 0.5,
        ..QConfig::default()
    };
    let mut l = one_state(2, boltz);
    l.update(&[0.0], 1, 1.0, None).unwrap();
    let p1 = 2f64.exp() / (1.0 + 2f64.exp()); // e^(1/τ) / (1 + e^(1/τ)), τ = 0.5
    let f = action_frequencies(&mut l, 20_000, 2);
    assert!((f[1] - p1).abs() < 0.015, "{f:?} vs {p1}");
}

#[test]
fn ties_are_broken_by_the_generator_or_by_the_lowest_index() {
    let greedy_only = QConfig { epsilon_start: 0.0, epsilon_end: 0.0, ..QConfig::default() };
    let mut l = one_state(3, greedy_only.clone());
    let f = action_frequencies(&mut l, 9000, 3);
    for p in &f {
        assert!((p - 1.0 / 3.0).abs() < 0.02, "{f:?}");
    }
    assert_eq!(l.greedy(&[0.0]).unwrap(), 0);
    let mut l = one_state(3, QConfig { random_ties: false, ..greedy_only });
    assert_eq!(action_frequencies(&mut l, 100, 4), vec![1.0, 0.0, 0.0]);
}

#[test]
fn schedules_are_linear_over_episodes() {
    let c = QConfig {
        epsilon_start: 0.5,
        epsilon_end: 0.1,
        epsilon_decay_episodes: 100,
        temperature_start: 2.0,
        temperature_end: 1.0,
        temperature_decay_episodes: 10,
        ..QConfig::default()
    };
    assert_eq!(c.epsilon(0), 0.5);
    assert!((c.epsilon(50) - 0.3).abs() < 1e-15);
    assert!((c.epsilon(100) - 0.1).abs() < 1e-15);
    assert!((c.epsilon(10_000) - 0.1).abs() < 1e-15);
    assert_eq!(c.temperature(5), 1.5);
    assert_eq!(QConfig { epsilon_decay_episodes: 0, ..c.clone() }.epsilon(0), 0.1);
    // α is constant unless an end value is given.
    assert_eq!(c.alpha(10_000), c.alpha);
    let a = QConfig { alpha: 0.1, alpha_end: Some(0.01), alpha_decay_episodes: 90, ..c };
    assert_eq!(a.alpha(0), 0.1);
    assert!((a.alpha(45) - 0.055).abs() < 1e-15);
    assert!((a.alpha(90) - 0.01).abs() < 1e-15);
    assert!((a.alpha(1000) - 0.01).abs() < 1e-15);
}

/// The learning rate of an update is the scheduled one: a single-state problem with reward 1
/// and no bootstrap moves Q by α(e)·(1 − Q) in episode e.
#[test]
fn updates_use_the_scheduled_learning_rate() {
    let rows = vec![vec![0.0], vec![1.0]];
    let q =
        BinQuantizer::fit_rows(&BinConfig { bins_per_dim: 1, leading_dims: None }, &rows).unwrap();
    let cfg =
        QConfig { alpha: 0.5, alpha_end: Some(0.1), alpha_decay_episodes: 2, ..QConfig::default() };
    let mut l = TabularQ::new(q, 1, cfg).unwrap();
    let mut expected = 0.0;
    for (e, alpha) in [0.5, 0.3, 0.1, 0.1].into_iter().enumerate() {
        l.update(&[0.0], 0, 1.0, None).unwrap();
        expected += alpha * (1.0 - expected);
        assert!((l.table()[0] - expected).abs() < 1e-15, "episode {e}");
        l.end_episode();
    }
}

/// A single-action chain 0 → 1 → 2 → end with reward 1 at the end: the traces give the exact
/// credit α · (γλ)^k to the state k steps before the reward.
#[test]
fn eligibility_traces_assign_exact_credit() {
    for (lambda, expected) in
        [(0.0, [0.0, 0.0, 0.5]), (1.0, [0.5, 0.5, 0.5]), (0.5, [0.125, 0.25, 0.5])]
    {
        let data: Vec<Vec<f64>> = (0..3).map(|i| vec![f64::from(i)]).collect();
        let q = BinQuantizer::fit_rows(&BinConfig { bins_per_dim: 3, leading_dims: None }, &data)
            .unwrap();
        let cfg = QConfig { alpha: 0.5, gamma: 1.0, lambda, ..QConfig::default() };
        let mut l = TabularQ::new(q, 1, cfg).unwrap();
        let mut r = rng(0);
        for s in 0..3 {
            let x = [f64::from(s)];
            let a = l.act(&x, &mut r).unwrap();
            let next = (s < 2).then(|| [f64::from(s + 1)]);
            let reward = if s == 2 { 1.0 } else { 0.0 };
            l.update(&x, a, reward, next.as_ref().map(|n| &n[..])).unwrap();
        }
        l.end_episode();
        assert_eq!(l.table(), &expected, "lambda {lambda}");
    }
}

/// Two states, two actions, ε = 1 (every action drawn at random), α = 0.5, γ = λ = 0.9. Makes
/// action 0 the greedy one in state 1 (Q(1, 0) = 0.9), takes a random action `a0` in state 0
/// towards state 1, then draws until the exploratory action 1 comes up in state 1 and ends with
/// reward 1. Returns `(Q(0, a0) after its own update, Q(0, a0) at the end, Q(1, 1) at the end)`.
fn reward_after_an_exploratory_action(cut_traces: bool) -> (f64, f64, f64) {
    let data: Vec<Vec<f64>> = (0..2).map(|i| vec![f64::from(i)]).collect();
    let q =
        BinQuantizer::fit_rows(&BinConfig { bins_per_dim: 2, leading_dims: None }, &data).unwrap();
    let cfg = QConfig {
        alpha: 0.5,
        gamma: 0.9,
        lambda: 0.9,
        epsilon_start: 1.0,
        epsilon_end: 1.0,
        cut_traces,
        ..QConfig::default()
    };
    let mut l = TabularQ::new(q, 2, cfg).unwrap();
    l.update(&[1.0], 0, 1.8, None).unwrap();
    l.end_episode();
    let mut r = rng(5);
    let a0 = l.act(&[0.0], &mut r).unwrap();
    l.update(&[0.0], a0, 0.0, Some(&[1.0])).unwrap();
    let after_first = l.q_row(&[0.0]).unwrap()[a0];
    while l.act(&[1.0], &mut r).unwrap() != 1 {}
    l.update(&[1.0], 1, 1.0, None).unwrap();
    (after_first, l.q_row(&[0.0]).unwrap()[a0], l.q_row(&[1.0]).unwrap()[1])
}

/// Watkins' Q(λ): an exploratory action cuts the traces, so earlier pairs get no credit for what
/// follows it.
#[test]
fn exploratory_action_cuts_the_traces() {
    let alpha = 0.5;
    let (after_first, last, q11) = reward_after_an_exploratory_action(true);
    assert!((after_first - alpha * 0.9 * 0.9).abs() < 1e-15);
    assert_eq!(q11, alpha);
    assert_eq!(last, after_first, "trace was not cut");
}

/// Peng's "naive" Q(λ) (`cut_traces: false`): the same exploratory action leaves the traces, so
/// the earlier pair gets its discounted share α·δ·γλ of the reward.
#[test]
fn naive_q_lambda_keeps_the_traces_over_exploration() {
    let alpha = 0.5;
    let (after_first, last, q11) = reward_after_an_exploratory_action(false);
    assert_eq!(q11, alpha);
    let expected = after_first + alpha * 1.0 * 0.9 * 0.9;
    assert!((last - expected).abs() < 1e-12, "trace was cut");
}

#[test]
fn optimistic_initial_values_fill_the_table() {
    let l = chain_learner(QConfig { initial_q: 2.0, ..QConfig::default() });
    assert!(l.table().iter().all(|&v| v == 2.0));
    let rows: Vec<Vec<f64>> = (0..50).map(|i| vec![f64::from(i)]).collect();
    let coder = TileCoder::fit_rows(&TileConfig::default(), &rows).unwrap();
    let l = LinearTileQ::new(coder, 3, QConfig { initial_q: 2.0, ..QConfig::default() }).unwrap();
    let q = l.q_values(&[10.0]).unwrap();
    assert!(q.iter().all(|&v| (v - 2.0).abs() < 1e-12), "{q:?}");
}

/// A noisy two-dimensional view of the chain, for the determinism tests.
fn noisy_chain_run(learner: &mut dyn Learner, seed: u64) {
    let mut r = rng(seed);
    for _ in 0..200 {
        let mut s = r.random_range(0..N);
        let mut x = vec![s as f64 + r.random_range(-0.2..0.2), r.random_range(-1.0..1.0)];
        for _ in 0..30 {
            let a = learner.act(&x, &mut r).unwrap();
            let (rew, next) = chain_step(s, a);
            let Some(n) = next else {
                learner.update(&x, a, rew, None).unwrap();
                break;
            };
            let xn = vec![n as f64 + r.random_range(-0.2..0.2), r.random_range(-1.0..1.0)];
            learner.update(&x, a, rew, Some(&xn)).unwrap();
            (s, x) = (n, xn);
        }
        learner.end_episode();
    }
}

fn noisy_data(seed: u64) -> Vec<Vec<f64>> {
    let mut r = rng(seed);
    (0..300)
        .map(|i| vec![(i % N) as f64 + r.random_range(-0.2..0.2), r.random_range(-1.0..1.0)])
        .collect()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn fnv(v: &[f64]) -> u64 {
    v.iter().fold(0xcbf2_9ce4_8422_2325, |h, x| (h ^ x.to_bits()).wrapping_mul(0x0100_0000_01b3))
}

fn kmeans_learner(seed: u64) -> TabularQ<KMeansQuantizer> {
    let cfg = KMeansConfig { k: 12, max_iter: 50, leading_dims: None };
    let q = KMeansQuantizer::fit_rows(&cfg, &noisy_data(seed), &mut rng(seed)).unwrap();
    TabularQ::new(q, 3, QConfig { lambda: 0.6, ..QConfig::default() }).unwrap()
}

fn tile_learner(seed: u64) -> LinearTileQ {
    let cfg = TileConfig {
        n_tilings: 4,
        tiles_per_dim: 5,
        leading_dims: None,
        memory_size: 64,
        ..TileConfig::default()
    };
    let coder = TileCoder::fit_rows(&cfg, &noisy_data(seed)).unwrap();
    assert!(coder.is_hashed());
    LinearTileQ::new(coder, 3, QConfig { lambda: 0.6, ..QConfig::default() }).unwrap()
}

#[test]
fn same_seed_gives_identical_q_tables() {
    let (mut a, mut b, mut c) = (kmeans_learner(7), kmeans_learner(7), kmeans_learner(7));
    noisy_chain_run(&mut a, 1);
    noisy_chain_run(&mut b, 1);
    noisy_chain_run(&mut c, 2);
    assert_eq!(bits(a.table()), bits(b.table()));
    assert_ne!(bits(a.table()), bits(c.table()));
    assert!(a.table().iter().any(|&v| v != 0.0));

    let (mut a, mut b, mut c) = (tile_learner(7), tile_learner(7), tile_learner(7));
    noisy_chain_run(&mut a, 1);
    noisy_chain_run(&mut b, 1);
    noisy_chain_run(&mut c, 2);
    assert_eq!(bits(a.weights()), bits(b.weights()));
    assert_ne!(bits(a.weights()), bits(c.weights()));
}

/// Golden hash of the Q-table bits of a seeded run: changes only if the learning arithmetic,
/// the quantizer or the use of the generator change.
#[test]
fn seeded_run_matches_its_golden_hash() {
    let mut l = kmeans_learner(11);
    noisy_chain_run(&mut l, 11);
    let h = fnv(l.table());
    assert_eq!(h, GOLDEN, "Q-table hash {h:#018x}");
}

const GOLDEN: u64 = 0x7cfe_bbea_2c80_8016;

#[test]
fn learners_reject_bad_input() {
    let mut l = chain_learner(QConfig::default());
    let mut r = rng(0);
    assert!(matches!(l.act(&[0.0, 1.0], &mut r), Err(Error::DimensionMismatch { .. })));
    assert!(matches!(l.greedy(&[f64::NAN]), Err(Error::NonFinite { .. })));
    assert!(matches!(l.q_values(&[]), Err(Error::DimensionMismatch { .. })));
    assert!(matches!(
        l.update(&[0.0], 3, 0.0, None),
        Err(Error::InvalidParameter { name: "action", .. })
    ));
    assert!(matches!(
        l.update(&[0.0], 0, f64::NAN, None),
        Err(Error::InvalidParameter { name: "reward", .. })
    ));
    assert!(matches!(
        l.update(&[0.0], 0, 0.0, Some(&[f64::INFINITY])),
        Err(Error::NonFinite { .. })
    ));
    // Nothing was learned from the rejected calls.
    assert!(l.table().iter().all(|&v| v == 0.0));

    let rows: Vec<Vec<f64>> = (0..20).map(|i| vec![f64::from(i), 1.0]).collect();
    let coder = TileCoder::fit_rows(&TileConfig::default(), &rows).unwrap();
    let mut t = LinearTileQ::new(coder.clone(), 2, QConfig::default()).unwrap();
    assert!(matches!(t.act(&[0.0], &mut r), Err(Error::DimensionMismatch { .. })));
    assert!(matches!(t.update(&[0.0, 1.0], 2, 0.0, None), Err(Error::InvalidParameter { .. })));
    assert!(matches!(
        t.update(&[0.0, 1.0], 0, 0.0, Some(&[1.0])),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(matches!(
        LinearTileQ::new(coder, 0, QConfig::default()),
        Err(Error::InvalidParameter { name: "n_actions", .. })
    ));
    let q = BinQuantizer::fit_rows(&BinConfig::default(), &rows).unwrap();
    assert!(matches!(
        TabularQ::new(q, 0, QConfig::default()),
        Err(Error::InvalidParameter { name: "n_actions", .. })
    ));
}

#[test]
fn config_validation_names_the_bad_field() {
    assert!(QConfig::default().validate().is_ok());
    let d = QConfig::default;
    for (c, name) in [
        (QConfig { alpha: 0.0, ..d() }, "alpha"),
        (QConfig { alpha: 1.5, ..d() }, "alpha"),
        (QConfig { gamma: -0.1, ..d() }, "gamma"),
        (QConfig { gamma: f64::NAN, ..d() }, "gamma"),
        (QConfig { lambda: 1.1, ..d() }, "lambda"),
        (QConfig { initial_q: f64::INFINITY, ..d() }, "initial_q"),
        (QConfig { epsilon_start: 2.0, ..d() }, "epsilon_start"),
        (QConfig { epsilon_end: -1.0, ..d() }, "epsilon_end"),
        (QConfig { temperature_start: 0.0, ..d() }, "temperature_start"),
        (QConfig { temperature_end: -1.0, ..d() }, "temperature_end"),
        (QConfig { trace_threshold: 1.0, ..d() }, "trace_threshold"),
        (QConfig { alpha_end: Some(0.0), ..d() }, "alpha_end"),
        (QConfig { alpha_end: Some(f64::NAN), ..d() }, "alpha_end"),
    ] {
        let e = c.validate().unwrap_err();
        assert!(matches!(e, Error::InvalidParameter { name: n, .. } if n == name), "{e}");
        let rows = vec![vec![0.0], vec![1.0]];
        let q = BinQuantizer::fit_rows(&BinConfig::default(), &rows).unwrap();
        assert!(TabularQ::new(q, 2, c).is_err());
    }
}

#[test]
fn learners_and_configs_round_trip_through_json() {
    let c = QConfig { lambda: 0.3, exploration: Exploration::Boltzmann, ..QConfig::default() };
    let back: QConfig = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
    assert_eq!(back, c);
    let partial: QConfig = serde_json::from_str(r#"{"alpha": 0.25}"#).unwrap();
    assert_eq!(partial, QConfig { alpha: 0.25, ..QConfig::default() });

    let mut l = kmeans_learner(3);
    noisy_chain_run(&mut l, 3);
    let json = serde_json::to_string(&l).unwrap();
    let back: TabularQ<KMeansQuantizer> = serde_json::from_str(&json).unwrap();
    assert_eq!(back.episode(), l.episode());
    for (a, b) in back.table().iter().zip(l.table()) {
        assert!((a - b).abs() <= 1e-15 * b.abs().max(1.0));
    }
    // A table that does not fit the quantizer is refused.
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["q"].as_array_mut().unwrap().pop();
    assert!(serde_json::from_value::<TabularQ<KMeansQuantizer>>(v).is_err());

    let mut t = tile_learner(3);
    noisy_chain_run(&mut t, 3);
    let back: LinearTileQ = serde_json::from_str(&serde_json::to_string(&t).unwrap()).unwrap();
    let x = [2.0, 0.1];
    assert_eq!(back.greedy(&x).unwrap(), t.greedy(&x).unwrap());
}

/// A snapshot of the values brings back the policy it was taken from, and nothing else: the
/// episode count goes on, and a wrong snapshot is refused without touching the values.
#[test]
fn value_snapshots_restore_the_greedy_policy() {
    fn check(learner: &mut dyn Learner) {
        noisy_chain_run(learner, 3);
        let snapshot = learner.values().to_vec();
        let inputs: Vec<Vec<f64>> = noisy_data(9).into_iter().take(40).collect();
        let q_before: Vec<Vec<f64>> = inputs.iter().map(|x| learner.q_values(x).unwrap()).collect();
        noisy_chain_run(learner, 4);
        assert_ne!(bits(learner.values()), bits(&snapshot), "more training moved no value");
        assert_eq!(learner.episode(), 400);
        learner.set_values(&snapshot).unwrap();
        assert_eq!(bits(learner.values()), bits(&snapshot));
        assert_eq!(learner.episode(), 400);
        for (x, q) in inputs.iter().zip(&q_before) {
            assert_eq!(bits(&learner.q_values(x).unwrap()), bits(q));
        }
        let n = snapshot.len();
        assert!(matches!(
            learner.set_values(&snapshot[..n - 1]),
            Err(Error::DimensionMismatch { expected, got, .. }) if expected == n && got == n - 1
        ));
        let mut bad = snapshot.clone();
        bad[n / 2] = f64::NAN;
        assert!(matches!(
            learner.set_values(&bad),
            Err(Error::NonFinite { row, .. }) if row == n / 2
        ));
        assert_eq!(bits(learner.values()), bits(&snapshot));
    }
    check(&mut kmeans_learner(5));
    check(&mut tile_learner(5));
}

/// Q^π of the uniformly random policy on the chain, by iterative policy evaluation.
fn chain_q_random() -> Vec<[f64; 3]> {
    let mut q = vec![[0.0; 3]; N];
    for _ in 0..2000 {
        let v: Vec<f64> = q.iter().map(|r| r.iter().sum::<f64>() / 3.0).collect();
        for s in 0..N {
            for a in 0..3 {
                let (r, next) = chain_step(s, a);
                q[s][a] = r + next.map_or(0.0, |n| GAMMA * v[n]);
            }
        }
    }
    q
}

/// As [`run_chain`], with Sarsa updates: the next action is chosen before the update.
fn run_chain_sarsa(learner: &mut dyn Learner, episodes: usize, rng: &mut ChaCha8Rng) {
    for _ in 0..episodes {
        let mut s = rng.random_range(0..N);
        let mut a = learner.act(&[s as f64], rng).unwrap();
        for _ in 0..50 {
            let x = [s as f64];
            let (r, next) = chain_step(s, a);
            let Some(n) = next else {
                learner.update_sarsa(&x, a, r, None).unwrap();
                break;
            };
            let b = learner.act(&[n as f64], rng).unwrap();
            learner.update_sarsa(&x, a, r, Some((&[n as f64], b))).unwrap();
            (s, a) = (n, b);
        }
        learner.end_episode();
    }
}

/// Sarsa learns the values of the policy it follows: under uniformly random actions, Q^π of
/// that policy, not Q* (which Q-learning finds from the same behaviour).
#[test]
fn sarsa_learns_the_values_of_the_policy_it_follows() {
    let q_pi = chain_q_random();
    let q_star = chain_q_star();
    // The two differ enough to tell apart: the random walk rarely reaches the right end.
    assert!(q_star[0][RIGHT] - q_pi[0][RIGHT] > 0.2, "{:?} {:?}", q_star[0], q_pi[0]);
    for lambda in [0.0, 0.7] {
        let config = QConfig {
            alpha: 0.2,
            alpha_end: Some(0.002),
            alpha_decay_episodes: 20_000,
            gamma: GAMMA,
            lambda,
            epsilon_start: 1.0,
            epsilon_end: 1.0,
            cut_traces: true,
            sarsa: true,
            ..QConfig::default()
        };
        let mut learner = chain_learner(config);
        run_chain_sarsa(&mut learner, 20_000, &mut rng(5));
        let mut err: f64 = 0.0;
        for s in 0..N {
            let q = learner.q_values(&[s as f64]).unwrap();
            for a in 0..3 {
                err = err.max((q[a] - q_pi[s][a]).abs());
            }
        }
        assert!(err < 0.03, "λ {lambda}: max |Q − Q^π| = {err}");
        assert!(max_error(&learner) > 0.15, "λ {lambda}: Sarsa found Q*");
    }
}

/// One Sarsa step bootstraps on the given next action, one Q-learning step on the best.
#[test]
fn sarsa_and_q_learning_steps_differ_only_in_the_bootstrap() {
    let config = QConfig { alpha: 1.0, gamma: 0.5, ..QConfig::default() };
    let mut l = chain_learner(config);
    let mut values = vec![0.0; N * 3];
    values[3..6].copy_from_slice(&[0.2, 0.6, 0.4]); // state 1
    l.set_values(&values).unwrap();
    l.update_sarsa(&[0.0], RIGHT, 0.1, Some((&[1.0], LEFT))).unwrap();
    assert!((l.q_values(&[0.0]).unwrap()[RIGHT] - (0.1 + 0.5 * 0.2)).abs() < 1e-12);
    l.update(&[0.0], RIGHT, 0.1, Some(&[1.0])).unwrap();
    assert!((l.q_values(&[0.0]).unwrap()[RIGHT] - (0.1 + 0.5 * 0.6)).abs() < 1e-12);
    l.update_sarsa(&[0.0], STAY, 0.3, None).unwrap();
    assert!((l.q_values(&[0.0]).unwrap()[STAY] - 0.3).abs() < 1e-12);
    let before = l.values().to_vec();
    assert!(matches!(
        l.update_sarsa(&[0.0], RIGHT, 0.1, Some((&[1.0], 3))),
        Err(Error::InvalidParameter { name: "next action", .. })
    ));
    assert_eq!(bits(l.values()), bits(&before));

    let mut t = tile_learner(3);
    noisy_chain_run(&mut t, 3);
    let x = [1.0, 0.0];
    let xn = [2.0, 0.0];
    let qn = t.q_values(&xn).unwrap();
    let (best, low) = (qn.iter().copied().fold(f64::MIN, f64::max), qn[0].min(qn[1]).min(qn[2]));
    let low_action = qn.iter().position(|&v| v == low).unwrap();
    let snapshot = t.values().to_vec();
    let q0 = t.q_values(&x).unwrap()[RIGHT];
    t.update_sarsa(&x, RIGHT, 0.0, Some((&xn, low_action))).unwrap();
    let sarsa_step = t.q_values(&x).unwrap()[RIGHT] - q0;
    t.set_values(&snapshot).unwrap();
    t.update(&x, RIGHT, 0.0, Some(&xn)).unwrap();
    let q_step = t.q_values(&x).unwrap()[RIGHT] - q0;
    // Both move Q(x, RIGHT) towards γ·(their bootstrap) by the same fraction α.
    let target = |b: f64| t.q_config().gamma * b - q0;
    assert!((sarsa_step / target(low) - q_step / target(best)).abs() < 1e-9);
    assert!(best > low && q_step > sarsa_step);
}

/// The noisy chain run with Sarsa updates: the learner's next action is chosen before its update.
fn noisy_chain_run_sarsa(learner: &mut dyn Learner, seed: u64) {
    let mut r = rng(seed);
    for _ in 0..200 {
        let mut s = r.random_range(0..N);
        let mut x = vec![s as f64 + r.random_range(-0.2..0.2), r.random_range(-1.0..1.0)];
        let mut a = learner.act(&x, &mut r).unwrap();
        for _ in 0..30 {
            let (rew, next) = chain_step(s, a);
            let Some(n) = next else {
                learner.update_sarsa(&x, a, rew, None).unwrap();
                break;
            };
            let xn = vec![n as f64 + r.random_range(-0.2..0.2), r.random_range(-1.0..1.0)];
            let b = learner.act(&xn, &mut r).unwrap();
            learner.update_sarsa(&x, a, rew, Some((&xn, b))).unwrap();
            (s, x, a) = (n, xn, b);
        }
        learner.end_episode();
    }
}

#[test]
fn seeded_tile_runs_match_their_golden_hashes() {
    // Golden hashes of the tile-coded learner's weights after a Q(λ) run and a Sarsa(λ) run
    // (labelled: they pin the TD step's arithmetic, which the tabular learner shares).
    let mut q = tile_learner(11);
    noisy_chain_run(&mut q, 11);
    let coder = tile_learner(11).coder().clone();
    let config = QConfig { lambda: 0.6, sarsa: true, ..QConfig::default() };
    let mut sarsa = LinearTileQ::new(coder, 3, config).unwrap();
    noisy_chain_run_sarsa(&mut sarsa, 11);
    let (hq, hs) = (fnv(q.values()), fnv(sarsa.values()));
    assert_eq!((hq, hs), GOLDEN_TILES, "weights hashes {hq:#018x} {hs:#018x}");
}

const GOLDEN_TILES: (u64, u64) = (0xb78c_8e81_aa82_2e45, 0x70e5_5adc_8181_4bd9);

#[test]
fn learn_step_is_sarsa_or_q_learning_as_configured() {
    // The learner owns the on/off-policy choice: learn_step with `sarsa` set is the Sarsa run,
    // without it the Q-learning run, weight for weight.
    let run = |sarsa: bool| {
        let l = tile_learner(11);
        let mut config = l.q_config().clone();
        config.sarsa = sarsa;
        let mut l = LinearTileQ::new(l.coder().clone(), 3, config).unwrap();
        let mut r = rng(11);
        for _ in 0..200 {
            let mut s = r.random_range(0..N);
            let mut x = vec![s as f64 + r.random_range(-0.2..0.2), r.random_range(-1.0..1.0)];
            let mut a = l.act(&x, &mut r).unwrap();
            for _ in 0..30 {
                let (rew, next) = chain_step(s, a);
                let xn = next
                    .map(|n| vec![n as f64 + r.random_range(-0.2..0.2), r.random_range(-1.0..1.0)]);
                let b = l.learn_step(&x, a, rew, xn.as_deref(), &mut r).unwrap();
                let (Some(n), Some(xn)) = (next, xn) else { break };
                assert_eq!(b.is_some(), sarsa);
                a = match b {
                    Some(b) => b,
                    None => l.act(&xn, &mut r).unwrap(),
                };
                (s, x) = (n, xn);
            }
            l.end_episode();
        }
        fnv(l.values())
    };
    assert_eq!((run(false), run(true)), GOLDEN_TILES);
}
