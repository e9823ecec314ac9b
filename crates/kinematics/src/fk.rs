//! Forward kinematics and geometric Jacobians.
//!
//! The hot loops work on rotation-matrix isometries with the fixed parts of the chain folded
//! together at model construction, so one FK evaluation is `n` sine/cosine pairs and `n + 1`
//! 3x4 matrix products, with no heap allocation; the sines and cosines come from `trig`, one
//! branch-free path for every joint angle, two joints at a time. The running transform is a
//! [`ColFrame`] (by columns), in which a joint's and a link's rotations are whole-column
//! products.

use nalgebra::{Isometry3, IsometryMatrix3, Matrix6xX, Vector3};

use crate::error::{KinematicsError, Result};
use crate::frame::{ColFrame, Frame};
use crate::model::{JointKind, Link, Robot};

/// Chains up to this many joints keep their sines and cosines on the stack.
const MAX_STACK_JOINTS: usize = 8;

/// `t = t * M(value)` for a motion about or along the local `z` axis.
#[inline(always)]
fn apply_motion(t: &mut Frame, kind: JointKind, value: f64) {
    match kind {
        JointKind::Revolute => {
            let (s, c) = crate::trig::sin_cos(value);
            t.rotate_z(s, c);
        }
        JointKind::Prismatic => t.translate_z(value),
    }
}

/// Same as [`apply_motion`] on the slower nalgebra form (link frames only).
fn apply_motion_iso(t: &mut IsometryMatrix3<f64>, kind: JointKind, value: f64) {
    let mut f = Frame::from_iso(t);
    apply_motion(&mut f, kind, value);
    *t = f.to_iso();
}

/// Converts the hot-loop form back to the public quaternion form.
#[inline]
fn to_public(t: &IsometryMatrix3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        t.translation,
        nalgebra::UnitQuaternion::from_rotation_matrix(&t.rotation),
    )
}

impl Robot {
    /// World from flange, as a rotation-matrix isometry (the fastest form).
    ///
    /// # Errors
    /// Wrong number of joint values or a non-finite value.
    pub fn fk_flange_matrix(&self, q: &[f64]) -> Result<IsometryMatrix3<f64>> {
        Ok(self.fk_flange_frame(q)?.to_iso())
    }

    /// `t = t * M_i(value) * fixed[i + 1]` for joint `i` (the long-chain path, which takes
    /// each sine and cosine as it goes).
    #[inline(always)]
    fn advance(&self, t: &mut ColFrame, i: usize, value: f64) {
        let sc = match self.kinds[i] {
            JointKind::Revolute => crate::trig::sin_cos(value + self.offsets[i]),
            JointKind::Prismatic => (0.0, 1.0),
        };
        Self::advance_with(t, &self.links[i], value, sc);
    }

    /// `t = t * M(value) * fixed` for the joint and fixed part `link`, with the sparse product
    /// where the fixed part is a rotation about x (every DH model); `(s, c)` are the sine and
    /// cosine of a revolute joint's angle `value + offset` (unused for a prismatic joint).
    #[inline(always)]
    fn advance_with(t: &mut ColFrame, link: &Link, value: f64, (s, c): (f64, f64)) {
        match link {
            Link::RevoluteX(x) => t.rotate_z_then_x(s, c, x),
            Link::Revolute(fixed) => {
                t.rotate_z(s, c);
                *t = t.mul(fixed);
            }
            Link::Prismatic(fixed, offset) => {
                t.translate_z(value + offset);
                *t = t.mul(fixed);
            }
        }
    }

    /// The joint angles' sines and cosines, computed before the chain (they do not depend on
    /// it, so they overlap instead of each waiting for a frame product), two joints at a time;
    /// `None` for chains longer than the stack buffer.
    #[inline(always)]
    fn sin_cos_ahead(&self, q: &[f64]) -> Option<[(f64, f64); MAX_STACK_JOINTS]> {
        let n = q.len();
        if n > MAX_STACK_JOINTS || self.offsets.len() != n {
            return None;
        }
        let mut angles = [0.0; MAX_STACK_JOINTS];
        for (a, (v, o)) in angles.iter_mut().zip(q.iter().zip(&self.offsets)) {
            *a = v + o;
        }
        let mut sc = [(0.0, 1.0); MAX_STACK_JOINTS];
        for p in 0..n.div_ceil(2) {
            let (s, c) = crate::trig::sin_cos2([angles[2 * p], angles[2 * p + 1]]);
            sc[2 * p] = (s[0], c[0]);
            sc[2 * p + 1] = (s[1], c[1]);
        }
        Some(sc)
    }

    /// World from flange at `q` (checked), by columns.
    #[inline]
    fn fk_flange_frame(&self, q: &[f64]) -> Result<ColFrame> {
        self.check_joints(q)?;
        let mut t = ColFrame::from_rows(&self.fixed[0]);
        match self.sin_cos_ahead(q) {
            Some(sc) => {
                for ((link, &value), &sc) in self.links.iter().zip(q).zip(&sc) {
                    Self::advance_with(&mut t, link, value, sc);
                }
            }
            None => {
                for (i, &value) in q.iter().enumerate() {
                    self.advance(&mut t, i, value);
                }
            }
        }
        Ok(t)
    }

    /// World from TCP, as a rotation-matrix isometry.
    ///
    /// # Errors
    /// Wrong number of joint values or a non-finite value.
    pub fn fk_matrix(&self, q: &[f64]) -> Result<IsometryMatrix3<f64>> {
        Ok(self.fk_flange_frame(q)?.mul(&self.tool).to_iso())
    }

    /// The TCP pose in the world frame: `world_from_base * base_from_flange(q) * flange_from_tcp`.
    ///
    /// # Errors
    /// Wrong number of joint values or a non-finite value.
    pub fn fk(&self, q: &[f64]) -> Result<Isometry3<f64>> {
        Ok(to_public(&self.fk_matrix(q)?))
    }

    /// The flange pose in the world frame (no tool).
    ///
    /// # Errors
    /// Wrong number of joint values or a non-finite value.
    pub fn fk_flange(&self, q: &[f64]) -> Result<Isometry3<f64>> {
        Ok(to_public(&self.fk_flange_matrix(q)?))
    }

    /// Every link frame in the world frame: `out[i]` is the frame of link `i + 1` (the frame
    /// that moves with joint `i`, as its DH/URDF convention places it); the flange is `out[n-1]`
    /// times any flange transform, so the last entry is the flange itself.
    ///
    /// # Errors
    /// Wrong number of joint values, a non-finite value, or `out.len() != n`.
    pub fn link_frames_into(&self, q: &[f64], out: &mut [Isometry3<f64>]) -> Result<()> {
        self.check_joints(q)?;
        if out.len() != q.len() {
            return Err(KinematicsError::JointCount {
                expected: q.len(),
                got: out.len(),
            });
        }
        let joints = self.joints();
        let mut t = crate::model::to_matrix_iso(&(*self.base() * joints[0].before));
        for (i, &value) in q.iter().enumerate() {
            apply_motion_iso(&mut t, self.kinds[i], value + self.offsets[i]);
            let link = t * crate::model::to_matrix_iso(&joints[i].after);
            out[i] = to_public(&link);
            if i + 1 < joints.len() {
                t = link * crate::model::to_matrix_iso(&joints[i + 1].before);
            }
        }
        Ok(())
    }

    /// Every link frame, allocating the output (see [`Robot::link_frames_into`]).
    ///
    /// # Errors
    /// Wrong number of joint values or a non-finite value.
    pub fn link_frames(&self, q: &[f64]) -> Result<Vec<Isometry3<f64>>> {
        let mut out = vec![Isometry3::identity(); self.n_joints()];
        self.link_frames_into(q, &mut out)?;
        Ok(out)
    }

    /// TCP pose and the geometric Jacobian at the TCP, both in the world frame, in one pass.
    ///
    /// Column `i` is `[z_i x (p_tcp - p_i); z_i]` for a revolute joint and `[z_i; 0]` for a
    /// prismatic one, where `z_i` and `p_i` are the world axis and origin of joint `i`. Rows
    /// are `[v; omega]` (linear velocity first), in m/rad or m/m.
    ///
    /// `jacobian` is resized to `6 x n` only when it has another shape, so a reused buffer makes
    /// the call allocation-free. The same as [`Robot::fk_axes_into`] followed by
    /// [`Robot::complete_jacobian`], bitwise.
    ///
    /// # Errors
    /// Wrong number of joint values or a non-finite value.
    pub fn fk_jacobian_into(
        &self,
        q: &[f64],
        jacobian: &mut Matrix6xX<f64>,
    ) -> Result<IsometryMatrix3<f64>> {
        let tcp = self.fk_axes_into(q, jacobian)?;
        self.complete_jacobian(&tcp.translation.vector, jacobian);
        Ok(tcp)
    }

    /// The TCP pose at `q` (world frame), with the world origin `p_i` and axis `z_i` of each
    /// joint written into column `i` of `axes` as `[p_i; z_i]`: the FK pass of
    /// [`Robot::fk_jacobian_into`] without its last step, for a caller that may not need the
    /// Jacobian at this pose (a closed loop whose check finds the pose within tolerance).
    /// [`Robot::complete_jacobian`] turns `axes` into the Jacobian.
    ///
    /// `axes` is resized to `6 x n` only when it has another shape. Without a tool the flange
    /// is the TCP as it is, so the pose can differ from [`Robot::fk_matrix`]'s in the sign of a
    /// zero entry, never in a value.
    ///
    /// # Errors
    /// Wrong number of joint values or a non-finite value.
    pub fn fk_axes_into(
        &self,
        q: &[f64],
        axes: &mut Matrix6xX<f64>,
    ) -> Result<IsometryMatrix3<f64>> {
        self.check_joints(q)?;
        let n = q.len();
        if axes.ncols() != n {
            *axes = Matrix6xX::zeros(n);
        }
        let mut t = ColFrame::from_rows(&self.fixed[0]);
        let sc = self.sin_cos_ahead(q);
        // Column i (column-major storage: cols[6i..6i + 6]) gets joint i's origin and axis,
        // before its motion: neither changes under it, except the origin of a prismatic joint,
        // whose column does not use it.
        let store = |col: &mut [f64], t: &ColFrame| {
            col[..3].copy_from_slice(&t.c[3]);
            col[3..].copy_from_slice(&t.c[2]);
        };
        let cols = axes.as_mut_slice().chunks_exact_mut(6);
        match sc {
            Some(sc) => {
                for (((col, link), &value), &sc) in cols.zip(&self.links).zip(q).zip(&sc) {
                    store(col, &t);
                    Self::advance_with(&mut t, link, value, sc);
                }
            }
            None => {
                for (i, (col, &value)) in cols.zip(q).enumerate() {
                    store(col, &t);
                    self.advance(&mut t, i, value);
                }
            }
        }
        // No product with an identity tool (which could only change the sign of a zero).
        let tcp = if self.tool_is_identity {
            t
        } else {
            t.mul(&self.tool)
        };
        Ok(tcp.to_iso())
    }

    /// The geometric Jacobian (see [`Robot::fk_jacobian_into`]) from the columns `[p_i; z_i]`
    /// that [`Robot::fk_axes_into`] wrote, at the TCP position `p_tcp` it returned (world
    /// frame, m), in place.
    pub fn complete_jacobian(&self, p_tcp: &Vector3<f64>, axes: &mut Matrix6xX<f64>) {
        let cols = axes.as_mut_slice();
        for (col, kind) in cols.chunks_exact_mut(6).zip(&self.kinds) {
            let [px, py, pz, zx, zy, zz] = [col[0], col[1], col[2], col[3], col[4], col[5]];
            match kind {
                JointKind::Revolute => {
                    // z x (p_tcp - p)
                    let (dx, dy, dz) = (p_tcp[0] - px, p_tcp[1] - py, p_tcp[2] - pz);
                    col[0] = zy * dz - zz * dy;
                    col[1] = zz * dx - zx * dz;
                    col[2] = zx * dy - zy * dx;
                }
                JointKind::Prismatic => {
                    col[..3].copy_from_slice(&[zx, zy, zz]);
                    col[3..].fill(0.0);
                }
            }
        }
    }

    /// The geometric Jacobian at the TCP in the world frame (allocating; see
    /// [`Robot::fk_jacobian_into`] for the buffer-reusing form).
    ///
    /// # Errors
    /// Wrong number of joint values or a non-finite value.
    pub fn jacobian(&self, q: &[f64]) -> Result<Matrix6xX<f64>> {
        let mut j = Matrix6xX::zeros(q.len());
        self.fk_jacobian_into(q, &mut j)?;
        Ok(j)
    }

    /// The geometric Jacobian at the TCP expressed in the TCP (tool) frame:
    /// `J_tool = blockdiag(R^T, R^T) J_world` with `R` the TCP orientation.
    ///
    /// # Errors
    /// Wrong number of joint values or a non-finite value.
    pub fn jacobian_tool_into(
        &self,
        q: &[f64],
        jacobian: &mut Matrix6xX<f64>,
    ) -> Result<IsometryMatrix3<f64>> {
        let tcp = self.fk_jacobian_into(q, jacobian)?;
        let rt = tcp.rotation.matrix().transpose();
        for mut col in jacobian.column_iter_mut() {
            let v = rt * col.fixed_rows::<3>(0);
            let w = rt * col.fixed_rows::<3>(3);
            col.fixed_rows_mut::<3>(0).copy_from(&v);
            col.fixed_rows_mut::<3>(3).copy_from(&w);
        }
        Ok(tcp)
    }

    /// The geometric Jacobian in the tool frame (allocating).
    ///
    /// # Errors
    /// Wrong number of joint values or a non-finite value.
    pub fn jacobian_tool(&self, q: &[f64]) -> Result<Matrix6xX<f64>> {
        let mut j = Matrix6xX::zeros(q.len());
        self.jacobian_tool_into(q, &mut j)?;
        Ok(j)
    }

    /// The analytic Jacobian for the thesis's pose vector `[x, y, z, u, v, w]` with
    /// `R = Rz(w) Ry(v) Rx(u)`: `J_a = blockdiag(I, E(u, v, w)^-1) J`, where
    /// `omega = E d[u, v, w]/dt`. Returns the TCP pose as well.
    ///
    /// # Errors
    /// [`KinematicsError::RepresentationSingularity`] when `|cos v| < 1e-9` (pitch at
    /// +-90 deg, where `E` is singular); otherwise as [`Robot::fk_jacobian_into`].
    pub fn analytic_jacobian_rpy_into(
        &self,
        q: &[f64],
        jacobian: &mut Matrix6xX<f64>,
    ) -> Result<IsometryMatrix3<f64>> {
        let tcp = self.fk_jacobian_into(q, jacobian)?;
        let rpy = crate::pose::rpy_from_matrix(tcp.rotation.matrix());
        let e_inv = crate::pose::rpy_rate_from_angular_velocity(rpy)?;
        for mut col in jacobian.column_iter_mut() {
            let w = e_inv * col.fixed_rows::<3>(3);
            col.fixed_rows_mut::<3>(3).copy_from(&w);
        }
        Ok(tcp)
    }
}
