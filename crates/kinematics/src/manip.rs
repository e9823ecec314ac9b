//! Manipulability measures of a geometric Jacobian.
//!
//! **Units matter.** The Jacobian mixes m/rad (linear rows) and rad/rad (angular rows), so the
//! Yoshikawa index `W = sqrt(det(J J^T))` of a 6-joint arm scales with the cube of the length
//! unit's size: `W` in millimetres is `1e9` times `W` in metres. This crate works in SI; the
//! thesis's `W0 = 0.01` and Fig 3.3's `W = 0.006` are SI values.

use nalgebra::{Matrix3, Matrix6, Matrix6xX, SMatrix, Vector6};

/// Singular values of a `6 x n` Jacobian, largest first, with the left singular vectors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JacobianSvd {
    /// `min(6, n)` singular values, descending; entries past `rank_bound` are zero.
    pub singular_values: Vector6<f64>,
    /// Left singular vectors (task-space directions) as columns, matching `singular_values`.
    pub u: Matrix6<f64>,
    /// `min(6, n)`: how many singular values there are.
    pub count: usize,
}

macro_rules! svd_fixed {
    ($j:expr, $n:literal) => {{
        let fixed: SMatrix<f64, 6, $n> = $j.fixed_columns::<$n>(0).into_owned();
        let svd = fixed.svd(true, false);
        let mut pairs: [(f64, Vector6<f64>); 6] = [(0.0, Vector6::zeros()); 6];
        let count = svd.singular_values.len();
        if let Some(u) = svd.u {
            for (k, pair) in pairs.iter_mut().enumerate().take(count) {
                *pair = (svd.singular_values[k], u.column(k).into_owned());
            }
        }
        (pairs, count)
    }};
}

/// The SVD of a `6 x n` Jacobian, with fixed-size (allocation-free) storage for `n <= 7`.
pub fn jacobian_svd(j: &Matrix6xX<f64>) -> JacobianSvd {
    let n = j.ncols();
    let (mut pairs, count) = match n {
        1 => svd_fixed!(j, 1),
        2 => svd_fixed!(j, 2),
        3 => svd_fixed!(j, 3),
        4 => svd_fixed!(j, 4),
        5 => svd_fixed!(j, 5),
        6 => svd_fixed!(j, 6),
        7 => svd_fixed!(j, 7),
        _ => {
            let svd = j.clone().svd(true, false);
            let mut pairs: [(f64, Vector6<f64>); 6] = [(0.0, Vector6::zeros()); 6];
            let count = svd.singular_values.len().min(6);
            if let Some(u) = svd.u {
                for (k, pair) in pairs.iter_mut().enumerate().take(count) {
                    *pair = (svd.singular_values[k], u.column(k).into_owned());
                }
            }
            (pairs, count)
        }
    };
    pairs[..count].sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut out = JacobianSvd {
        singular_values: Vector6::zeros(),
        u: Matrix6::zeros(),
        count,
    };
    for (k, (s, u)) in pairs[..count].iter().enumerate() {
        out.singular_values[k] = *s;
        out.u.set_column(k, u);
    }
    out
}

/// `J J^T` (6 x 6) without forming `J^T`: the upper triangle accumulated column by column.
pub fn jjt(j: &Matrix6xX<f64>) -> Matrix6<f64> {
    let mut upper = [[0.0_f64; 6]; 6];
    for col in j.column_iter() {
        let c: [f64; 6] = [col[0], col[1], col[2], col[3], col[4], col[5]];
        for r in 0..6 {
            for k in r..6 {
                upper[r][k] += c[r] * c[k];
            }
        }
    }
    Matrix6::from_fn(|r, k| if r <= k { upper[r][k] } else { upper[k][r] })
}

/// The Yoshikawa index `W = sqrt(det(J J^T))` for `n >= 6`, and the product of the singular
/// values `sqrt(det(J^T J))` for `n < 6` (where `det(J J^T)` is identically 0).
///
/// Fast path, no SVD: with the Cholesky factor `J J^T = L L^T`, `W = prod(diag(L))`. Where the
/// factorisation fails (`J J^T` singular to rounding), `W` is taken from the LU determinant,
/// clamped at 0.
pub fn yoshikawa(j: &Matrix6xX<f64>) -> f64 {
    if j.ncols() >= 6 {
        let a = jjt(j);
        match a.cholesky() {
            Some(chol) => chol.l_dirty().diagonal().iter().product::<f64>().abs(),
            None => a.determinant().max(0.0).sqrt(),
        }
    } else {
        let svd = jacobian_svd(j);
        svd.singular_values.iter().take(svd.count).product()
    }
}

fn sqrt_det3(m: &Matrix3<f64>) -> f64 {
    m.determinant().max(0.0).sqrt()
}

/// Everything a user wants to know about how close a configuration is to a singularity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Manipulability {
    /// `W = sigma_1 sigma_2 ... sigma_r` (Yoshikawa), SI.
    pub yoshikawa: f64,
    /// `min(6, n)` singular values, descending.
    pub singular_values: Vector6<f64>,
    /// How many singular values there are.
    pub count: usize,
    /// The smallest singular value.
    pub min_singular_value: f64,
    /// `sigma_max / sigma_min` (infinite at a singularity).
    pub condition_number: f64,
    /// `sqrt(det(J_v J_v^T))` of the three linear rows (for `n >= 3`).
    pub translational: f64,
    /// `sqrt(det(J_w J_w^T))` of the three angular rows (for `n >= 3`).
    pub rotational: f64,
    /// Principal axes of the velocity ellipsoid: column `k` is `sigma_k u_k`.
    pub ellipsoid_axes: Matrix6<f64>,
}

impl Manipulability {
    /// All measures of the Jacobian `j` (SI units expected; see the module docs).
    pub fn of(j: &Matrix6xX<f64>) -> Manipulability {
        let svd = jacobian_svd(j);
        let count = svd.count;
        let values = svd.singular_values;
        let min = if count > 0 { values[count - 1] } else { 0.0 };
        let max = values[0];
        let mut axes = Matrix6::zeros();
        for k in 0..count {
            axes.set_column(k, &(svd.u.column(k) * values[k]));
        }
        let full = jjt(j);
        let lin: Matrix3<f64> = full.fixed_view::<3, 3>(0, 0).into_owned();
        let ang: Matrix3<f64> = full.fixed_view::<3, 3>(3, 3).into_owned();
        Manipulability {
            yoshikawa: values.iter().take(count).product(),
            singular_values: values,
            count,
            min_singular_value: min,
            condition_number: if min > 0.0 { max / min } else { f64::INFINITY },
            translational: sqrt_det3(&lin),
            rotational: sqrt_det3(&ang),
            ellipsoid_axes: axes,
        }
    }

    /// The singular values as a slice.
    pub fn singular_values(&self) -> &[f64] {
        &self.singular_values.as_slice()[..self.count]
    }
}

impl crate::Robot {
    /// All manipulability measures at `q` (geometric Jacobian at the TCP, world frame).
    ///
    /// # Errors
    /// Wrong number of joint values or a non-finite value.
    pub fn manipulability(&self, q: &[f64]) -> crate::Result<Manipulability> {
        let j = self.jacobian(q)?;
        Ok(Manipulability::of(&j))
    }

    /// The Yoshikawa index alone, `sqrt(det(J J^T))` (see [`yoshikawa`]).
    ///
    /// # Errors
    /// Wrong number of joint values or a non-finite value.
    pub fn yoshikawa(&self, q: &[f64]) -> crate::Result<f64> {
        let j = self.jacobian(q)?;
        Ok(yoshikawa(&j))
    }
}
