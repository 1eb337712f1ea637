//! The steady-state Kalman predictor of a state-space model with correlated noises.
//!
//! For x(t+1) = A x + B u + w, y = C x + D u + e, with E[w wᵀ] = Q, E[w eᵀ] = S, E[e eᵀ] = R, the
//! one-step predictor x̂(t+1) = A x̂ + B u + K (y − C x̂ − D u) has the smallest error covariance
//! when K = (A P Cᵀ + S)(C P Cᵀ + R)⁻¹, P the stabilising solution of the discrete algebraic
//! Riccati equation
//!
//! P = A P Aᵀ + Q − (A P Cᵀ + S)(C P Cᵀ + R)⁻¹(A P Cᵀ + S)ᵀ.
//!
//! [`dare`] solves it by the structure-preserving doubling algorithm (Chu, Fan and Lin, 2005)
//! after removing the cross term S (Ā = A − S R⁻¹ C, Q̄ = Q − S R⁻¹ Sᵀ): quadratic convergence,
//! only matrix products and n × n inverses, no eigenvectors. The solution is accepted only when it
//! is finite, positive semi-definite (smallest eigenvalue ≥ −1e-9 of the largest) and
//! stabilising (every eigenvalue of A − K C inside the unit circle); otherwise the model has no
//! steady-state predictor and the error says so.

use faer::linalg::solvers::DenseSolveCore;
use faer::{Mat, MatRef, Side};

use crate::error::{Error, Result};
use crate::linalg::mm;

/// Solution of [`dare`]: the prediction error covariance P and the predictor gain K.
#[derive(Debug, Clone)]
pub struct RiccatiSolution {
    /// Stabilising solution P (n × n), the steady-state covariance of x − x̂.
    pub p: Mat<f64>,
    /// Predictor gain K = (A P Cᵀ + S)(C P Cᵀ + R)⁻¹ (n × q).
    pub k: Mat<f64>,
    /// Innovation covariance C P Cᵀ + R (q × q).
    pub innovation: Mat<f64>,
}

/// Largest modulus of the eigenvalues of a square matrix (0 for an empty one).
///
/// # Errors
/// [`Error::Numerical`] when the eigenvalue iteration fails or the matrix holds NaN or infinity.
pub fn spectral_radius(a: MatRef<'_, f64>) -> Result<f64> {
    if a.nrows() == 0 {
        return Ok(0.0);
    }
    if !all_finite(a) {
        return Err(Error::Numerical(
            "eigenvalues of a matrix with NaN or infinite entries".into(),
        ));
    }
    let ev =
        a.eigenvalues().map_err(|_| Error::Numerical("eigenvalues (no convergence)".into()))?;
    Ok(ev.iter().map(|c| c.re.hypot(c.im)).fold(0.0, f64::max))
}

pub(crate) fn all_finite(a: MatRef<'_, f64>) -> bool {
    (0..a.ncols()).all(|j| (0..a.nrows()).all(|i| a[(i, j)].is_finite()))
}

fn inverse(a: MatRef<'_, f64>, what: &str) -> Result<Mat<f64>> {
    let inv = a.partial_piv_lu().inverse();
    if all_finite(inv.as_ref()) {
        Ok(inv)
    } else {
        Err(Error::Numerical(format!("{what} is singular")))
    }
}

pub(crate) fn sym(a: &Mat<f64>) -> Mat<f64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| 0.5 * (a[(i, j)] + a[(j, i)]))
}

fn norm_max(a: MatRef<'_, f64>) -> f64 {
    let mut m = 0.0_f64;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            m = m.max(a[(i, j)].abs());
        }
    }
    m
}

/// Inverse of a symmetric positive definite R by Cholesky, with a check that R is not singular
/// (its smallest Cholesky pivot relative to its largest diagonal entry above 1e-12).
pub(crate) fn spd_inverse(r: MatRef<'_, f64>, what: &str) -> Result<Mat<f64>> {
    let q = r.nrows();
    let singular = || {
        Error::Numerical(format!(
            "{what} is singular or not positive definite, so the innovations cannot be weighted"
        ))
    };
    if !all_finite(r) {
        return Err(singular());
    }
    let s = Mat::from_fn(q, q, |i, j| 0.5 * (r[(i, j)] + r[(j, i)]));
    let llt = s.llt(Side::Lower).map_err(|_| singular())?;
    let l = llt.L();
    let dmax = (0..q).map(|i| s[(i, i)]).fold(0.0, f64::max);
    let pmin = (0..q).map(|i| l[(i, i)] * l[(i, i)]).fold(f64::INFINITY, f64::min);
    if q > 0 && !(pmin > 1e-12 * dmax && dmax.is_finite()) {
        return Err(singular());
    }
    Ok(llt.inverse())
}

/// Stabilising solution of the filter Riccati equation for (A, C, Q, S, R) and the predictor
/// gain (see the module documentation).
///
/// # Errors
/// [`Error::DimensionMismatch`] for inconsistent shapes; [`Error::Numerical`] when R is singular
/// or the equation has no stabilising solution ((A, C) not detectable, or a noise with an
/// uncontrollable mode on the unit circle), or the iteration does not converge.
pub fn dare(
    a: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    s: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
) -> Result<RiccatiSolution> {
    let (n, p) = (a.nrows(), c.nrows());
    for (what, m, rows, cols) in
        [("A", a, n, n), ("C", c, p, n), ("Q", q, n, n), ("S", s, n, p), ("R", r, p, p)]
    {
        if m.nrows() != rows || m.ncols() != cols {
            return Err(Error::DimensionMismatch {
                what,
                expected: rows * cols,
                got: m.nrows() * m.ncols(),
            });
        }
    }
    for (what, m) in [("A", a), ("C", c), ("Q", q), ("S", s)] {
        if !all_finite(m) {
            return Err(Error::Numerical(format!(
                "Riccati equation: {what} has NaN or infinite entries"
            )));
        }
    }
    let rinv = spd_inverse(r, "the noise covariance R")?;
    // Remove the cross term: Ā = A − S R⁻¹ C, Q̄ = Q − S R⁻¹ Sᵀ.
    let srinv = mm(s, rinv.as_ref());
    let abar = a - mm(srinv.as_ref(), c);
    let qbar = sym(&(q.to_owned() - mm(srinv.as_ref(), s.transpose())));
    // Doubling on X = Āₖ X (I + Gₖ X)⁻¹ Āₖᵀ + H in the filter orientation:
    // A₀ = Āᵀ, G₀ = Cᵀ R⁻¹ C, H₀ = Q̄; Hₖ → P.
    let mut ak = abar.transpose().to_owned();
    let mut gk = sym(&mm(mm(c.transpose(), rinv.as_ref()).as_ref(), c));
    let mut hk = qbar;
    let eye = Mat::<f64>::identity(n, n);
    let not_stabilising = || {
        Error::Numerical(
            "the Riccati equation has no stabilising solution: the model's (A, C) is not \
             detectable or its noise leaves a mode on the unit circle unexcited"
                .into(),
        )
    };
    let mut converged = false;
    for _ in 0..200 {
        let w = &eye + mm(gk.as_ref(), hk.as_ref());
        let winv = inverse(w.as_ref(), "I + G H in the Riccati doubling")
            .map_err(|_| not_stabilising())?;
        let wa = mm(winv.as_ref(), ak.as_ref()); // W⁻¹ A
        let a_next = mm(ak.as_ref(), wa.as_ref());
        let g_next = sym(&(&gk
            + mm(
                mm(ak.as_ref(), winv.as_ref()).as_ref(),
                mm(gk.as_ref(), ak.transpose()).as_ref(),
            )));
        let h_next = sym(&(&hk + mm(mm(ak.transpose(), hk.as_ref()).as_ref(), wa.as_ref())));
        if !(all_finite(h_next.as_ref())
            && all_finite(a_next.as_ref())
            && all_finite(g_next.as_ref()))
        {
            return Err(not_stabilising());
        }
        let change = norm_max((&h_next - &hk).as_ref());
        let scale = 1.0 + norm_max(h_next.as_ref());
        ak = a_next;
        gk = g_next;
        hk = h_next;
        if change <= 1e-13 * scale {
            converged = true;
            break;
        }
        if norm_max(hk.as_ref()) > 1e150 {
            return Err(not_stabilising());
        }
    }
    if !converged {
        return Err(not_stabilising());
    }
    let pmat = hk;
    if n > 0 {
        let ev = pmat
            .self_adjoint_eigenvalues(Side::Lower)
            .map_err(|_| Error::Numerical("eigenvalues of the Riccati solution".into()))?;
        let top = ev.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        if ev.iter().any(|&v| v < -1e-9 * top.max(f64::MIN_POSITIVE)) {
            return Err(not_stabilising());
        }
    }
    // K = (A P Cᵀ + S)(C P Cᵀ + R)⁻¹
    let pct = mm(pmat.as_ref(), c.transpose());
    let innovation = sym(&(mm(c, pct.as_ref()) + r));
    let inv = spd_inverse(innovation.as_ref(), "the innovation covariance C P Cᵀ + R")?;
    let k = mm((mm(a, pct.as_ref()) + s).as_ref(), inv.as_ref());
    let closed = a - mm(k.as_ref(), c);
    if spectral_radius(closed.as_ref())? >= 1.0 {
        return Err(not_stabilising());
    }
    Ok(RiccatiSolution { p: pmat, k, innovation })
}
