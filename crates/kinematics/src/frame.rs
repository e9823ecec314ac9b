//! Rigid transforms for the hot loops: [`Frame`], a 3x4 row-major matrix `[R | p]` (the fixed
//! parts of a chain, as the model folds them), and [`ColFrame`], the same transform by columns,
//! in which FK moves along the chain.
//!
//! nalgebra's generic small-matrix products do not unroll into straight-line code as well as
//! these hand-written ones; FK spends most of its time here and in `sin_cos`. Stored by rows,
//! a joint's `Rz(theta)` and the link's `Rx(alpha)` mix the entries of each row, which baseline
//! x86-64 code (two-lane SSE2) executes as scalar arithmetic plus shuffles; stored by columns,
//! both are products of a scalar with whole columns.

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

/// A rigid transform by columns: `c[0..3]` are the rotation's columns (the frame's x, y and z
/// axes), `c[3]` the origin, each a three-array. Every
/// operation below computes each entry by the same formula, in the same order, as the row form
/// [`Frame`] did, so the results are bitwise those of the row form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ColFrame {
    pub(crate) c: [[f64; 3]; 4],
}

/// `a * x + b * y`, lane by lane.
#[inline(always)]
fn comb(a: f64, x: &[f64; 3], b: f64, y: &[f64; 3]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for k in 0..3 {
        out[k] = a * x[k] + b * y[k];
    }
    out
}

impl ColFrame {
    /// The column form of a row-major frame.
    #[inline(always)]
    pub(crate) fn from_rows(f: &Frame) -> ColFrame {
        let m = &f.m;
        let mut c = [[0.0; 3]; 4];
        for (j, col) in c.iter_mut().enumerate() {
            *col = [m[0][j], m[1][j], m[2][j]];
        }
        ColFrame { c }
    }

    /// The nalgebra rotation-matrix form.
    #[inline(always)]
    pub(crate) fn to_iso(self) -> IsometryMatrix3<f64> {
        let c = &self.c;
        let r = Matrix3::new(
            c[0][0], c[1][0], c[2][0], c[0][1], c[1][1], c[2][1], c[0][2], c[1][2], c[2][2],
        );
        IsometryMatrix3::from_parts(
            Translation3::new(c[3][0], c[3][1], c[3][2]),
            Rotation3::from_matrix_unchecked(r),
        )
    }

    /// `self * other` (`other` by rows): column `j` is `sum_k c_k other[k][j]`, plus the
    /// origin for `j = 3`.
    #[inline(always)]
    pub(crate) fn mul(&self, other: &Frame) -> ColFrame {
        let [a0, a1, a2, a3] = &self.c;
        let b = &other.m;
        let mut c = [[0.0; 3]; 4];
        for (j, col) in c.iter_mut().enumerate() {
            for k in 0..3 {
                col[k] = a0[k] * b[0][j] + a1[k] * b[1][j] + a2[k] * b[2][j];
            }
        }
        for k in 0..3 {
            c[3][k] += a3[k];
        }
        ColFrame { c }
    }

    /// `self * Rz(angle)` given `(sin, cos)`: the x and y axes turn about z.
    #[inline(always)]
    pub(crate) fn rotate_z(&mut self, s: f64, c: f64) {
        let (x, y) = (self.c[0], self.c[1]);
        self.c[0] = comb(c, &x, s, &y);
        self.c[1] = comb(c, &y, -s, &x);
    }

    /// `self * Rz(angle) * F` where `F = [Rx | p]` is a rotation about x plus a translation
    /// (`x = [cos, sin, px, py, pz]`): the shape of every folded DH link transform, 21 + 12
    /// multiplications instead of 36 + 12, on whole columns.
    #[inline(always)]
    pub(crate) fn rotate_z_then_x(&mut self, s: f64, c: f64, x: &XFrame) {
        let [ca, sa, px, py, pz] = x.0;
        let [c0, c1, c2, c3] = self.c;
        let mut out = [[0.0; 3]; 4];
        for k in 0..3 {
            let x0 = c * c0[k] + s * c1[k];
            let y0 = c * c1[k] - s * c0[k];
            let z0 = c2[k];
            out[3][k] = c3[k] + (px * x0 + py * y0 + pz * z0);
            out[0][k] = x0;
            out[1][k] = ca * y0 + sa * z0;
            out[2][k] = ca * z0 - sa * y0;
        }
        self.c = out;
    }

    /// `self * Tz(d)`: the origin moves along the frame's z axis.
    #[inline(always)]
    pub(crate) fn translate_z(&mut self, d: f64) {
        for k in 0..3 {
            self.c[3][k] += self.c[2][k] * d;
        }
    }
}
