//! The shared numerical core of the step rules: the damped least-squares step of the DLS
//! family (on `robocal_kinematics::sym6`'s fixed-size symmetric factorisation and solve), and
//! the fixed-size thin SVD of the SVD rules.

use nalgebra::{Matrix6, Matrix6xX, SMatrix, SymmetricEigen, Vector6};
use robocal_kinematics::sym6::{
    Cholesky6, JjtFactor, Sym6, columns, jjt_lower, matrix_to_sym6, sym6_to_matrix,
};

use super::StepInfo;
use crate::damping::Damping;
use crate::error::{IkError, Result};

pub(super) fn singular(rule: &'static str, reason: impl Into<String>) -> IkError {
    IkError::SingularJacobian {
        rule,
        reason: reason.into(),
    }
}

/// The smallest singular value of `J` from the smallest eigenvalue of `J J^T` (`n >= 6`).
#[inline]
pub(super) fn min_singular_value(jjt: &Sym6) -> f64 {
    let eig = SymmetricEigen::new(sym6_to_matrix(jjt));
    eig.eigenvalues.min().max(0.0).sqrt()
}

/// The shared DLS core: solves `(A + mu^2 I) y = Psi e` with `A = Psi J W^-1 J^T Psi^T` by a
/// 6x6 Cholesky and writes `dq = W^-1 J^T Psi^T y`. The half squared error handed to the
/// damping rule is multiplied by `error_scale` (1 except for a scaled LM).
///
/// `W` always comes from the factor of the unweighted `J J^T`. Without weights, a damping that
/// does not depend on `W` (fixed, error-based, smallest singular value) has its `mu^2` before
/// any factorisation, and both factors (`J J^T` for `W`, `J J^T + mu^2 I` for the step) are
/// computed in one interleaved pass; with eq 3.17 the plain factor comes first (`mu` depends
/// on `W`) and is reused for the solve when `mu = 0`. With `pre` (`J J^T` and its factor,
/// already computed by the caller for this `J`) neither is computed again.
#[allow(clippy::too_many_arguments)]
pub(super) fn damped_step(
    rule: &'static str,
    j: &Matrix6xX<f64>,
    e: &Vector6<f64>,
    psi: Option<&Matrix6<f64>>,
    w_inv: Option<&[f64]>,
    (damping, error_scale): (&Damping, f64),
    pre: Option<&JjtFactor>,
    dq: &mut [f64],
) -> Result<StepInfo> {
    let jjt = match pre {
        Some(p) => p.jjt,
        None => jjt_lower(j, None),
    };
    let e_w = match psi {
        Some(p) => p * e,
        None => *e,
    };
    let half_error_sq = error_scale * 0.5 * e_w.norm_squared();
    let sigma_min = if damping.needs_min_singular_value() {
        min_singular_value(&jjt)
    } else {
        0.0
    };
    let weighted = psi.is_some() || w_inv.is_some();
    let (w, mu2, chol) = if !weighted && !damping.needs_manipulability() {
        // mu does not depend on W: factor J J^T and J J^T + mu^2 I side by side.
        let mu2 = damping.mu_squared(0.0, sigma_min, half_error_sq);
        match (mu2 == 0.0, pre) {
            (true, Some(p)) => (p.yoshikawa(), mu2, p.factor),
            (false, Some(p)) => (p.yoshikawa(), mu2, Cholesky6::new(&jjt, mu2)),
            (true, None) => {
                let plain = Cholesky6::new(&jjt, 0.0);
                (plain.as_ref().map_or(0.0, Cholesky6::sqrt_det), mu2, plain)
            }
            (false, None) => {
                let (plain, shifted) = Cholesky6::pair(&jjt, mu2);
                (
                    plain.as_ref().map_or(0.0, Cholesky6::sqrt_det),
                    mu2,
                    shifted,
                )
            }
        }
    } else {
        // W of the unweighted Jacobian; a failed factorisation means W = 0 (or a semidefinite,
        // rank-deficient J J^T, which is the same thing numerically).
        let plain = match pre {
            Some(p) => p.factor,
            None => Cholesky6::new(&jjt, 0.0),
        };
        let w = plain.as_ref().map_or(0.0, Cholesky6::sqrt_det);
        let mu2 = damping.mu_squared(w, sigma_min, half_error_sq);
        let chol = if weighted {
            let a = match w_inv {
                Some(_) => jjt_lower(j, w_inv),
                None => jjt,
            };
            let a = match psi {
                Some(p) => matrix_to_sym6(&(p * sym6_to_matrix(&a) * p.transpose())),
                None => a,
            };
            Cholesky6::new(&a, mu2)
        } else if mu2 == 0.0 {
            plain
        } else {
            Cholesky6::new(&jjt, mu2)
        };
        (w, mu2, chol)
    };
    let Some(chol) = chol else {
        return Err(singular(
            rule,
            format!("J J^T + mu^2 I is not positive definite (W = {w:.3e}, mu^2 = {mu2:.3e})"),
        ));
    };
    let y = Vector6::from(chol.solve(&[e_w[0], e_w[1], e_w[2], e_w[3], e_w[4], e_w[5]]));
    let g = match psi {
        Some(p) => p.transpose() * y,
        None => y,
    };
    let g = [g[0], g[1], g[2], g[3], g[4], g[5]];
    let dot = |c: &[f64; 6]| {
        c[0] * g[0] + c[1] * g[1] + c[2] * g[2] + c[3] * g[3] + c[4] * g[4] + c[5] * g[5]
    };
    let mut finite = true;
    match w_inv {
        // Without joint weights the factor is 1, an exact product, so it is left out.
        None => {
            for (c, d) in columns(j).zip(dq.iter_mut()) {
                let v = dot(c);
                finite &= v.is_finite();
                *d = v;
            }
        }
        Some(w) => {
            for (i, (c, d)) in columns(j).zip(dq.iter_mut()).enumerate() {
                let v = w.get(i).copied().unwrap_or(1.0) * dot(c);
                finite &= v.is_finite();
                *d = v;
            }
        }
    }
    if !finite {
        return Err(singular(rule, "the step is not finite"));
    }
    Ok(StepInfo {
        damping: mu2.sqrt(),
        manipulability: w,
    })
}

/// A thin SVD `J = U S V^T` of a 6 x n Jacobian: `count = min(6, n)` singular values, `u`
/// columns, and `v` column-major with stride `n` (`v[k * n + jdx] = V[jdx, k]`).
pub(super) struct ThinSvd<'a> {
    pub count: usize,
    pub sigma: [f64; 6],
    pub u: Matrix6<f64>,
    pub v: &'a [f64],
    pub n: usize,
}

macro_rules! with_fixed_svd {
    ($j:expr, $n:literal, $f:expr) => {{
        let fixed: SMatrix<f64, 6, $n> = $j.fixed_columns::<$n>(0).into_owned();
        let svd = fixed.svd_unordered(true, true);
        let count = svd.singular_values.len();
        let mut sigma = [0.0; 6];
        let mut u = Matrix6::zeros();
        let mut v = [0.0_f64; 6 * $n];
        if let (Some(su), Some(svt)) = (svd.u, svd.v_t) {
            for k in 0..count {
                sigma[k] = svd.singular_values[k];
                u.set_column(k, &su.column(k));
                for jdx in 0..$n {
                    v[k * $n + jdx] = svt[(k, jdx)];
                }
            }
        }
        $f(&ThinSvd {
            count,
            sigma,
            u,
            v: &v[..],
            n: $n,
        })
    }};
}

/// Runs `f` on the thin SVD of `j`: fixed-size for `n <= 7`, heap-allocated above.
pub(super) fn with_svd<R>(j: &Matrix6xX<f64>, f: impl FnOnce(&ThinSvd<'_>) -> R) -> R {
    match j.ncols() {
        1 => with_fixed_svd!(j, 1, f),
        2 => with_fixed_svd!(j, 2, f),
        3 => with_fixed_svd!(j, 3, f),
        4 => with_fixed_svd!(j, 4, f),
        5 => with_fixed_svd!(j, 5, f),
        6 => with_fixed_svd!(j, 6, f),
        7 => with_fixed_svd!(j, 7, f),
        n => {
            // Dynamic fallback for long chains: allocates, which the n <= 7 paths never do.
            let svd = j.clone().svd_unordered(true, true);
            let count = svd.singular_values.len().min(6);
            let mut sigma = [0.0; 6];
            let mut u = Matrix6::zeros();
            let mut v = vec![0.0; 6 * n];
            if let (Some(su), Some(svt)) = (svd.u, svd.v_t) {
                for k in 0..count {
                    sigma[k] = svd.singular_values[k];
                    u.set_column(k, &su.column(k));
                    for jdx in 0..n {
                        v[k * n + jdx] = svt[(k, jdx)];
                    }
                }
            }
            f(&ThinSvd {
                count,
                sigma,
                u,
                v: &v,
                n,
            })
        }
    }
}
