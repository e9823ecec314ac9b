//! Step rules: `dq = rule(J, e)`, one joint increment from a task-space error and the Jacobian.
//!
//! Every rule here works on a `6 x n` Jacobian (rows `[v; omega]`, SI) and a six-vector error
//! that already includes the closed-loop gain (`K e`, thesis eq 3.18). The 6x6 work of the
//! DLS family (`J J^T`, its Cholesky factor and solve) is hand-written on fixed-size arrays
//! with constant-bound loops (straight-line code after unrolling); eigen-decompositions use
//! fixed-size nalgebra types, and the
//! SVD rules dispatch on `n = 1..=7` to fixed-size SVDs, so no rule allocates for `n <= 7`.
//!
//! | rule | formula | source |
//! |---|---|---|
//! | [`NewtonRaphson`] | `dq = J^-1 e` | thesis eq 2.9, 3.12 |
//! | [`JacobianTranspose`] | `dq = alpha J^T e`, `alpha = <e, J J^T e> / |J J^T e|^2` | eq 2.12; Buss 2004 |
//! | [`Pseudoinverse`] | `dq = sum_{sigma_i > c} sigma_i^-1 v_i u_i^T e` | eq 2.14-2.16 |
//! | [`Dls`] | `dq = J^T (J J^T + mu^2 I)^-1 e`, `mu` from a [`Damping`] rule | eq 2.17-2.19, 3.13, 3.17 |
//! | [`WeightedDls`] | `dq = W_q^-1 J~^T (J~ W_q^-1 J~^T + mu^2 I)^-1 Psi e`, `J~ = Psi J` | Chiaverini 1991; thesis 2.3.4 |
//! | [`Sdls`] | per-singular-value clamping | Buss and Kim 2005 |
//! | [`LevenbergMarquardt`] | `dq = (J^T W_E J + (E + w_N) I)^-1 J^T W_E e` | Sugihara 2011 |

use nalgebra::{Cholesky, Matrix6, Matrix6xX, SMatrix, SymmetricEigen, Vector6};
use robocal_kinematics::yoshikawa;

use crate::damping::Damping;
use crate::error::{IkError, Result, positive};

/// What a step rule reports besides the increment.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepInfo {
    /// The damping factor `mu` used for this step (0 for undamped rules).
    pub damping: f64,
    /// Yoshikawa manipulability `W = sqrt(det(J J^T))` of the unweighted Jacobian at this step
    /// (0 for `n < 6`, where `det(J J^T)` vanishes identically).
    pub manipulability: f64,
}

/// A rule that turns a task-space error and the Jacobian into a joint increment.
///
/// The same rules drive [`crate::IterativeSolver`] (closed-loop IK to a fixed target) and
/// path following in `pathregen` (one warm-started solve per path point).
pub trait StepRule {
    /// Short name (`dls`, `wdls`, ...), as the CLI spells it.
    fn name(&self) -> &'static str;

    /// Whether the rule can drive a chain with `n_joints` joints and a 6-row task.
    ///
    /// # Errors
    /// [`IkError::UnsupportedChain`] saying why not; [`IkError::InvalidConfig`] for bad
    /// parameters (e.g. joint weights of the wrong length).
    fn check(&self, n_joints: usize) -> Result<()>;

    /// Writes the increment for Jacobian `jacobian` (6 x n) and error `error` (already times
    /// the gain) into `dq` (length n), and reports damping and manipulability.
    ///
    /// # Errors
    /// [`IkError::SingularJacobian`] when the rule's linear system has no solution (only the
    /// undamped rules: Newton-Raphson, DLS with `mu = 0`).
    fn step(
        &self,
        jacobian: &Matrix6xX<f64>,
        error: &Vector6<f64>,
        dq: &mut [f64],
    ) -> Result<StepInfo>;
}

impl<T: StepRule + ?Sized> StepRule for Box<T> {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn check(&self, n_joints: usize) -> Result<()> {
        (**self).check(n_joints)
    }
    fn step(&self, j: &Matrix6xX<f64>, e: &Vector6<f64>, dq: &mut [f64]) -> Result<StepInfo> {
        (**self).step(j, e, dq)
    }
}

impl<T: StepRule + ?Sized> StepRule for &T {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn check(&self, n_joints: usize) -> Result<()> {
        (**self).check(n_joints)
    }
    fn step(&self, j: &Matrix6xX<f64>, e: &Vector6<f64>, dq: &mut [f64]) -> Result<StepInfo> {
        (**self).step(j, e, dq)
    }
}

fn singular(rule: &'static str, reason: impl Into<String>) -> IkError {
    IkError::SingularJacobian {
        rule,
        reason: reason.into(),
    }
}

/// A symmetric 6x6 matrix held by its rows; the hot-path helpers read and write only the lower
/// triangle (`a[i][k]`, `k <= i`).
type Sym6 = [[f64; 6]; 6];

/// The columns of a `6 x n` Jacobian as six-arrays (the storage is column-major).
#[inline]
fn columns(j: &Matrix6xX<f64>) -> impl Iterator<Item = &[f64; 6]> {
    j.as_slice()
        .chunks_exact(6)
        .filter_map(|c| <&[f64; 6]>::try_from(c).ok())
}

/// The lower triangle of `sum_i w_i j_i j_i^T` over the columns `j_i` of `J` (`J W^-1 J^T`
/// with `w_inv` the diagonal of `W^-1`; `J J^T` without weights): `21 n` multiply-adds.
#[inline]
fn weighted_jjt(j: &Matrix6xX<f64>, w_inv: Option<&[f64]>) -> Sym6 {
    let mut out = [[0.0; 6]; 6];
    for (i, c) in columns(j).enumerate() {
        let w = w_inv.map_or(1.0, |w| w.get(i).copied().unwrap_or(1.0));
        jjt_row::<0>(&mut out, c, w);
        jjt_row::<1>(&mut out, c, w);
        jjt_row::<2>(&mut out, c, w);
        jjt_row::<3>(&mut out, c, w);
        jjt_row::<4>(&mut out, c, w);
        jjt_row::<5>(&mut out, c, w);
    }
    out
}

/// Row `R` of one column's rank-one update in [`weighted_jjt`].
#[inline(always)]
fn jjt_row<const R: usize>(out: &mut Sym6, c: &[f64; 6], w: f64) {
    let cr = w * c[R];
    for k in 0..=R {
        out[R][k] += cr * c[k];
    }
}

/// The full nalgebra form of a [`Sym6`] (lower triangle mirrored).
fn sym6_to_matrix(a: &Sym6) -> Matrix6<f64> {
    Matrix6::from_fn(|r, k| if k <= r { a[r][k] } else { a[k][r] })
}

/// The lower triangle of a symmetric nalgebra matrix.
fn matrix_to_sym6(m: &Matrix6<f64>) -> Sym6 {
    let mut a = [[0.0; 6]; 6];
    for (r, row) in a.iter_mut().enumerate() {
        for (k, v) in row.iter_mut().enumerate().take(r + 1) {
            *v = m[(r, k)];
        }
    }
    a
}

/// The Cholesky factor `L` (`A = L L^T`, lower triangle) of the symmetric 6x6 `A` given by its
/// lower triangle, with `mu2` added to the diagonal; `None` when `A + mu2 I` is not positive
/// definite (a pivot `<= 0` or NaN, as nalgebra's `Cholesky::new` decides).
///
/// One const-generic step per column, so every loop has a constant trip count and unrolls
/// into straight-line code.
#[inline]
fn cholesky6(a: &Sym6, mu2: f64) -> Option<Sym6> {
    let mut l = [[0.0; 6]; 6];
    cholesky_column::<0>(a, mu2, &mut l)?;
    cholesky_column::<1>(a, mu2, &mut l)?;
    cholesky_column::<2>(a, mu2, &mut l)?;
    cholesky_column::<3>(a, mu2, &mut l)?;
    cholesky_column::<4>(a, mu2, &mut l)?;
    cholesky_column::<5>(a, mu2, &mut l)?;
    Some(l)
}

/// Column `C` of [`cholesky6`].
// Index loops with constant bounds: the form LLVM unrolls fully.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn cholesky_column<const C: usize>(a: &Sym6, mu2: f64, l: &mut Sym6) -> Option<()> {
    let mut d = a[C][C] + mu2;
    for k in 0..C {
        d -= l[C][k] * l[C][k];
    }
    if d.is_nan() || d <= 0.0 {
        return None;
    }
    let dc = d.sqrt();
    l[C][C] = dc;
    let inv = 1.0 / dc;
    for r in C + 1..6 {
        let mut s = a[r][C];
        for k in 0..C {
            s -= l[r][k] * l[C][k];
        }
        l[r][C] = s * inv;
    }
    Some(())
}

/// `sqrt(det(A))` from a Cholesky factor: the product of the diagonal of `L`.
#[inline]
fn sqrt_det(l: &Sym6) -> f64 {
    l[0][0] * l[1][1] * l[2][2] * l[3][3] * l[4][4] * l[5][5]
}

/// Row `R` of the forward substitution `L y = b`.
#[inline(always)]
fn forward_row<const R: usize>(l: &Sym6, y: &mut [f64; 6]) {
    let mut s = y[R];
    for k in 0..R {
        s -= l[R][k] * y[k];
    }
    y[R] = s / l[R][R];
}

/// Row `R` of the back substitution `L^T x = y`.
#[inline(always)]
fn back_row<const R: usize>(l: &Sym6, y: &mut [f64; 6]) {
    let mut s = y[R];
    for k in R + 1..6 {
        s -= l[k][R] * y[k];
    }
    y[R] = s / l[R][R];
}

/// Solves `L L^T x = b` by forward and back substitution.
#[inline]
fn cholesky6_solve(l: &Sym6, b: &Vector6<f64>) -> Vector6<f64> {
    let mut y = [b[0], b[1], b[2], b[3], b[4], b[5]];
    forward_row::<0>(l, &mut y);
    forward_row::<1>(l, &mut y);
    forward_row::<2>(l, &mut y);
    forward_row::<3>(l, &mut y);
    forward_row::<4>(l, &mut y);
    forward_row::<5>(l, &mut y);
    back_row::<5>(l, &mut y);
    back_row::<4>(l, &mut y);
    back_row::<3>(l, &mut y);
    back_row::<2>(l, &mut y);
    back_row::<1>(l, &mut y);
    back_row::<0>(l, &mut y);
    Vector6::from(y)
}

/// The smallest singular value of `J` from the smallest eigenvalue of `J J^T` (`n >= 6`).
#[inline]
fn min_singular_value(jjt: &Sym6) -> f64 {
    let eig = SymmetricEigen::new(sym6_to_matrix(jjt));
    eig.eigenvalues.min().max(0.0).sqrt()
}

/// The shared DLS core: solves `(A + mu^2 I) y = Psi e` with `A = Psi J W^-1 J^T Psi^T` by a
/// 6x6 Cholesky and writes `dq = W^-1 J^T Psi^T y`. The half squared error handed to the
/// damping rule is multiplied by `error_scale` (1 except for a scaled LM).
///
/// Without weights and with `mu^2 = 0` the factor of `J J^T` that gives `W` is reused for the
/// solve; otherwise `A + mu^2 I` is factorised once more (a hand-written fixed-size
/// factorisation: about 60 multiply-adds, 6 square roots).
fn damped_step(
    rule: &'static str,
    j: &Matrix6xX<f64>,
    e: &Vector6<f64>,
    psi: Option<&Matrix6<f64>>,
    w_inv: Option<&[f64]>,
    (damping, error_scale): (&Damping, f64),
    dq: &mut [f64],
) -> Result<StepInfo> {
    let jjt = weighted_jjt(j, None);
    let weighted = if psi.is_some() || w_inv.is_some() {
        let a = match w_inv {
            Some(_) => weighted_jjt(j, w_inv),
            None => jjt,
        };
        Some(match psi {
            Some(p) => matrix_to_sym6(&(p * sym6_to_matrix(&a) * p.transpose())),
            None => a,
        })
    } else {
        None
    };
    // W of the unweighted Jacobian; a failed factorisation means W = 0 (or a semidefinite,
    // rank-deficient J J^T, which is the same thing numerically).
    let chol_plain = cholesky6(&jjt, 0.0);
    let w = chol_plain.as_ref().map_or(0.0, sqrt_det);
    let sigma_min = if damping.needs_min_singular_value() {
        min_singular_value(&jjt)
    } else {
        0.0
    };
    let e_w = match psi {
        Some(p) => p * e,
        None => *e,
    };
    let mu2 = damping.mu_squared(w, sigma_min, error_scale * 0.5 * e_w.norm_squared());
    let chol = match (mu2 == 0.0, &weighted) {
        (true, None) => chol_plain,
        (_, Some(a)) => cholesky6(a, mu2),
        (false, None) => cholesky6(&jjt, mu2),
    };
    let Some(chol) = chol else {
        return Err(singular(
            rule,
            format!("J J^T + mu^2 I is not positive definite (W = {w:.3e}, mu^2 = {mu2:.3e})"),
        ));
    };
    let y = cholesky6_solve(&chol, &e_w);
    let g = match psi {
        Some(p) => p.transpose() * y,
        None => y,
    };
    let mut finite = true;
    for (i, (c, d)) in columns(j).zip(dq.iter_mut()).enumerate() {
        let w_i = w_inv.map_or(1.0, |w| w.get(i).copied().unwrap_or(1.0));
        let v = w_i
            * (c[0] * g[0] + c[1] * g[1] + c[2] * g[2] + c[3] * g[3] + c[4] * g[4] + c[5] * g[5]);
        finite &= v.is_finite();
        *d = v;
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
struct ThinSvd<'a> {
    count: usize,
    sigma: [f64; 6],
    u: Matrix6<f64>,
    v: &'a [f64],
    n: usize,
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
fn with_svd<R>(j: &Matrix6xX<f64>, f: impl FnOnce(&ThinSvd<'_>) -> R) -> R {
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

/// Newton-Raphson, `dq = J^-1 e` (thesis eq 2.9 and Algorithm 1.1).
///
/// Square Jacobians only (`n = 6`); a singular `J` (a pivot below `1e-12` of the largest) is
/// [`IkError::SingularJacobian`], never a NaN step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NewtonRaphson;

impl StepRule for NewtonRaphson {
    fn name(&self) -> &'static str {
        "newton"
    }
    fn check(&self, n_joints: usize) -> Result<()> {
        if n_joints == 6 {
            Ok(())
        } else {
            Err(IkError::UnsupportedChain {
                rule: self.name(),
                n_joints,
                reason: "J^-1 exists only for a square 6 x 6 Jacobian; use pinv, dls or wdls"
                    .into(),
            })
        }
    }
    fn step(&self, j: &Matrix6xX<f64>, e: &Vector6<f64>, dq: &mut [f64]) -> Result<StepInfo> {
        if j.ncols() != 6 {
            return Err(IkError::UnsupportedChain {
                rule: self.name(),
                n_joints: j.ncols(),
                reason: "J^-1 needs a 6 x 6 Jacobian".into(),
            });
        }
        let square: Matrix6<f64> = j.fixed_columns::<6>(0).into_owned();
        let lu = square.lu();
        let pivots = lu.u().diagonal().abs();
        let (max, min) = (pivots.max(), pivots.min());
        if min.is_nan() || min <= 1e-12 * max {
            return Err(singular(
                self.name(),
                format!("LU pivot {min:.3e} against largest {max:.3e}"),
            ));
        }
        let Some(x) = lu.solve(e) else {
            return Err(singular(self.name(), "LU solve failed"));
        };
        dq.copy_from_slice(x.as_slice());
        Ok(StepInfo {
            damping: 0.0,
            manipulability: lu.determinant().abs(),
        })
    }
}

/// Jacobian transpose with Buss's adaptive gain (thesis eq 2.12; Buss 2004):
/// `dq = alpha J^T e`, `alpha = <e, J J^T e> / <J J^T e, J J^T e>`, the `alpha` that
/// minimises the linearised error after the step. Cheap, but converges linearly and slowly.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JacobianTranspose;

impl StepRule for JacobianTranspose {
    fn name(&self) -> &'static str {
        "transpose"
    }
    fn check(&self, _n_joints: usize) -> Result<()> {
        Ok(())
    }
    fn step(&self, j: &Matrix6xX<f64>, e: &Vector6<f64>, dq: &mut [f64]) -> Result<StepInfo> {
        let mut jjte = Vector6::zeros();
        for (i, col) in j.column_iter().enumerate() {
            dq[i] = col.dot(e);
            jjte.axpy(dq[i], &col, 1.0);
        }
        let denom = jjte.norm_squared();
        // e in the null space of J^T: no direction reduces the error to first order.
        let alpha = if denom > 0.0 {
            e.dot(&jjte) / denom
        } else {
            0.0
        };
        dq.iter_mut().for_each(|v| *v *= alpha);
        Ok(StepInfo {
            damping: 0.0,
            manipulability: yoshikawa(j),
        })
    }
}

/// SVD pseudoinverse with a singular-value cutoff (thesis eq 2.14-2.16):
/// `dq = sum_{sigma_i > c} sigma_i^-1 v_i u_i^T e`. Singular values at or below `c` are treated
/// as zero, so the step stays finite at a singularity but grows like `1/c` next to one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pseudoinverse {
    /// The cutoff `c` (absolute, SI), `>= 0`.
    pub min_singular_value: f64,
}

impl Default for Pseudoinverse {
    fn default() -> Self {
        Pseudoinverse {
            min_singular_value: 1e-6,
        }
    }
}

impl StepRule for Pseudoinverse {
    fn name(&self) -> &'static str {
        "pinv"
    }
    fn check(&self, _n_joints: usize) -> Result<()> {
        positive("pinv.min_singular_value", self.min_singular_value, true)
    }
    fn step(&self, j: &Matrix6xX<f64>, e: &Vector6<f64>, dq: &mut [f64]) -> Result<StepInfo> {
        let cutoff = self.min_singular_value;
        let w = with_svd(j, |svd| {
            dq.fill(0.0);
            let mut w = 1.0;
            for k in 0..svd.count {
                let s = svd.sigma[k];
                w *= s;
                if s > cutoff {
                    let c = svd.u.column(k).dot(e) / s;
                    let v = &svd.v[k * svd.n..(k + 1) * svd.n];
                    for (d, vj) in dq.iter_mut().zip(v) {
                        *d += c * vj;
                    }
                }
            }
            if svd.count < 6 { 0.0 } else { w }
        });
        Ok(StepInfo {
            damping: 0.0,
            manipulability: w,
        })
    }
}

/// Damped least squares, `dq = J^T (J J^T + mu^2 I)^-1 e` (thesis eq 2.17-2.19 with the sign
/// corrected, and 3.13), with `mu` from a [`Damping`] rule: fixed, manipulability-adaptive
/// (eq 3.17), or smallest-singular-value-adaptive (Chiaverini).
///
/// Solved with a 6x6 Cholesky; `W` comes from the same factor (`sqrt(det) = prod diag(L)`).
/// The thesis's Algorithm 2 writes `J J^T - mu^2 I` and its eq 3.14 `(J + mu^2 I)^-1`; both
/// are typos: the minimiser of eq 2.17 is the `+` form used here.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dls {
    /// How `mu` is chosen.
    pub damping: Damping,
}

impl Dls {
    /// Fixed damping `mu` (rule 4).
    pub fn fixed(mu: f64) -> Dls {
        Dls {
            damping: Damping::Fixed { mu },
        }
    }
    /// Manipulability-adaptive damping, thesis eq 3.17 (rule 5).
    pub fn manipulability(w0: f64, mu0: f64) -> Dls {
        Dls {
            damping: Damping::Manipulability { w0, mu0 },
        }
    }
    /// Smallest-singular-value damping, Chiaverini (rule 6).
    pub fn min_singular_value(epsilon: f64, mu0: f64) -> Dls {
        Dls {
            damping: Damping::MinSingularValue { epsilon, mu0 },
        }
    }
}

impl StepRule for Dls {
    fn name(&self) -> &'static str {
        match self.damping {
            Damping::Fixed { .. } => "dls",
            Damping::Manipulability { .. } => "dls-manip",
            Damping::MinSingularValue { .. } | Damping::MinSingularValueSmooth { .. } => {
                "dls-sigma"
            }
            Damping::ErrorBased { .. } => "dls-error",
        }
    }
    fn check(&self, _n_joints: usize) -> Result<()> {
        self.damping.validate()
    }
    fn step(&self, j: &Matrix6xX<f64>, e: &Vector6<f64>, dq: &mut [f64]) -> Result<StepInfo> {
        damped_step(self.name(), j, e, None, None, (&self.damping, 1.0), dq)
    }
}

/// Task-space weights `Psi` of weighted DLS.
// The full variant is 288 bytes; boxing it would cost an allocation per rule for no gain.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TaskWeights {
    /// `Psi = I`.
    Identity,
    /// `Psi = diag(psi)`, entries `> 0`.
    Diagonal(Vector6<f64>),
    /// A full symmetric positive definite `Psi`.
    Full(Matrix6<f64>),
}

/// Weighted damped least squares, the thesis's headline method (Chiaverini, Egeland and
/// Kanestrom 1991; thesis section 2.3.4): with task weights `Psi` (`e~ = Psi e`,
/// `J~ = Psi J`) and joint weights `W_q = diag(w)`, it minimises
/// `|Psi (e - J dq)|^2 + mu^2 dq^T W_q dq`:
///
/// `dq = W_q^-1 J~^T (J~ W_q^-1 J~^T + mu^2 I)^-1 e~`.
///
/// `mu` follows any [`Damping`] rule, computed from the *unweighted* `J` so that `W0` keeps
/// its meaning. With identity weights this is exactly [`Dls`].
#[derive(Debug, Clone, PartialEq)]
pub struct WeightedDls {
    /// `Psi`.
    pub task_weights: TaskWeights,
    /// The diagonal of `W_q` (length n, entries `> 0`); `None` is `W_q = I`. A larger weight
    /// makes a joint move less.
    pub joint_weights: Option<Vec<f64>>,
    /// How `mu` is chosen.
    pub damping: Damping,
    psi: Option<Matrix6<f64>>,
    w_inv: Option<Vec<f64>>,
}

impl WeightedDls {
    /// Weighted DLS with task weights, optional joint weights and a damping rule.
    pub fn new(
        task_weights: TaskWeights,
        joint_weights: Option<Vec<f64>>,
        damping: Damping,
    ) -> Self {
        let psi = match task_weights {
            TaskWeights::Identity => None,
            TaskWeights::Diagonal(d) => Some(Matrix6::from_diagonal(&d)),
            TaskWeights::Full(m) => Some(m),
        };
        let w_inv = joint_weights
            .as_ref()
            .map(|w| w.iter().map(|v| 1.0 / v).collect());
        WeightedDls {
            task_weights,
            joint_weights,
            damping,
            psi,
            w_inv,
        }
    }

    /// Thesis defaults: identity weights and eq 3.17 with `W0 = 0.01`, `mu0 = 0.1`.
    pub fn thesis() -> Self {
        WeightedDls::new(TaskWeights::Identity, None, Damping::THESIS)
    }
}

impl StepRule for WeightedDls {
    fn name(&self) -> &'static str {
        "wdls"
    }
    fn check(&self, n_joints: usize) -> Result<()> {
        self.damping.validate()?;
        match &self.task_weights {
            TaskWeights::Identity => {}
            TaskWeights::Diagonal(d) => {
                for (k, v) in d.iter().enumerate() {
                    positive(&format!("task_weights[{k}]"), *v, false)?;
                }
            }
            TaskWeights::Full(m) => {
                if m.iter().any(|v| !v.is_finite()) {
                    return Err(IkError::InvalidConfig {
                        field: "task_weights".into(),
                        reason: "has a non-finite entry".into(),
                    });
                }
                if (m - m.transpose()).abs().max() > 1e-12 * m.abs().max().max(1.0)
                    || Cholesky::new(*m).is_none()
                {
                    return Err(IkError::InvalidConfig {
                        field: "task_weights".into(),
                        reason: "must be symmetric positive definite".into(),
                    });
                }
            }
        }
        if let Some(w) = &self.joint_weights {
            if w.len() != n_joints {
                return Err(IkError::InvalidConfig {
                    field: "joint_weights".into(),
                    reason: format!("has {} entries, the chain has {n_joints} joints", w.len()),
                });
            }
            for (k, v) in w.iter().enumerate() {
                positive(&format!("joint_weights[{k}]"), *v, false)?;
            }
        }
        Ok(())
    }
    fn step(&self, j: &Matrix6xX<f64>, e: &Vector6<f64>, dq: &mut [f64]) -> Result<StepInfo> {
        damped_step(
            self.name(),
            j,
            e,
            self.psi.as_ref(),
            self.w_inv.as_deref(),
            (&self.damping, 1.0),
            dq,
        )
    }
}

/// Selectively damped least squares (Buss and Kim 2005). With the thin SVD `J = U S V^T` and
/// the pose treated as two 3-row end effectors (position, orientation):
///
/// - `rho_j = |J_{p,j}| + |J_{o,j}|` (how far joint `j` moves the two end effectors),
/// - `N_i = |u_{p,i}| + |u_{o,i}|`, `M_i = sigma_i^-1 sum_j |v_{ji}| rho_j`,
/// - `gamma_i = gamma_max min(1, N_i / M_i)`,
/// - `phi_i = clamp(sigma_i^-1 (u_i^T e) v_i, gamma_i)`, `dq = clamp(sum_i phi_i, gamma_max)`,
///
/// where `clamp(w, d)` scales `w` down so that `max |w_j| <= d`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sdls {
    /// The largest joint change per step, rad (Buss and Kim: `pi/4`).
    pub gamma_max: f64,
}

impl Default for Sdls {
    fn default() -> Self {
        Sdls {
            gamma_max: std::f64::consts::FRAC_PI_4,
        }
    }
}

fn clamp_max_abs(w: &mut [f64], d: f64) {
    let m = w.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if m > d {
        let s = d / m;
        w.iter_mut().for_each(|v| *v *= s);
    }
}

impl StepRule for Sdls {
    fn name(&self) -> &'static str {
        "sdls"
    }
    fn check(&self, _n_joints: usize) -> Result<()> {
        positive("sdls.gamma_max", self.gamma_max, false)
    }
    fn step(&self, j: &Matrix6xX<f64>, e: &Vector6<f64>, dq: &mut [f64]) -> Result<StepInfo> {
        let n = j.ncols();
        let mut rho = [0.0_f64; 7];
        let rho_dyn: Vec<f64>;
        let rho: &[f64] = if n <= 7 {
            for (jdx, col) in j.column_iter().enumerate() {
                rho[jdx] = col.fixed_rows::<3>(0).norm() + col.fixed_rows::<3>(3).norm();
            }
            &rho[..n]
        } else {
            rho_dyn = j
                .column_iter()
                .map(|c| c.fixed_rows::<3>(0).norm() + c.fixed_rows::<3>(3).norm())
                .collect();
            &rho_dyn
        };
        let gamma_max = self.gamma_max;
        let w = with_svd(j, |svd| {
            dq.fill(0.0);
            let mut phi = [0.0_f64; 7];
            let mut phi_dyn = if n > 7 { vec![0.0; n] } else { Vec::new() };
            let mut w = 1.0;
            for k in 0..svd.count {
                let s = svd.sigma[k];
                w *= s;
                if s <= 1e-12 {
                    continue;
                }
                let u = svd.u.column(k);
                let alpha = u.dot(e);
                let n_i = u.fixed_rows::<3>(0).norm() + u.fixed_rows::<3>(3).norm();
                let v = &svd.v[k * n..(k + 1) * n];
                let m_i: f64 = v.iter().zip(rho).map(|(vj, r)| vj.abs() * r).sum::<f64>() / s;
                let gamma = if m_i > 0.0 {
                    gamma_max * (n_i / m_i).min(1.0)
                } else {
                    gamma_max
                };
                let phi: &mut [f64] = if n <= 7 { &mut phi[..n] } else { &mut phi_dyn };
                for (p, vj) in phi.iter_mut().zip(v) {
                    *p = alpha / s * vj;
                }
                clamp_max_abs(phi, gamma);
                for (d, p) in dq.iter_mut().zip(phi.iter()) {
                    *d += p;
                }
            }
            if svd.count < 6 { 0.0 } else { w }
        });
        clamp_max_abs(dq, gamma_max);
        Ok(StepInfo {
            damping: 0.0,
            manipulability: w,
        })
    }
}

/// Levenberg-Marquardt with error-based damping (Sugihara 2011), robust from far-away seeds:
///
/// `dq = (J^T W_E J + W_N)^-1 J^T W_E e`, `W_N = (lambda E + w_N) I`, `E = 1/2 e^T W_E e`
/// (`lambda = 1` unless set with [`LevenbergMarquardt::with_error_scale`]),
///
/// evaluated in the equivalent 6x6 form `dq = J^T W_E^(1/2) (W_E^(1/2) J J^T W_E^(1/2) +
/// (E + w_N) I)^-1 W_E^(1/2) e` (so it shares the DLS Cholesky core). The damping vanishes as
/// the error does, so convergence near the solution is close to Gauss-Newton.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevenbergMarquardt {
    /// The constant damping `w_N`, `> 0`.
    pub bias: f64,
    /// Diagonal of `W_E` (error weights), entries `> 0`.
    pub error_weights: Vector6<f64>,
    sqrt_we: Option<Matrix6<f64>>,
    error_scale: f64,
}

impl LevenbergMarquardt {
    /// LM with damping bias `w_N` and error weights `W_E = diag(error_weights)`.
    pub fn new(bias: f64, error_weights: Vector6<f64>) -> Self {
        let identity = error_weights.iter().all(|v| *v == 1.0);
        let sqrt_we = (!identity).then(|| Matrix6::from_diagonal(&error_weights.map(f64::sqrt)));
        LevenbergMarquardt {
            bias,
            error_weights,
            sqrt_we,
            error_scale: 1.0,
        }
    }

    /// The same rule with `W_N = (lambda E + w_N) I` (Sugihara: `lambda = 1`). A `lambda < 1`
    /// damps less far from the target, so fewer, longer steps: `lambda = 0.1` (with `w_N`
    /// divided by 10) is what the default `global` solver uses. Note that uniform error weights
    /// `W_E = c I` do not have this effect: they scale `E` and the normal matrix alike.
    /// Non-finite or non-positive values leave the rule unchanged (`lambda = 1`).
    pub fn with_error_scale(mut self, lambda: f64) -> Self {
        if lambda.is_finite() && lambda > 0.0 {
            self.error_scale = lambda;
        }
        self
    }

    /// `lambda` of [`LevenbergMarquardt::with_error_scale`].
    pub fn error_scale(&self) -> f64 {
        self.error_scale
    }
}

impl Default for LevenbergMarquardt {
    /// `w_N = 1e-6`, `W_E = I`: with SI errors at the 1e-6 tolerance scale, a larger bias
    /// (Sugihara's `1e-3`, chosen for millimetre-scale tasks) would slow the last iterations.
    fn default() -> Self {
        LevenbergMarquardt::new(1e-6, Vector6::repeat(1.0))
    }
}

impl StepRule for LevenbergMarquardt {
    fn name(&self) -> &'static str {
        "lm"
    }
    fn check(&self, _n_joints: usize) -> Result<()> {
        positive("lm.bias", self.bias, false)?;
        for (k, v) in self.error_weights.iter().enumerate() {
            positive(&format!("lm.error_weights[{k}]"), *v, false)?;
        }
        Ok(())
    }
    fn step(&self, j: &Matrix6xX<f64>, e: &Vector6<f64>, dq: &mut [f64]) -> Result<StepInfo> {
        damped_step(
            self.name(),
            j,
            e,
            self.sqrt_we.as_ref(),
            None,
            (&Damping::ErrorBased { bias: self.bias }, self.error_scale),
            dq,
        )
    }
}
