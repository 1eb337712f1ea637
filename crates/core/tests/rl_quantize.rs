//! Quantizer and tile-coder unit tests: quantile edges, constant dimensions, cluster recovery,
//! index ranges and input validation.

use cvasoccer_core::Error;
use cvasoccer_core::rl::{
    AnyQuantizer, BinConfig, BinQuantizer, KMeansConfig, KMeansQuantizer, MAX_STATES, Quantizer,
    QuantizerConfig, TileCoder, TileConfig, TileGroups,
};
use faer::MatRef;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

fn random_rows(n: usize, d: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut r = rng(seed);
    (0..n).map(|_| (0..d).map(|_| r.random_range(-3.0..3.0)).collect()).collect()
}

#[test]
fn bin_edges_are_the_data_quantiles() {
    // 0, 1, …, 99 in 4 bins: edges at the order statistics x(25), x(50), x(75).
    let rows: Vec<Vec<f64>> =
        (0..100).map(|i| vec![f64::from(i), f64::from(99 - i) * 2.0]).collect();
    let q =
        BinQuantizer::fit_rows(&BinConfig { bins_per_dim: 4, leading_dims: None }, &rows).unwrap();
    assert_eq!(q.edges()[0], vec![25.0, 50.0, 75.0]);
    assert_eq!(q.edges()[1], vec![50.0, 100.0, 150.0]);
    assert_eq!(q.n_states(), 16);
    // Equal counts: each bin of dimension 0 gets 25 of the 100 rows.
    let mut counts = [0; 4];
    for r in &rows {
        counts[q.quantize(r).unwrap() / 4] += 1;
    }
    assert_eq!(counts, [25; 4]);
    // A value on an edge goes to the upper bin; outside the range to the border bins.
    assert_eq!(q.quantize(&[25.0, 0.0]).unwrap(), 4);
    assert_eq!(q.quantize(&[24.99, 0.0]).unwrap(), 0);
    assert_eq!(q.quantize(&[-1e9, 1e9]).unwrap(), 3);
    assert_eq!(q.quantize(&[1e9, -1e9]).unwrap(), 12);
}

#[test]
fn bins_from_a_matrix_match_bins_from_rows() {
    let rows = random_rows(200, 3, 1);
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    let m = MatRef::from_row_major_slice(&flat, 200, 3);
    let cfg = BinConfig { bins_per_dim: 5, leading_dims: Some(2) };
    let a = BinQuantizer::fit(&cfg, m).unwrap();
    let b = BinQuantizer::fit_rows(&cfg, &rows).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.bins(), vec![5, 5]);
    assert_eq!(a.input_dim(), 3);
    assert_eq!(a.n_states(), 25);
}

#[test]
fn constant_dimension_gets_one_bin() {
    let rows: Vec<Vec<f64>> = (0..50).map(|i| vec![f64::from(i), 7.0]).collect();
    let q =
        BinQuantizer::fit_rows(&BinConfig { bins_per_dim: 5, leading_dims: None }, &rows).unwrap();
    assert_eq!(q.bins(), vec![5, 1]);
    assert_eq!(q.n_states(), 5);
    // The constant dimension does not change the state, even off its value.
    assert_eq!(q.quantize(&[30.0, 7.0]).unwrap(), q.quantize(&[30.0, -100.0]).unwrap());
    // Heavily tied data: only two distinct values give two bins.
    let tied: Vec<Vec<f64>> = (0..40).map(|i| vec![f64::from(i % 2)]).collect();
    let q =
        BinQuantizer::fit_rows(&BinConfig { bins_per_dim: 8, leading_dims: None }, &tied).unwrap();
    assert_eq!(q.bins(), vec![2]);
    assert_ne!(q.quantize(&[0.0]).unwrap(), q.quantize(&[1.0]).unwrap());
}

#[test]
fn kmeans_recovers_well_separated_clusters() {
    let truth = [[0.0, 0.0, 0.0], [10.0, 0.0, 5.0], [0.0, 10.0, -5.0], [10.0, 10.0, 0.0]];
    let mut r = rng(7);
    let mut rows = Vec::new();
    let mut labels = Vec::new();
    for i in 0..400 {
        let c = i % 4;
        rows.push(truth[c].iter().map(|&m| m + r.random_range(-0.5..0.5)).collect::<Vec<f64>>());
        labels.push(c);
    }
    let cfg = KMeansConfig { k: 4, max_iter: 100, leading_dims: None };
    let q = KMeansQuantizer::fit_rows(&cfg, &rows, &mut rng(3)).unwrap();
    // Each true cluster maps to a single codeword, and the four codewords differ.
    let mut state_of = [usize::MAX; 4];
    for (x, &c) in rows.iter().zip(&labels) {
        let s = q.quantize(x).unwrap();
        if state_of[c] == usize::MAX {
            state_of[c] = s;
        }
        assert_eq!(state_of[c], s, "cluster {c} split");
    }
    let mut distinct = state_of.to_vec();
    distinct.sort_unstable();
    distinct.dedup();
    assert_eq!(distinct.len(), 4);
    // The codewords sit at the cluster means (noise ±0.5 uniform, 100 points: error ≪ 0.2).
    let centres = q.centres();
    for c in 0..4 {
        for j in 0..3 {
            assert!((centres[state_of[c]][j] - truth[c][j]).abs() < 0.2, "{centres:?}");
        }
    }
    assert!(q.iterations() >= 1 && q.iterations() <= 100);
    // Inertia in standardised units: 400 points × 3 dims × var(U(-.5,.5)) / var(data) ≈ 400·3·(1/12)/25.
    assert!(q.inertia() > 0.0 && q.inertia() < 10.0, "inertia {}", q.inertia());
}

#[test]
fn kmeans_is_deterministic_given_the_seed() {
    let rows = random_rows(300, 4, 2);
    let cfg = KMeansConfig { k: 16, max_iter: 30, leading_dims: None };
    let a = KMeansQuantizer::fit_rows(&cfg, &rows, &mut rng(5)).unwrap();
    let b = KMeansQuantizer::fit_rows(&cfg, &rows, &mut rng(5)).unwrap();
    let c = KMeansQuantizer::fit_rows(&cfg, &rows, &mut rng(6)).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.centres(), c.centres());
}

#[test]
fn kmeans_copes_with_fewer_distinct_points_than_codewords() {
    let rows: Vec<Vec<f64>> = (0..30).map(|i| vec![f64::from(i % 3), 1.0]).collect();
    let cfg = KMeansConfig { k: 10, max_iter: 20, leading_dims: None };
    let q = KMeansQuantizer::fit_rows(&cfg, &rows, &mut rng(1)).unwrap();
    assert_eq!(q.n_states(), 10);
    assert!(q.inertia().abs() < 1e-20);
    assert!(q.centres().iter().flatten().all(|v| v.is_finite()));
}

#[test]
fn every_state_index_is_below_n_states() {
    let rows = random_rows(500, 5, 11);
    let quantizers: Vec<AnyQuantizer> = vec![
        QuantizerConfig::Bins(BinConfig { bins_per_dim: 3, leading_dims: None })
            .fit_rows(&rows, &mut rng(0))
            .unwrap(),
        QuantizerConfig::Bins(BinConfig { bins_per_dim: 6, leading_dims: Some(2) })
            .fit_rows(&rows, &mut rng(0))
            .unwrap(),
        QuantizerConfig::KMeans(KMeansConfig { k: 37, max_iter: 20, leading_dims: None })
            .fit_rows(&rows, &mut rng(0))
            .unwrap(),
    ];
    let mut r = rng(12);
    for q in &quantizers {
        let mut seen = vec![false; q.n_states()];
        for _ in 0..5000 {
            // Inputs well outside the exploration range too.
            let x: Vec<f64> = (0..5).map(|_| r.random_range(-10.0..10.0)).collect();
            let s = q.quantize(&x).unwrap();
            assert!(s < q.n_states());
        }
        for x in &rows {
            seen[q.quantize(x).unwrap()] = true;
        }
        // Every codeword is used by the exploration data by construction, and so is every
        // cell of a small grid over independent data (about 14 rows per cell here).
        if q.n_states() <= 40 {
            assert!(seen.iter().all(|&b| b), "unused states in {q:?}");
        }
    }
}

#[test]
fn quantizers_reject_bad_data_and_inputs() {
    let cfg = BinConfig::default();
    let km = KMeansConfig { k: 2, ..KMeansConfig::default() };
    assert!(matches!(BinQuantizer::fit_rows(&cfg, &[]), Err(Error::Empty(_))));
    assert!(matches!(BinQuantizer::fit_rows(&cfg, &[vec![]]), Err(Error::Empty(_))));
    let nan = vec![vec![1.0, 2.0], vec![f64::NAN, 0.0]];
    assert!(matches!(
        BinQuantizer::fit_rows(&cfg, &nan),
        Err(Error::NonFinite { row: 1, col: 0, .. })
    ));
    assert!(matches!(
        KMeansQuantizer::fit_rows(&km, &nan, &mut rng(0)),
        Err(Error::NonFinite { .. })
    ));
    let ragged = vec![vec![1.0, 2.0], vec![1.0]];
    assert!(matches!(
        BinQuantizer::fit_rows(&cfg, &ragged),
        Err(Error::DimensionMismatch { expected: 2, got: 1, .. })
    ));
    let rows = random_rows(20, 2, 1);
    let bad =
        |name: &str, e: Error| matches!(e, Error::InvalidParameter { name: n, .. } if n == name);
    let e = BinQuantizer::fit_rows(&BinConfig { bins_per_dim: 0, leading_dims: None }, &rows);
    assert!(bad("bins_per_dim", e.unwrap_err()));
    let e = BinQuantizer::fit_rows(&BinConfig { bins_per_dim: 2, leading_dims: Some(3) }, &rows);
    assert!(bad("leading_dims", e.unwrap_err()));
    let e = KMeansQuantizer::fit_rows(&KMeansConfig { k: 21, ..km.clone() }, &rows, &mut rng(0));
    assert!(bad("k", e.unwrap_err()));
    let e = KMeansQuantizer::fit_rows(&KMeansConfig { k: 0, ..km.clone() }, &rows, &mut rng(0));
    assert!(bad("k", e.unwrap_err()));
    let e =
        KMeansQuantizer::fit_rows(&KMeansConfig { max_iter: 0, ..km.clone() }, &rows, &mut rng(0));
    assert!(bad("max_iter", e.unwrap_err()));
    // Too many states: 2^d > MAX_STATES for d dims of 2 bins.
    let wide = random_rows(50, MAX_STATES.ilog2() as usize + 1, 4);
    let e = BinQuantizer::fit_rows(&BinConfig { bins_per_dim: 2, leading_dims: None }, &wide);
    assert!(bad("bins_per_dim", e.unwrap_err()));

    let q = BinQuantizer::fit_rows(&cfg, &rows).unwrap();
    let k = KMeansQuantizer::fit_rows(&km, &rows, &mut rng(0)).unwrap();
    for q in [&q as &dyn Quantizer, &k] {
        assert!(matches!(
            q.quantize(&[1.0]),
            Err(Error::DimensionMismatch { expected: 2, got: 1, .. })
        ));
        assert!(matches!(q.quantize(&[1.0, f64::INFINITY]), Err(Error::NonFinite { col: 1, .. })));
    }
}

#[test]
fn tile_features_are_in_range_and_local() {
    let rows = random_rows(400, 2, 9);
    let cfg = TileConfig {
        n_tilings: 8,
        tiles_per_dim: 6,
        leading_dims: None,
        memory_size: 4096,
        ..TileConfig::default()
    };
    let t = TileCoder::fit_rows(&cfg, &rows).unwrap();
    assert!(!t.is_hashed());
    assert_eq!(t.n_features(), 8 * 7 * 7);
    let f0 = t.features(&[0.0, 0.0]).unwrap();
    assert_eq!(f0.len(), 8);
    // Dense layout: tiling t owns features t·49 .. (t+1)·49.
    for (i, &f) in f0.iter().enumerate() {
        assert!(f >= i * 49 && f < (i + 1) * 49);
    }
    let shared = |a: &[usize], b: &[usize]| a.iter().zip(b).filter(|(x, y)| x == y).count();
    // A tile is 1 unit wide here (range ≈ 6 over 6 tiles, data std ≈ √3): a tiny move shares
    // most tiles, a move of a few tiles shares none.
    let near = t.features(&[0.05, 0.0]).unwrap();
    let far = t.features(&[2.5, -2.5]).unwrap();
    assert!(shared(&f0, &near) >= 7, "{f0:?} {near:?}");
    assert_eq!(shared(&f0, &far), 0);
    // Out of range clamps to the border tiles.
    let mut r = rng(1);
    for _ in 0..2000 {
        let x = [r.random_range(-50.0..50.0), r.random_range(-50.0..50.0)];
        assert!(t.features(&x).unwrap().iter().all(|&f| f < t.n_features()));
    }
}

#[test]
fn quantile_ranges_keep_the_tiles_where_the_data_is_and_flags_whole() {
    // Dimension 0: uniform on [0, 1] with 1 % of values far out at 100. Dimension 1: a flag,
    // 1 nearly always, sometimes 0.5 or 0.
    let mut r = rng(4);
    let rows: Vec<Vec<f64>> = (0..2000)
        .map(|i| {
            let x = if i % 100 == 0 { 100.0 } else { r.random_range(0.0..1.0) };
            let flag = match i % 50 {
                0 => 0.0,
                1 => 0.5,
                _ => 1.0,
            };
            vec![x, flag]
        })
        .collect();
    let cfg = |q| TileConfig {
        n_tilings: 4,
        tiles_per_dim: 4,
        range_quantile: q,
        ..TileConfig::default()
    };
    let shared = |t: &TileCoder, a: &[f64], b: &[f64]| {
        let (fa, fb) = (t.features(a).unwrap(), t.features(b).unwrap());
        fa.iter().zip(&fb).filter(|(x, y)| x == y).count()
    };
    let whole = TileCoder::fit_rows(&cfg(0.0), &rows).unwrap();
    let robust = TileCoder::fit_rows(&cfg(0.02), &rows).unwrap();
    // The whole range puts [0, 1] in one tile of 25 units; the quantiles spread it over four.
    assert_eq!(shared(&whole, &[0.1, 1.0], &[0.9, 1.0]), 4);
    assert_eq!(shared(&robust, &[0.1, 1.0], &[0.9, 1.0]), 0);
    // The far values clamp to the border tiles, as out-of-range inputs do.
    assert_eq!(shared(&robust, &[100.0, 1.0], &[1.0, 1.0]), 4);
    // The flag keeps its three values apart under both.
    for t in [&whole, &robust] {
        assert!(shared(t, &[0.5, 0.0], &[0.5, 0.5]) < 4);
        assert!(shared(t, &[0.5, 0.5], &[0.5, 1.0]) < 4);
    }
    // 0 is the default and gives the whole range, bit for bit.
    assert_eq!(TileConfig::default().range_quantile, 0.0);
    assert_eq!(
        TileCoder::fit_rows(
            &TileConfig { n_tilings: 4, tiles_per_dim: 4, ..TileConfig::default() },
            &rows
        )
        .unwrap(),
        whole
    );
    for bad in [-0.1, 0.25, f64::NAN] {
        let err = TileCoder::fit_rows(&cfg(bad), &rows).unwrap_err().to_string();
        assert!(err.contains("range_quantile"), "{err}");
    }
}

#[test]
fn tile_features_hash_when_the_grids_do_not_fit() {
    let rows = random_rows(300, 12, 3);
    let cfg = TileConfig {
        n_tilings: 4,
        tiles_per_dim: 4,
        leading_dims: None,
        memory_size: 1000,
        ..TileConfig::default()
    };
    let t = TileCoder::fit_rows(&cfg, &rows).unwrap();
    assert!(t.is_hashed());
    assert_eq!(t.n_features(), 1000);
    let mut r = rng(2);
    let mut hit = vec![false; 1000];
    for _ in 0..3000 {
        let x: Vec<f64> = (0..12).map(|_| r.random_range(-3.0..3.0)).collect();
        for f in t.features(&x).unwrap() {
            assert!(f < 1000);
            hit[f] = true;
        }
    }
    // The hash spreads over the table.
    assert!(hit.iter().filter(|&&h| h).count() > 900);
    // The same input gives the same features; a constant dimension is ignored.
    let x: Vec<f64> = (0..12).map(f64::from).collect();
    assert_eq!(t.features(&x).unwrap(), t.features(&x).unwrap());
    let mut rows_c = rows.clone();
    rows_c.iter_mut().for_each(|r| r[0] = 1.0);
    let tc = TileCoder::fit_rows(&TileConfig { leading_dims: Some(2), ..cfg }, &rows_c).unwrap();
    assert!(!tc.is_hashed());
    assert_eq!(tc.n_features(), 4 * 5);
    let mut y = x.clone();
    y[0] = -40.0;
    assert_eq!(tc.features(&x).unwrap(), tc.features(&y).unwrap());
}

#[test]
fn tile_coder_rejects_bad_settings_and_inputs() {
    let rows = random_rows(30, 3, 1);
    for (cfg, name) in [
        (TileConfig { n_tilings: 0, ..TileConfig::default() }, "n_tilings"),
        (TileConfig { tiles_per_dim: 0, ..TileConfig::default() }, "tiles_per_dim"),
        (TileConfig { memory_size: 0, ..TileConfig::default() }, "memory_size"),
        (TileConfig { leading_dims: Some(4), ..TileConfig::default() }, "leading_dims"),
    ] {
        let e = TileCoder::fit_rows(&cfg, &rows).unwrap_err();
        assert!(matches!(e, Error::InvalidParameter { name: n, .. } if n == name), "{e}");
    }
    let t = TileCoder::fit_rows(&TileConfig::default(), &rows).unwrap();
    assert!(matches!(t.features(&[0.0; 2]), Err(Error::DimensionMismatch { .. })));
    assert!(matches!(t.features(&[0.0, f64::NAN, 0.0]), Err(Error::NonFinite { .. })));
    let mut short = [0usize; 3];
    assert!(matches!(
        t.features_into(&[0.0; 3], &mut short),
        Err(Error::DimensionMismatch { what: "tile feature buffer", .. })
    ));
}

#[test]
fn quantizer_configs_round_trip_through_json() {
    let cfg = QuantizerConfig::KMeans(KMeansConfig { k: 5, max_iter: 9, leading_dims: Some(1) });
    let s = serde_json::to_string(&cfg).unwrap();
    assert_eq!(serde_json::from_str::<QuantizerConfig>(&s).unwrap(), cfg);
    let rows = random_rows(40, 2, 1);
    let q = cfg.fit_rows(&rows, &mut rng(1)).unwrap();
    // JSON floats may lose the last bit: compare what the quantizers do.
    let back: AnyQuantizer = serde_json::from_str(&serde_json::to_string(&q).unwrap()).unwrap();
    assert_eq!(back.n_states(), 5);
    let t = TileCoder::fit_rows(&TileConfig::default(), &rows).unwrap();
    let back_t: TileCoder = serde_json::from_str(&serde_json::to_string(&t).unwrap()).unwrap();
    for x in random_rows(200, 2, 8) {
        assert_eq!(back.quantize(&x).unwrap(), q.quantize(&x).unwrap());
        assert_eq!(back_t.features(&x).unwrap(), t.features(&x).unwrap());
    }
    // Missing fields take their defaults.
    let b: BinConfig = serde_json::from_str("{}").unwrap();
    assert_eq!(b, BinConfig::default());
}

#[test]
fn tile_groups_tile_object_blocks_apart() {
    // Three objects of 2, 3 and 2 dimensions.
    let rows = random_rows(500, 7, 21);
    let blocks = [(0, 2), (2, 3), (5, 2)];
    let cfg = TileConfig {
        n_tilings: 4,
        tiles_per_dim: 5,
        memory_size: 1 << 14,
        ..TileConfig::default()
    };
    // The whole vector in one grid: the blocks change nothing.
    let whole = TileCoder::fit_rows(&cfg, &rows).unwrap();
    let whole_b = TileCoder::fit_blocks(&cfg, &rows, &blocks).unwrap();
    let x = [0.3, -1.2, 2.0, 0.1, -0.4, 1.5, -2.2];
    assert_eq!(whole.features(&x).unwrap(), whole_b.features(&x).unwrap());
    assert_eq!(whole.n_tilings(), 4);

    let objects = TileCoder::fit_blocks(
        &TileConfig { groups: TileGroups::Objects, ..cfg.clone() },
        &rows,
        &blocks,
    )
    .unwrap();
    let pairs = TileCoder::fit_blocks(
        &TileConfig { groups: TileGroups::Pairs, ..cfg.clone() },
        &rows,
        &blocks,
    )
    .unwrap();
    assert_eq!(objects.n_tilings(), 3 * 4);
    assert_eq!(pairs.n_tilings(), 3 * 4);
    assert!(objects.is_hashed() && pairs.is_hashed());
    // Moving the third object far changes only the grids that see it: with `Objects` its own
    // 4 features, with `Pairs` the (1, 3) and (2, 3) grids, and never the (1, 2) grid.
    let mut y = x;
    y[5] = -2.9;
    y[6] = 2.9;
    let (fo, go) = (objects.features(&x).unwrap(), objects.features(&y).unwrap());
    assert_eq!(fo[..8], go[..8]);
    assert!(fo[8..].iter().zip(&go[8..]).all(|(a, b)| a != b), "{fo:?} {go:?}");
    let (fp, gp) = (pairs.features(&x).unwrap(), pairs.features(&y).unwrap());
    assert_eq!(fp[..4], gp[..4]);
    assert!(fp[4..].iter().zip(&gp[4..]).all(|(a, b)| a != b), "{fp:?} {gp:?}");
    // Groups do not collide with each other more than the hash table's load implies.
    let mut distinct = fo.clone();
    distinct.sort_unstable();
    distinct.dedup();
    assert!(distinct.len() >= 11, "{fo:?}");
    assert!(fp.iter().chain(&fo).all(|&f| f < 1 << 14));
    // One block: pairs is that block alone.
    let one = TileCoder::fit_blocks(
        &TileConfig { groups: TileGroups::Pairs, ..cfg.clone() },
        &rows,
        &[(0, 7)],
    )
    .unwrap();
    assert_eq!(one.n_tilings(), 4);
}

#[test]
fn tile_groups_need_blocks_that_cover_the_row() {
    let rows = random_rows(50, 4, 5);
    let grouped = TileConfig { groups: TileGroups::Pairs, ..TileConfig::default() };
    let e = TileCoder::fit_rows(&grouped, &rows).unwrap_err();
    assert!(matches!(e, Error::InvalidParameter { name: "groups", .. }), "{e}");
    for blocks in [&[(0, 2), (3, 1)][..], &[(0, 2), (2, 1)], &[(0, 2), (2, 0), (2, 2)]] {
        let e = TileCoder::fit_blocks(&grouped, &rows, blocks).unwrap_err();
        assert!(matches!(e, Error::InvalidParameter { name: "blocks", .. }), "{blocks:?}: {e}");
    }
}
