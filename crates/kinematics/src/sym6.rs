//! Fixed-size symmetric 6x6 arithmetic for the hot loops: `J W^-1 J^T` of a `6 x n` Jacobian,
//! its Cholesky factor, `W = sqrt(det(J J^T))` from the factor, and solves with it.
//!
//! Everything works on the lower triangle of a row-major `[[f64; 6]; 6]` ([`Sym6`]) with
//! constant-bound loops, so it unrolls into straight-line code and allocates nothing. The
//! factorisation is branch-free (a failed pivot is remembered, not returned early), keeps the
//! reciprocals of its diagonal so that a solve multiplies instead of dividing, and
//! [`Cholesky6::pair`] factorises `A` and `A + mu^2 I` in one interleaved pass: the two
//! dependency chains (six square roots and six divisions each) then overlap instead of
//! following each other. These are the parts of a damped least-squares step and of a path
//! sample's manipulability record that are latency-bound.

use nalgebra::{Matrix6, Matrix6xX};

/// A symmetric 6x6 matrix held by its rows; only the lower triangle (`a[i][k]`, `k <= i`) is
/// read or written.
pub type Sym6 = [[f64; 6]; 6];

/// The columns of a `6 x n` Jacobian as six-arrays (the storage is column-major).
#[inline]
pub fn columns(j: &Matrix6xX<f64>) -> impl Iterator<Item = &[f64; 6]> {
    j.as_slice().as_chunks::<6>().0.iter()
}

/// The lower triangle of `sum_i w_i j_i j_i^T` over the columns `j_i` of `J`, i.e. `J W^-1 J^T`
/// with `w_inv` the diagonal of `W^-1` (a missing entry counts as 1), or `J J^T` without
/// weights.
///
/// The triangle is accumulated in twelve row pieces of two (`a[r][k..k + 2]` for even `k <= r`,
/// which also fills the three entries just above the diagonal, unused): two-lane products that
/// baseline x86-64 (SSE2) executes as one instruction each, 24 per column instead of 42.
#[inline]
pub fn jjt_lower(j: &Matrix6xX<f64>, w_inv: Option<&[f64]>) -> Sym6 {
    // acc[r][p] holds a[r][2p..2p + 2] for 2p <= r.
    let mut acc = [[[0.0_f64; 2]; 3]; 6];
    match w_inv {
        // Unweighted: the weight 1 is an exact product, so it is left out.
        None => {
            for c in columns(j) {
                jjt_column(&mut acc, c, c);
            }
        }
        Some(w_inv) => {
            for (i, c) in columns(j).enumerate() {
                let w = w_inv.get(i).copied().unwrap_or(1.0);
                jjt_column(&mut acc, c, &c.map(|v| w * v));
            }
        }
    }
    let mut out = [[0.0; 6]; 6];
    for (r, row) in out.iter_mut().enumerate() {
        for (k, v) in row.iter_mut().enumerate().take(r + 1) {
            *v = acc[r][k / 2][k % 2];
        }
    }
    out
}

/// One column's rank-one update `a += wc c^T` in [`jjt_lower`] (`wc` the weighted column).
#[inline(always)]
fn jjt_column(acc: &mut [[[f64; 2]; 3]; 6], c: &[f64; 6], wc: &[f64; 6]) {
    jjt_row::<0>(acc, c, wc[0]);
    jjt_row::<1>(acc, c, wc[1]);
    jjt_row::<2>(acc, c, wc[2]);
    jjt_row::<3>(acc, c, wc[3]);
    jjt_row::<4>(acc, c, wc[4]);
    jjt_row::<5>(acc, c, wc[5]);
}

/// Row `R` of one column's rank-one update in [`jjt_lower`]: `a[R][k] += cr * c[k]`, two
/// entries at a time, for `k <= R` (rounded up to the pair).
// Index loops with constant bounds: the form LLVM unrolls and vectorises.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn jjt_row<const R: usize>(acc: &mut [[[f64; 2]; 3]; 6], c: &[f64; 6], cr: f64) {
    for p in 0..=R / 2 {
        acc[R][p][0] += cr * c[2 * p];
        acc[R][p][1] += cr * c[2 * p + 1];
    }
}

/// The full nalgebra form of a [`Sym6`] (lower triangle mirrored).
pub fn sym6_to_matrix(a: &Sym6) -> Matrix6<f64> {
    Matrix6::from_fn(|r, k| if k <= r { a[r][k] } else { a[k][r] })
}

/// The lower triangle of a symmetric nalgebra matrix.
pub fn matrix_to_sym6(m: &Matrix6<f64>) -> Sym6 {
    let mut a = [[0.0; 6]; 6];
    for (r, row) in a.iter_mut().enumerate() {
        for (k, v) in row.iter_mut().enumerate().take(r + 1) {
            *v = m[(r, k)];
        }
    }
    a
}

/// `J J^T` of a `6 x n` Jacobian (lower triangle) with its Cholesky factor (`None` when it is
/// not positive definite, i.e. `J` is singular to rounding): what the damped least-squares
/// step and a path sample's manipulability record both need, computed once per Jacobian.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JjtFactor {
    /// `J J^T`, lower triangle.
    pub jjt: Sym6,
    /// Its Cholesky factor.
    pub factor: Option<Cholesky6>,
}

impl JjtFactor {
    /// `J J^T` of `j` and its factor.
    #[inline]
    pub fn of(j: &Matrix6xX<f64>) -> JjtFactor {
        let jjt = jjt_lower(j, None);
        JjtFactor {
            factor: Cholesky6::new(&jjt, 0.0),
            jjt,
        }
    }

    /// The Yoshikawa index `W = sqrt(det(J J^T))` (0 where the factorisation fails).
    #[inline]
    pub fn yoshikawa(&self) -> f64 {
        self.factor.as_ref().map_or(0.0, Cholesky6::sqrt_det)
    }
}

/// The Cholesky factor `A = L L^T` of a symmetric positive definite 6x6 matrix, with the
/// reciprocals of its diagonal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cholesky6 {
    l: Sym6,
    inv_diag: [f64; 6],
}

impl Cholesky6 {
    /// The factor of `A + mu2 I` (`A` given by its lower triangle); `None` when it is not
    /// positive definite: a pivot `<= 0` or NaN, as nalgebra's `Cholesky::new` decides.
    #[inline]
    pub fn new(a: &Sym6, mu2: f64) -> Option<Cholesky6> {
        let mut f = Cholesky6 {
            l: [[0.0; 6]; 6],
            inv_diag: [0.0; 6],
        };
        let mut ok = true;
        ok &= f.column::<0>(a, mu2);
        ok &= f.column::<1>(a, mu2);
        ok &= f.column::<2>(a, mu2);
        ok &= f.column::<3>(a, mu2);
        ok &= f.column::<4>(a, mu2);
        ok &= f.column::<5>(a, mu2);
        ok.then_some(f)
    }

    /// The factors of `A` and of `A + mu2 I`, computed in one interleaved pass (the same
    /// results as two calls of [`Cholesky6::new`], in about the latency of one).
    #[inline]
    pub fn pair(a: &Sym6, mu2: f64) -> (Option<Cholesky6>, Option<Cholesky6>) {
        let zero = Cholesky6 {
            l: [[0.0; 6]; 6],
            inv_diag: [0.0; 6],
        };
        let (mut p, mut s) = (zero, zero);
        let (mut ok_p, mut ok_s) = (true, true);
        ok_p &= p.column::<0>(a, 0.0);
        ok_s &= s.column::<0>(a, mu2);
        ok_p &= p.column::<1>(a, 0.0);
        ok_s &= s.column::<1>(a, mu2);
        ok_p &= p.column::<2>(a, 0.0);
        ok_s &= s.column::<2>(a, mu2);
        ok_p &= p.column::<3>(a, 0.0);
        ok_s &= s.column::<3>(a, mu2);
        ok_p &= p.column::<4>(a, 0.0);
        ok_s &= s.column::<4>(a, mu2);
        ok_p &= p.column::<5>(a, 0.0);
        ok_s &= s.column::<5>(a, mu2);
        (ok_p.then_some(p), ok_s.then_some(s))
    }

    /// Column `C`; `false` when its pivot is not positive (the later columns are then
    /// meaningless, and the factor is discarded).
    // Index loops with constant bounds: the form LLVM unrolls fully.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn column<const C: usize>(&mut self, a: &Sym6, mu2: f64) -> bool {
        let l = &mut self.l;
        let mut d = a[C][C] + mu2;
        for k in 0..C {
            d -= l[C][k] * l[C][k];
        }
        let ok = d > 0.0;
        let dc = d.sqrt();
        l[C][C] = dc;
        // 1 / sqrt(d) as sqrt(d) * (1 / d): the division runs beside the square root instead
        // of after it, on the chain every later column waits for.
        let inv = dc * (1.0 / d);
        self.inv_diag[C] = inv;
        for r in C + 1..6 {
            let mut s = a[r][C];
            for k in 0..C {
                s -= l[r][k] * l[C][k];
            }
            l[r][C] = s * inv;
        }
        ok
    }

    /// `L` (lower triangle).
    #[inline]
    pub fn l(&self) -> &Sym6 {
        &self.l
    }

    /// `sqrt(det(A))`: the product of the diagonal of `L` (the Yoshikawa index when `A` is
    /// `J J^T`).
    #[inline]
    pub fn sqrt_det(&self) -> f64 {
        let l = &self.l;
        l[0][0] * l[1][1] * l[2][2] * l[3][3] * l[4][4] * l[5][5]
    }

    /// Solves `L L^T x = b` by forward and back substitution.
    #[inline]
    pub fn solve(&self, b: &[f64; 6]) -> [f64; 6] {
        let mut y = *b;
        self.forward_row::<0>(&mut y);
        self.forward_row::<1>(&mut y);
        self.forward_row::<2>(&mut y);
        self.forward_row::<3>(&mut y);
        self.forward_row::<4>(&mut y);
        self.forward_row::<5>(&mut y);
        self.back_row::<5>(&mut y);
        self.back_row::<4>(&mut y);
        self.back_row::<3>(&mut y);
        self.back_row::<2>(&mut y);
        self.back_row::<1>(&mut y);
        self.back_row::<0>(&mut y);
        y
    }

    /// `L^-1` (lower triangle), for repeated solves whose latency matters more than their
    /// operation count: with it, `A^-1 b = L^-T (L^-1 b)` is two triangular matrix-vector
    /// products ([`Cholesky6::solve_with_inverse`]) whose rows are independent, instead of
    /// twelve substitution rows that each wait for the previous one.
    // Index loops with constant bounds: the form LLVM unrolls fully.
    #[allow(clippy::needless_range_loop)]
    #[inline]
    pub fn inverse_l(&self) -> Sym6 {
        let l = &self.l;
        let mut m = [[0.0; 6]; 6];
        for c in 0..6 {
            m[c][c] = self.inv_diag[c];
            for r in c + 1..6 {
                let mut s = 0.0;
                for k in c..r {
                    s += l[r][k] * m[k][c];
                }
                m[r][c] = -s * self.inv_diag[r];
            }
        }
        m
    }

    /// `A^-1 b = L^-T (L^-1 b)` with `m = L^-1` from [`Cholesky6::inverse_l`] (the same
    /// solution as [`Cholesky6::solve`], to rounding).
    // Index loops with constant bounds: the form LLVM unrolls fully.
    #[allow(clippy::needless_range_loop)]
    #[inline]
    pub fn solve_with_inverse(m: &Sym6, b: &[f64; 6]) -> [f64; 6] {
        let mut z = [0.0; 6];
        for r in 0..6 {
            for k in 0..=r {
                z[r] += m[r][k] * b[k];
            }
        }
        let mut x = [0.0; 6];
        for k in 0..6 {
            for r in k..6 {
                x[k] += m[r][k] * z[r];
            }
        }
        x
    }

    /// Row `R` of the forward substitution `L y = b`.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn forward_row<const R: usize>(&self, y: &mut [f64; 6]) {
        let mut s = y[R];
        for k in 0..R {
            s -= self.l[R][k] * y[k];
        }
        y[R] = s * self.inv_diag[R];
    }

    /// Row `R` of the back substitution `L^T x = y`.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn back_row<const R: usize>(&self, y: &mut [f64; 6]) {
        let mut s = y[R];
        for k in R + 1..6 {
            s -= self.l[k][R] * y[k];
        }
        y[R] = s * self.inv_diag[R];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Cholesky, Vector6};

    fn spd(seed: u64) -> Matrix6<f64> {
        // A deterministic, well-conditioned symmetric positive definite matrix.
        let mut m = Matrix6::zeros();
        let mut x = seed as f64 * 0.37 + 0.11;
        for v in m.iter_mut() {
            x = (x * 12.9898).sin() * 43.758;
            *v = x - x.floor() - 0.5;
        }
        m * m.transpose() + Matrix6::identity() * 0.05
    }

    #[test]
    fn factor_solve_and_det_match_nalgebra() {
        for seed in 0..20 {
            let m = spd(seed);
            let a = matrix_to_sym6(&m);
            let ours = Cholesky6::new(&a, 0.0).unwrap();
            let theirs = Cholesky::new(m).unwrap();
            let lt = theirs.l();
            for r in 0..6 {
                for k in 0..=r {
                    assert!((ours.l()[r][k] - lt[(r, k)]).abs() <= 1e-12, "L[{r}][{k}]");
                }
            }
            let det = m.determinant();
            assert!((ours.sqrt_det() - det.sqrt()).abs() <= 1e-10 * det.sqrt());
            let b = [0.3, -1.0, 2.0, 0.5, -0.25, 1.5];
            let x = ours.solve(&b);
            let x2 = Cholesky6::solve_with_inverse(&ours.inverse_l(), &b);
            let expected = theirs.solve(&Vector6::from(b));
            for k in 0..6 {
                assert!((x[k] - expected[k]).abs() <= 1e-9 * (1.0 + expected[k].abs()));
                assert!((x2[k] - expected[k]).abs() <= 1e-9 * (1.0 + expected[k].abs()));
            }
            // L^-1 L = I.
            let m = sym6_to_matrix(&ours.inverse_l()).lower_triangle();
            let prod = m * lt;
            assert!((prod - Matrix6::identity()).abs().max() <= 1e-10);
        }
    }

    #[test]
    fn pair_equals_two_factorisations() {
        for seed in 0..10 {
            let a = matrix_to_sym6(&spd(seed));
            let (p, s) = Cholesky6::pair(&a, 0.3);
            assert_eq!(p, Cholesky6::new(&a, 0.0));
            assert_eq!(s, Cholesky6::new(&a, 0.3));
        }
    }

    #[test]
    fn indefinite_and_nan_matrices_have_no_factor() {
        let mut m = Matrix6::identity();
        m[(4, 4)] = -1.0;
        let a = matrix_to_sym6(&m);
        assert!(Cholesky6::new(&a, 0.0).is_none());
        // Shifted enough, it is positive definite again.
        assert!(Cholesky6::new(&a, 1.5).is_some());
        let (p, s) = Cholesky6::pair(&a, 1.5);
        assert!(p.is_none() && s.is_some());
        let mut n = matrix_to_sym6(&Matrix6::identity());
        n[3][1] = f64::NAN;
        assert!(Cholesky6::new(&n, 0.0).is_none());
        // A zero matrix (a singular J J^T) has no factor; a damped one has.
        let z = [[0.0; 6]; 6];
        assert!(Cholesky6::new(&z, 0.0).is_none());
        assert!(Cholesky6::new(&z, 1e-6).is_some());
    }

    #[test]
    fn weighted_jjt_matches_the_matrix_product() {
        let j = Matrix6xX::from_fn(7, |r, c| ((r * 7 + c) as f64 * 0.7).sin());
        let w = [1.0, 2.0, 0.5, 1.0, 3.0, 1.0, 0.25];
        let a = sym6_to_matrix(&jjt_lower(&j, Some(&w)));
        let wm = nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&w));
        let expected = &j * wm * j.transpose();
        assert!((a - expected).abs().max() <= 1e-12);
        let plain = sym6_to_matrix(&jjt_lower(&j, None));
        assert!((plain - crate::jjt(&j)).abs().max() <= 1e-12);
    }
}
