//! A rigid transform stored as a 3x4 row-major matrix `[R | p]`, for the hot loops.
//!
//! nalgebra's generic small-matrix products do not unroll into straight-line code as well as
//! these hand-written ones; FK spends most of its time here and in `sin_cos`.

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3};

/// `[R | p]` in row-major order: `m[r][c]` for `c < 3` is `R[(r, c)]`, `m[r][3]` is `p[r]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Frame {
    pub(crate) m: [[f64; 4]; 3],
}

impl Frame {
    pub(crate) const IDENTITY: Frame = Frame {
        m: [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
        ],
    };

    pub(crate) fn from_iso(iso: &IsometryMatrix3<f64>) -> Frame {
        let r = iso.rotation.matrix();
        let p = iso.translation.vector;
        let mut m = [[0.0; 4]; 3];
        for (i, row) in m.iter_mut().enumerate() {
            *row = [r[(i, 0)], r[(i, 1)], r[(i, 2)], p[i]];
        }
        Frame { m }
    }

    pub(crate) fn to_iso(self) -> IsometryMatrix3<f64> {
        let m = &self.m;
        let r = Matrix3::new(
            m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2],
        );
        IsometryMatrix3::from_parts(
            Translation3::new(m[0][3], m[1][3], m[2][3]),
            Rotation3::from_matrix_unchecked(r),
        )
    }

    /// `self * other`.
    #[inline(always)]
    pub(crate) fn mul(&self, other: &Frame) -> Frame {
        let a = &self.m;
        let b = &other.m;
        let mut c = [[0.0; 4]; 3];
        for i in 0..3 {
            for j in 0..4 {
                c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
            }
            c[i][3] += a[i][3];
        }
        Frame { m: c }
    }

    /// `self * Rz(angle)` given `(sin, cos)`: only the first two columns change.
    #[inline(always)]
    pub(crate) fn rotate_z(&mut self, s: f64, c: f64) {
        for row in self.m.iter_mut() {
            let x = row[0];
            let y = row[1];
            row[0] = c * x + s * y;
            row[1] = c * y - s * x;
        }
    }

    /// `self * Rz(angle) * F` where `F = [Rx | p]` is a rotation about x plus a translation
    /// (`x = [cos, sin, px, py, pz]`): the shape of every folded DH link transform, done row
    /// by row in 21 + 12 multiplications instead of 36 + 12.
    #[inline(always)]
    pub(crate) fn rotate_z_then_x(&mut self, s: f64, c: f64, x: &XFrame) {
        let [ca, sa, px, py, pz] = x.0;
        for row in self.m.iter_mut() {
            let x0 = c * row[0] + s * row[1];
            let y0 = c * row[1] - s * row[0];
            let z0 = row[2];
            row[3] += px * x0 + py * y0 + pz * z0;
            row[0] = x0;
            row[1] = ca * y0 + sa * z0;
            row[2] = ca * z0 - sa * y0;
        }
    }

    /// `Some` when this frame is a rotation about x plus a translation (to rounding).
    pub(crate) fn as_x_frame(&self) -> Option<XFrame> {
        let m = &self.m;
        let tiny = |v: f64| v.abs() <= 1e-15;
        let is_x = (m[0][0] - 1.0).abs() <= 1e-15
            && tiny(m[0][1])
            && tiny(m[0][2])
            && tiny(m[1][0])
            && tiny(m[2][0]);
        is_x.then_some(XFrame([m[1][1], m[2][1], m[0][3], m[1][3], m[2][3]]))
    }

    /// `self * Tz(d)`: the origin moves along the frame's z axis.
    #[inline(always)]
    pub(crate) fn translate_z(&mut self, d: f64) {
        for row in self.m.iter_mut() {
            row[3] += row[2] * d;
        }
    }
}

/// A fixed transform `[Rx(alpha) | p]` as `[cos alpha, sin alpha, px, py, pz]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct XFrame(pub(crate) [f64; 5]);
