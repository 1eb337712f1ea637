//! Small dense linear-algebra helpers shared by the identification modules, always sequential
//! (threads were measured slower for these sizes).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch};
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Accum, Mat, MatRef, Par, Side};

use crate::error::{Error, Result};

pub(crate) fn mm(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let mut c = Mat::zeros(a.nrows(), b.ncols());
    matmul(c.as_mut(), Accum::Replace, a, b, 1.0, Par::Seq);
    c
}

/// Multiplies every entry by `s`.
pub(crate) fn scale_in_place(m: &mut Mat<f64>, s: f64) {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            m[(i, j)] *= s;
        }
    }
}

/// `g[rows, cols]·scale` gathered into a new matrix.
pub(crate) fn sub(g: MatRef<'_, f64>, rows: &[usize], cols: &[usize], scale: f64) -> Mat<f64> {
    let mut out = Mat::<f64>::zeros(rows.len(), cols.len());
    for (j, &c) in cols.iter().enumerate() {
        let src = g.col(c);
        for (o, &r) in out.col_as_slice_mut(j).iter_mut().zip(rows) {
            *o = src[r] * scale;
        }
    }
    out
}

/// Lower Cholesky factor of the symmetrised `a` + ε·trace/dim·I. Retries with a larger ridge if
/// rounding made the matrix indefinite.
pub(crate) fn chol_lower(a: MatRef<'_, f64>, eps: f64, what: &str) -> Result<Mat<f64>> {
    let n = a.nrows();
    let mut tr = 0.0;
    for i in 0..n {
        tr += a[(i, i)];
    }
    let scale = if tr > 0.0 && tr.is_finite() { tr / n as f64 } else { 1.0 };
    let mut ridge = eps.max(1e-15) * scale;
    // The factorisation `Mat::llt(Side::Lower)` performs, in place on one matrix: it reads only
    // the lower triangle, so only that is formed, and no copy is made of the input or the factor.
    let mut l = Mat::<f64>::zeros(n, n);
    let mut mem = MemBuffer::new(cholesky_in_place_scratch::<f64>(n, Par::Seq, Default::default()));
    for _ in 0..8 {
        for j in 0..n {
            let col = l.col_as_slice_mut(j);
            col[..j].fill(0.0);
            for i in j..n {
                col[i] = 0.5 * (a[(i, j)] + a[(j, i)]) + if i == j { ridge } else { 0.0 };
            }
        }
        let factored = cholesky_in_place(
            l.as_mut(),
            Default::default(),
            Par::Seq,
            MemStack::new(&mut mem),
            Default::default(),
        );
        if factored.is_ok() {
            for j in 1..n {
                l.col_as_slice_mut(j)[..j].fill(0.0);
            }
            if (0..n).all(|i| l[(i, i)].is_finite() && l[(i, i)] > 0.0) {
                return Ok(l);
            }
        }
        ridge *= 1e3;
    }
    Err(Error::Numerical(format!("Cholesky factorisation of {what}")))
}

/// Solves L X = B in place.
pub(crate) fn solve_l(l: MatRef<'_, f64>, b: &mut Mat<f64>) {
    solve_lower_triangular_in_place(l, b.as_mut(), Par::Seq);
}

/// Solves Lᵀ X = B in place.
pub(crate) fn solve_lt(l: MatRef<'_, f64>, b: &mut Mat<f64>) {
    solve_upper_triangular_in_place(l.transpose(), b.as_mut(), Par::Seq);
}

/// log det of a symmetric positive semi-definite matrix, floored so it is always finite.
pub(crate) fn log_det_spd(a: MatRef<'_, f64>, eps: f64) -> f64 {
    let n = a.nrows();
    if n == 0 {
        return 0.0;
    }
    match chol_lower(a, eps, "R") {
        Ok(l) => (0..n).map(|i| 2.0 * l[(i, i)].max(f64::MIN_POSITIVE).ln()).sum(),
        Err(_) => {
            let s = Mat::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
            let floor = f64::MIN_POSITIVE;
            match s.self_adjoint_eigenvalues(Side::Lower) {
                Ok(ev) => ev.iter().map(|v| v.max(floor).ln()).sum(),
                Err(_) => n as f64 * floor.ln(),
            }
        }
    }
}
