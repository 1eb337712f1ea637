//! Data generators shared by the tests and benchmarks: random stable state-space
//! systems of known order with motor-command-like inputs, their true Kalman predictors, and a
//! rolling-ball-like system.
//!
//! Everything draws from an explicitly passed [`ChaCha8Rng`]; the same seed gives the same bits.

use faer::linalg::solvers::DenseSolveCore;
use faer::{Mat, MatRef};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// x(t+1) = A x(t) + B u(t) + w(t), y(t) = C x(t) + D u(t) + v(t), with w ~ N(0, σw² I) and
/// v ~ N(0, σv² I) independent.
#[derive(Debug, Clone)]
pub struct System {
    /// State matrix (n×n).
    pub a: Mat<f64>,
    /// Input matrix (n×m).
    pub b: Mat<f64>,
    /// Output matrix (q×n).
    pub c: Mat<f64>,
    /// Feedthrough (q×m).
    pub d: Mat<f64>,
    /// Process-noise covariance Q (n×n).
    pub q_noise: Mat<f64>,
    /// Measurement-noise covariance R (q×q).
    pub r_noise: Mat<f64>,
    /// The eigenvalues of A as (re, im).
    pub poles: Vec<(f64, f64)>,
}

fn mm(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let mut c = Mat::zeros(a.nrows(), b.ncols());
    faer::linalg::matmul::matmul(c.as_mut(), faer::Accum::Replace, a, b, 1.0, faer::Par::Seq);
    c
}

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// A random orthogonal n×n matrix (Gram–Schmidt on a Gaussian matrix).
pub fn random_orthogonal(n: usize, rng: &mut ChaCha8Rng) -> Mat<f64> {
    let mut q = Mat::<f64>::zeros(n, n);
    let mut j = 0;
    while j < n {
        let mut v: Vec<f64> = (0..n).map(|_| gauss(rng)).collect();
        for k in 0..j {
            let dot: f64 = (0..n).map(|i| v[i] * q[(i, k)]).sum();
            for i in 0..n {
                v[i] -= dot * q[(i, k)];
            }
        }
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm < 1e-6 {
            continue;
        }
        for i in 0..n {
            q[(i, j)] = v[i] / norm;
        }
        j += 1;
    }
    q
}

/// A random stable system of order `n` with `q` outputs and `m` inputs. The poles are well
/// separated: ⌊n/2⌋ complex pairs with moduli in [0.55, 0.9] and angles spread over
/// [0.3, 1.6] rad, plus one real pole in [0.3, 0.8] when n is odd. A = T Λ Tᵀ with T random
/// orthogonal and Λ the real block form; B, C Gaussian, D Gaussian × 0.5. Noise standard
/// deviations `sigma_w` (process) and `sigma_v` (measurement).
pub fn random_stable_system(
    n: usize,
    q: usize,
    m: usize,
    sigma_w: f64,
    sigma_v: f64,
    rng: &mut ChaCha8Rng,
) -> System {
    let mut lam = Mat::<f64>::zeros(n, n);
    let mut poles = Vec::with_capacity(n);
    let pairs = n / 2;
    for p in 0..pairs {
        let r = 0.55 + 0.35 * rng.random::<f64>();
        let theta = 0.3 + 1.3 * (p as f64 + 0.2 + 0.6 * rng.random::<f64>()) / pairs as f64;
        let (re, im) = (r * theta.cos(), r * theta.sin());
        let i = 2 * p;
        lam[(i, i)] = re;
        lam[(i, i + 1)] = im;
        lam[(i + 1, i)] = -im;
        lam[(i + 1, i + 1)] = re;
        poles.push((re, im));
        poles.push((re, -im));
    }
    if n % 2 == 1 {
        let re = 0.3 + 0.5 * rng.random::<f64>();
        lam[(n - 1, n - 1)] = re;
        poles.push((re, 0.0));
    }
    let t = random_orthogonal(n, rng);
    let a = mm(mm(t.as_ref(), lam.as_ref()).as_ref(), t.transpose());
    let b = Mat::from_fn(n, m, |_, _| gauss(rng));
    let c = Mat::from_fn(q, n, |_, _| gauss(rng));
    let d = Mat::from_fn(q, m, |_, _| 0.5 * gauss(rng));
    let q_noise = Mat::from_fn(n, n, |i, j| if i == j { sigma_w * sigma_w } else { 0.0 });
    let r_noise = Mat::from_fn(q, q, |i, j| if i == j { sigma_v * sigma_v } else { 0.0 });
    System { a, b, c, d, q_noise, r_noise, poles }
}

/// Motor-command-like inputs: every channel takes a value in {−1, 0, 1}, held for a uniformly
/// random number of steps in 1..=`max_hold`.
pub fn motor_inputs(samples: usize, m: usize, max_hold: usize, rng: &mut ChaCha8Rng) -> Mat<f64> {
    let mut u = Mat::<f64>::zeros(samples, m);
    for j in 0..m {
        let mut t = 0;
        while t < samples {
            let v = rng.random_range(-1i32..=1) as f64;
            let hold = rng.random_range(1..=max_hold.max(1));
            for s in t..(t + hold).min(samples) {
                u[(s, j)] = v;
            }
            t += hold;
        }
    }
    u
}

/// Lower Cholesky factor of a symmetric positive semi-definite matrix (zero columns where the
/// matrix is singular), used to draw correlated noise.
fn chol_psd(a: MatRef<'_, f64>) -> Mat<f64> {
    let n = a.nrows();
    let mut l = Mat::<f64>::zeros(n, n);
    for j in 0..n {
        let mut s = a[(j, j)];
        for k in 0..j {
            s -= l[(j, k)] * l[(j, k)];
        }
        let dj = if s > 0.0 { s.sqrt() } else { 0.0 };
        l[(j, j)] = dj;
        for i in j + 1..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = if dj > 0.0 { s / dj } else { 0.0 };
        }
    }
    l
}

/// Simulates the system from x(0) = 0 after a burn-in of 200 steps with zero input, returning
/// the outputs (N×q) for the inputs `u` (N×m).
pub fn simulate(sys: &System, u: MatRef<'_, f64>, rng: &mut ChaCha8Rng) -> Mat<f64> {
    let (n, q, m) = (sys.a.nrows(), sys.c.nrows(), sys.b.ncols());
    let lw = chol_psd(sys.q_noise.as_ref());
    let lv = chol_psd(sys.r_noise.as_ref());
    let mut x = vec![0.0; n];
    let mut xn = vec![0.0; n];
    let mut e = vec![0.0; n.max(q)];
    let burn = 200;
    let samples = u.nrows();
    let mut y = Mat::<f64>::zeros(samples, q);
    for t in 0..burn + samples {
        let ut = |j: usize| if t >= burn { u[(t - burn, j)] } else { 0.0 };
        if t >= burn {
            for v in e.iter_mut().take(q) {
                *v = gauss(rng);
            }
            for i in 0..q {
                let mut s = 0.0;
                for j in 0..n {
                    s += sys.c[(i, j)] * x[j];
                }
                for j in 0..m {
                    s += sys.d[(i, j)] * ut(j);
                }
                for j in 0..=i {
                    s += lv[(i, j)] * e[j];
                }
                y[(t - burn, i)] = s;
            }
        }
        for v in e.iter_mut().take(n) {
            *v = gauss(rng);
        }
        for i in 0..n {
            let mut s = 0.0;
            for j in 0..n {
                s += sys.a[(i, j)] * x[j];
            }
            for j in 0..m {
                s += sys.b[(i, j)] * ut(j);
            }
            for j in 0..=i {
                s += lw[(i, j)] * e[j];
            }
            xn[i] = s;
        }
        std::mem::swap(&mut x, &mut xn);
    }
    y
}

/// Inputs (held motor commands, hold ≤ 8) and outputs of `samples` steps.
pub fn generate(sys: &System, samples: usize, rng: &mut ChaCha8Rng) -> (Mat<f64>, Mat<f64>) {
    let u = motor_inputs(samples, sys.b.ncols(), 8, rng);
    let y = simulate(sys, u.as_ref(), rng);
    (u, y)
}

/// Steady-state Kalman predictor of the system: (gain K, innovation covariance C P Cᵀ + R) from
/// the Riccati iteration P ← A P Aᵀ + Q − A P Cᵀ (C P Cᵀ + R)⁻¹ C P Aᵀ.
pub fn kalman(sys: &System) -> (Mat<f64>, Mat<f64>) {
    let n = sys.a.nrows();
    let mut p = Mat::<f64>::zeros(n, n);
    let (a, c) = (sys.a.as_ref(), sys.c.as_ref());
    let mut gain = Mat::<f64>::zeros(n, c.nrows());
    let mut re = sys.r_noise.clone();
    for _ in 0..5000 {
        let cp = mm(c, p.as_ref());
        re = &mm(cp.as_ref(), c.transpose()) + &sys.r_noise;
        let apc = mm(mm(a, p.as_ref()).as_ref(), c.transpose());
        let re_inv = re.partial_piv_lu().inverse();
        gain = mm(apc.as_ref(), re_inv.as_ref());
        let apa = mm(mm(a, p.as_ref()).as_ref(), a.transpose());
        let corr = mm(gain.as_ref(), apc.transpose());
        let pn = &(&apa + &sys.q_noise) - &corr;
        let pn = Mat::from_fn(n, n, |i, j| 0.5 * (pn[(i, j)] + pn[(j, i)]));
        let diff = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| (pn[(i, j)] - p[(i, j)]).abs())
            .fold(0.0, f64::max);
        p = pn;
        if diff < 1e-14 {
            break;
        }
    }
    (gain, re)
}

/// One-step predictions ŷ(t) of the true steady-state Kalman predictor from x̂(0) = 0.
pub fn kalman_predict(sys: &System, u: MatRef<'_, f64>, y: MatRef<'_, f64>) -> Mat<f64> {
    let (gain, _) = kalman(sys);
    let (n, q, m) = (sys.a.nrows(), sys.c.nrows(), sys.b.ncols());
    let mut x = vec![0.0; n];
    let mut xn = vec![0.0; n];
    let mut e = vec![0.0; q];
    let mut pred = Mat::<f64>::zeros(y.nrows(), q);
    for t in 0..y.nrows() {
        for i in 0..q {
            let mut s = 0.0;
            for j in 0..n {
                s += sys.c[(i, j)] * x[j];
            }
            for j in 0..m {
                s += sys.d[(i, j)] * u[(t, j)];
            }
            pred[(t, i)] = s;
            e[i] = y[(t, i)] - s;
        }
        for i in 0..n {
            let mut s = 0.0;
            for j in 0..n {
                s += sys.a[(i, j)] * x[j];
            }
            for j in 0..m {
                s += sys.b[(i, j)] * u[(t, j)];
            }
            for j in 0..q {
                s += gain[(i, j)] * e[j];
            }
            xn[i] = s;
        }
        std::mem::swap(&mut x, &mut xn);
    }
    pred
}

/// Markov parameter of the true system: D for j = 0, C A^{j−1} B otherwise.
pub fn markov(sys: &System, j: usize) -> Mat<f64> {
    if j == 0 {
        return sys.d.clone();
    }
    let mut x = sys.b.clone();
    for _ in 1..j {
        x = mm(sys.a.as_ref(), x.as_ref());
    }
    mm(sys.c.as_ref(), x.as_ref())
}

/// A rolling ball seen by a moving camera: image position (x, y) and velocity (vx, vy), order 4.
/// Velocity decays by friction (0.9 per step), the position is slowly pulled back to the image
/// centre by the observer tracking the ball (0.98 per step); the observer's motion u = (v, φ)
/// shifts the image (steering moves x, driving moves y and the apparent size). Observed:
/// cx, cy, area, radius (the last two linear in cy here), each with measurement noise.
pub fn rolling_ball(sigma_w: f64, sigma_v: f64) -> System {
    let a = Mat::from_fn(4, 4, |i, j| match (i, j) {
        (0, 0) | (1, 1) => 0.98,
        (0, 2) | (1, 3) => 1.0,
        (2, 2) | (3, 3) => 0.9,
        _ => 0.0,
    });
    let b = Mat::from_fn(4, 2, |i, j| match (i, j) {
        (0, 1) => -2.0,
        (1, 0) => 1.5,
        (2, 1) => -0.3,
        (3, 0) => 0.2,
        _ => 0.0,
    });
    let c = Mat::from_fn(4, 4, |i, j| match (i, j) {
        (0, 0) | (1, 1) => 1.0,
        (2, 1) => 3.0,
        (3, 1) => 0.4,
        _ => 0.0,
    });
    let d = Mat::from_fn(4, 2, |i, j| if i == 2 && j == 0 { 0.5 } else { 0.0 });
    let q_noise = Mat::from_fn(4, 4, |i, j| {
        if i == j { if i >= 2 { sigma_w * sigma_w } else { 0.01 * sigma_w * sigma_w } } else { 0.0 }
    });
    let r_noise = Mat::from_fn(4, 4, |i, j| if i == j { sigma_v * sigma_v } else { 0.0 });
    let poles = vec![(0.98, 0.0), (0.98, 0.0), (0.9, 0.0), (0.9, 0.0)];
    System { a, b, c, d, q_noise, r_noise, poles }
}

/// Covariance (q×q) of the rows `from..` of `y − pred`.
pub fn error_covariance(y: MatRef<'_, f64>, pred: MatRef<'_, f64>, from: usize) -> Mat<f64> {
    let q = y.ncols();
    let mut cov = Mat::<f64>::zeros(q, q);
    let count = y.nrows().saturating_sub(from).max(1) as f64;
    for t in from..y.nrows() {
        for i in 0..q {
            for j in 0..q {
                cov[(i, j)] += (y[(t, i)] - pred[(t, i)]) * (y[(t, j)] - pred[(t, j)]) / count;
            }
        }
    }
    cov
}

/// log det of a symmetric positive definite matrix (Cholesky).
pub fn log_det(a: MatRef<'_, f64>) -> f64 {
    let l = chol_psd(a);
    (0..a.nrows()).map(|i| 2.0 * l[(i, i)].ln()).sum()
}

/// The benchmark data set: a random order-4 system with `q` outputs and `m` inputs, `samples`
/// steps, seeded.
pub fn bench_data(samples: usize, q: usize, m: usize, seed: u64) -> (Mat<f64>, Mat<f64>) {
    use rand::SeedableRng;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let sys = random_stable_system(4, q, m, 0.3, 0.3, &mut rng);
    generate(&sys, samples, &mut rng)
}
