//! Serial-chain robot models and the constructors from DH and modified-DH tables.

use nalgebra::{Isometry3, IsometryMatrix3, Vector3};

use crate::error::{KinematicsError, Result, finite};
use crate::frame::{Frame, XFrame};

/// Whether a joint rotates or slides.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JointKind {
    /// Rotation about the joint axis; the joint value is an angle in radians.
    Revolute,
    /// Translation along the joint axis; the joint value is a length in metres.
    Prismatic,
}

/// Position (and optionally velocity) limits of one joint, in SI units (rad or m, rad/s or m/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Smallest allowed joint value.
    pub lower: f64,
    /// Largest allowed joint value.
    pub upper: f64,
    /// Largest allowed speed, when the model states one.
    pub velocity: Option<f64>,
}

impl JointLimits {
    /// Limits that never bind (a URDF `continuous` joint).
    pub const UNLIMITED: JointLimits = JointLimits {
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        velocity: None,
    };

    /// Position limits `[lower, upper]` without a velocity limit.
    pub fn new(lower: f64, upper: f64) -> JointLimits {
        JointLimits {
            lower,
            upper,
            velocity: None,
        }
    }

    /// True when `value` lies within `[lower, upper]`.
    pub fn contains(&self, value: f64) -> bool {
        value >= self.lower && value <= self.upper
    }

    /// `value` moved into `[lower, upper]`.
    pub fn clamp(&self, value: f64) -> f64 {
        value.max(self.lower).min(self.upper)
    }

    /// True when neither position bound is finite.
    pub fn is_unlimited(&self) -> bool {
        !self.lower.is_finite() && !self.upper.is_finite()
    }

    /// How far `value` is from the nearer bound (negative outside the limits).
    pub fn distance_to_bound(&self, value: f64) -> f64 {
        (value - self.lower).min(self.upper - value)
    }

    /// The message for `value` (SI) outside these limits, in a user's terms: the joint is
    /// counted from 1 (`joint_idx` is 0-based) and values are stated in SI and in the unit
    /// people type (revolute: rad and deg, prismatic: m and mm), rounded to 1e-9 of the unit:
    /// `start joint 6 (wrist3) = 6.981317008 rad (400 deg) is outside its limits
    /// [-6.283185307, 6.283185307] rad ([-360, 360] deg)`. `what` names the joint vector
    /// (`start`, `seed`).
    pub fn violation_message(
        &self,
        what: &str,
        joint_idx: usize,
        joint: &str,
        kind: JointKind,
        value: f64,
    ) -> String {
        let (si, edge, factor) = match kind {
            JointKind::Revolute => ("rad", "deg", 180.0 / std::f64::consts::PI),
            JointKind::Prismatic => ("m", "mm", 1e3),
        };
        let r = |v: f64| (v * 1e9).round() / 1e9;
        format!(
            "{what} joint {} ({joint}) = {} {si} ({} {edge}) is outside its limits [{}, {}] \
             {si} ([{}, {}] {edge})",
            joint_idx + 1,
            r(value),
            r(value * factor),
            r(self.lower),
            r(self.upper),
            r(self.lower * factor),
            r(self.upper * factor),
        )
    }

    fn validate(&self, joint: &str) -> Result<()> {
        if self.lower.is_nan() || self.upper.is_nan() {
            return Err(KinematicsError::InvalidLimit {
                joint: joint.to_string(),
                reason: "a bound is NaN".into(),
            });
        }
        if self.lower > self.upper {
            return Err(KinematicsError::InvalidLimit {
                joint: joint.to_string(),
                reason: format!("min {} > max {}", self.lower, self.upper),
            });
        }
        if let Some(v) = self.velocity
            && !(v.is_finite() && v > 0.0)
        {
            return Err(KinematicsError::InvalidLimit {
                joint: joint.to_string(),
                reason: format!("velocity limit must be positive and finite, got {v}"),
            });
        }
        Ok(())
    }
}

/// One joint of a serial chain in the normalised form every model is converted to.
///
/// The link transform of joint `i` is `before * M(q + offset) * after`, where `M` is a
/// rotation about (revolute) or a translation along (prismatic) the local `z` axis of the
/// frame reached by `before`. DH, modified-DH and URDF joints are all brought to this form.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainJoint {
    /// Joint name (unique within the robot).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Added to the joint value before the motion (the DH `theta` offset or `d` offset).
    pub offset: f64,
    /// Position limits, SI.
    pub limits: JointLimits,
    /// Fixed transform from the previous link frame to the joint frame (motion about its `z`).
    pub before: Isometry3<f64>,
    /// Fixed transform from the moved joint frame to this joint's link frame.
    pub after: Isometry3<f64>,
}

impl ChainJoint {
    /// The interval to draw random joint values from: the limits, with an unbounded side
    /// replaced by one turn (`-pi` / `+pi`) for a revolute joint and by `-1` / `+1` m for a
    /// prismatic one.
    pub fn sampling_range(&self) -> (f64, f64) {
        let half = match self.kind {
            JointKind::Revolute => std::f64::consts::PI,
            JointKind::Prismatic => 1.0,
        };
        let lower = if self.limits.lower.is_finite() {
            self.limits.lower
        } else {
            -half
        };
        let upper = if self.limits.upper.is_finite() {
            self.limits.upper
        } else {
            half
        };
        (lower, upper)
    }
}

/// Which Denavit-Hartenberg convention a table uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DhConvention {
    /// Standard (distal) DH: `Rz(theta) Tz(d) Tx(a) Rx(alpha)`.
    StandardDh,
    /// Modified (proximal, Craig) DH: `Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)`.
    ModifiedDh,
}

/// One row of a DH or modified-DH table, in SI units.
///
/// For modified DH, `a` and `alpha` are the row's `a_{i-1}` and `alpha_{i-1}`.
#[derive(Debug, Clone, PartialEq)]
pub struct DhJoint {
    /// Joint name.
    pub name: String,
    /// Revolute (`theta` varies) or prismatic (`d` varies).
    pub kind: JointKind,
    /// Link length, m.
    pub a: f64,
    /// Link twist, rad.
    pub alpha: f64,
    /// Link offset, m (for a prismatic joint: the offset added to the joint value).
    pub d: f64,
    /// Joint angle, rad (for a revolute joint: the offset added to the joint value).
    pub theta: f64,
    /// Position limits, SI.
    pub limits: JointLimits,
}

/// Where a model came from, kept for reports.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelSource {
    /// Built from a DH table.
    Dh(DhConvention),
    /// Built from a URDF chain.
    Urdf {
        /// Base link.
        base_link: String,
        /// Tip link.
        tip_link: String,
    },
    /// Built from [`ChainJoint`]s directly.
    Chain,
}

/// One joint's motion followed by the fixed part of the chain after it, as FK applies them
/// (`t <- t * M(q) * fixed`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Link {
    /// A revolute joint whose fixed part is a rotation about x plus a translation (every DH
    /// link): the sparse product.
    RevoluteX(XFrame),
    /// A revolute joint with any fixed part.
    Revolute(Frame),
    /// A prismatic joint with its fixed part and its offset, m.
    Prismatic(Frame, f64),
}

/// A serial-chain manipulator: joints, base transform (world from base) and tool transform
/// (flange to TCP).
///
/// All poses that it computes are expressed in the *world* frame, which is the robot base
/// frame when the base transform is the identity (the thesis's `{B}`).
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    name: String,
    source: ModelSource,
    joints: Vec<ChainJoint>,
    world_from_base: Isometry3<f64>,
    flange_from_tcp: Isometry3<f64>,
    chain_links: Vec<String>,
    controller: Vec<ControllerJoint>,
    /// `fixed[0] = world_from_base * before_0`, `fixed[i] = after_{i-1} * before_i`,
    /// `fixed[n] = after_{n-1}`: the chain with the fixed parts folded, for the hot loops.
    pub(crate) fixed: Vec<Frame>,
    /// `links[i]`: joint `i`'s motion and `fixed[i + 1]`, in the form the FK loop applies.
    pub(crate) links: Vec<Link>,
    pub(crate) tool: Frame,
    /// `tool` is the identity (the TCP is the flange).
    pub(crate) tool_is_identity: bool,
    pub(crate) kinds: Vec<JointKind>,
    pub(crate) offsets: Vec<f64>,
    /// [`Robot::reference_manipulability`], computed on first use; cleared by every change of
    /// the chain, the tool or the limits.
    pub(crate) reference_w: crate::manip::ReferenceCache,
}

/// How one joint value shown by the robot controller (pendant, program) relates to the
/// model's joint value.
///
/// `q_model[i] = sign * q_controller[i] + offset + factor * q_controller[j]`, where the last
/// term is present only with a [`ControllerJoint::coupling`] `(j, factor)`. Values are SI (rad
/// for revolute joints, m for prismatic ones). A coupling reads the controller value of another
/// joint `j` that has no coupling itself: Fanuc shows J3 as the forearm's angle to the horizon,
/// so that the model's elbow angle depends on J2 as well as J3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerJoint {
    /// `+1` or `-1`: whether the controller turns the joint the same way as the model.
    pub sign: f64,
    /// Model value when the controller shows zero (with no coupling), SI.
    pub offset: f64,
    /// `(j, factor)`: add `factor * q_controller[j]` (0-based joint index `j`).
    pub coupling: Option<(usize, f64)>,
}

impl ControllerJoint {
    /// The controller shows the model's value.
    pub const IDENTITY: ControllerJoint = ControllerJoint {
        sign: 1.0,
        offset: 0.0,
        coupling: None,
    };
}

/// Converts a quaternion isometry to the rotation-matrix form the hot loops use.
pub(crate) fn to_matrix_iso(iso: &Isometry3<f64>) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(iso.translation, iso.rotation.to_rotation_matrix())
}

fn check_isometry(field: &str, iso: &Isometry3<f64>) -> Result<()> {
    for (k, v) in iso.translation.vector.iter().enumerate() {
        finite(|| format!("{field}.translation[{k}]"), *v)?;
    }
    for (k, v) in iso.rotation.coords.iter().enumerate() {
        finite(|| format!("{field}.rotation[{k}]"), *v)?;
    }
    Ok(())
}

impl Robot {
    /// Builds a robot from joints already in normalised form.
    ///
    /// # Errors
    /// No joints, duplicate or empty joint names, non-finite numbers, `min > max` limits.
    pub fn from_chain(name: impl Into<String>, joints: Vec<ChainJoint>) -> Result<Robot> {
        Robot::build(name.into(), ModelSource::Chain, joints)
    }

    pub(crate) fn build(
        name: String,
        source: ModelSource,
        joints: Vec<ChainJoint>,
    ) -> Result<Robot> {
        if joints.is_empty() {
            return Err(KinematicsError::InvalidModel {
                field: "joints".into(),
                reason: "a robot needs at least one joint".into(),
            });
        }
        for (idx, joint) in joints.iter().enumerate() {
            if joint.name.trim().is_empty() {
                return Err(KinematicsError::InvalidModel {
                    field: format!("joints[{idx}].name"),
                    reason: "empty joint name".into(),
                });
            }
            if joints[..idx].iter().any(|j| j.name == joint.name) {
                return Err(KinematicsError::InvalidModel {
                    field: format!("joints[{idx}].name"),
                    reason: format!("duplicate joint name '{}'", joint.name),
                });
            }
            finite(|| format!("joints[{idx}].offset"), joint.offset)?;
            check_isometry(&format!("joints[{idx}].before"), &joint.before)?;
            check_isometry(&format!("joints[{idx}].after"), &joint.after)?;
            joint.limits.validate(&joint.name)?;
        }
        let n_joints = joints.len();
        let mut robot = Robot {
            name,
            source,
            kinds: joints.iter().map(|j| j.kind).collect(),
            offsets: joints.iter().map(|j| j.offset).collect(),
            joints,
            world_from_base: Isometry3::identity(),
            flange_from_tcp: Isometry3::identity(),
            chain_links: Vec::new(),
            controller: vec![ControllerJoint::IDENTITY; n_joints],
            fixed: Vec::new(),
            links: Vec::new(),
            tool: Frame::IDENTITY,
            tool_is_identity: true,
            reference_w: crate::manip::ReferenceCache::default(),
        };
        robot.refold();
        Ok(robot)
    }

    /// Builds a robot from a DH or modified-DH table (SI units).
    ///
    /// # Errors
    /// As [`Robot::from_chain`], and non-finite DH parameters (naming the row and field).
    ///
    /// # Example
    /// ```
    /// use robocal_kinematics::{DhConvention, DhJoint, JointKind, JointLimits, Robot};
    /// let link = |a: f64| DhJoint {
    ///     name: format!("j{a}"), kind: JointKind::Revolute, a, alpha: 0.0, d: 0.0,
    ///     theta: 0.0, limits: JointLimits::new(-3.0, 3.0),
    /// };
    /// let planar = Robot::from_dh("planar", DhConvention::StandardDh, vec![link(1.0), link(0.5)])?;
    /// let tip = planar.fk(&[0.0, 0.0])?;
    /// assert!((tip.translation.x - 1.5).abs() < 1e-12);
    /// # Ok::<(), robocal_kinematics::KinematicsError>(())
    /// ```
    pub fn from_dh(
        name: impl Into<String>,
        convention: DhConvention,
        table: Vec<DhJoint>,
    ) -> Result<Robot> {
        let mut joints = Vec::with_capacity(table.len());
        for (idx, row) in table.into_iter().enumerate() {
            for (field, value) in [
                ("a", row.a),
                ("alpha", row.alpha),
                ("d", row.d),
                ("theta", row.theta),
            ] {
                finite(|| format!("joints[{idx}].{field}"), value)?;
            }
            let rx = Isometry3::rotation(Vector3::x() * row.alpha);
            let tx = Isometry3::translation(row.a, 0.0, 0.0);
            let rz = Isometry3::rotation(Vector3::z() * row.theta);
            let tz = Isometry3::translation(0.0, 0.0, row.d);
            let (before, after, offset) = match (convention, row.kind) {
                (DhConvention::ModifiedDh, JointKind::Revolute) => (rx * tx, tz, row.theta),
                (DhConvention::ModifiedDh, JointKind::Prismatic) => {
                    (rx * tx * rz, Isometry3::identity(), row.d)
                }
                (DhConvention::StandardDh, JointKind::Revolute) => {
                    (Isometry3::identity(), tz * tx * rx, row.theta)
                }
                (DhConvention::StandardDh, JointKind::Prismatic) => (rz, tx * rx, row.d),
            };
            joints.push(ChainJoint {
                name: row.name,
                kind: row.kind,
                offset,
                limits: row.limits,
                before,
                after,
            });
        }
        Robot::build(name.into(), ModelSource::Dh(convention), joints)
    }

    fn refold(&mut self) {
        let n = self.joints.len();
        let frame = |iso: &Isometry3<f64>| Frame::from_iso(&to_matrix_iso(iso));
        let mut fixed = Vec::with_capacity(n + 1);
        fixed.push(frame(&(self.world_from_base * self.joints[0].before)));
        for i in 1..n {
            fixed.push(frame(&(self.joints[i - 1].after * self.joints[i].before)));
        }
        fixed.push(frame(&self.joints[n - 1].after));
        self.links = (0..n)
            .map(|i| match (self.kinds[i], fixed[i + 1].as_x_frame()) {
                (JointKind::Revolute, Some(x)) => Link::RevoluteX(x),
                (JointKind::Revolute, None) => Link::Revolute(fixed[i + 1]),
                (JointKind::Prismatic, _) => Link::Prismatic(fixed[i + 1], self.offsets[i]),
            })
            .collect();
        self.fixed = fixed;
        self.tool = frame(&self.flange_from_tcp);
        self.tool_is_identity = self.tool == Frame::IDENTITY;
        self.reference_w = crate::manip::ReferenceCache::default();
    }

    /// The same robot with another base transform (world from base).
    ///
    /// # Errors
    /// A non-finite transform.
    pub fn with_base(mut self, world_from_base: Isometry3<f64>) -> Result<Robot> {
        check_isometry("base", &world_from_base)?;
        self.world_from_base = world_from_base;
        self.refold();
        Ok(self)
    }

    /// The same robot with another tool transform (flange to TCP).
    ///
    /// # Errors
    /// A non-finite transform.
    pub fn with_tool(mut self, flange_from_tcp: Isometry3<f64>) -> Result<Robot> {
        check_isometry("tool", &flange_from_tcp)?;
        self.flange_from_tcp = flange_from_tcp;
        self.refold();
        Ok(self)
    }

    /// Appends a fixed transform after the last joint (a flange that belongs to the arm, as
    /// Franka's 107 mm), keeping the tool as it is.
    ///
    /// # Errors
    /// A non-finite transform.
    pub fn with_flange(mut self, last_link_from_flange: Isometry3<f64>) -> Result<Robot> {
        check_isometry("flange", &last_link_from_flange)?;
        if let Some(last) = self.joints.last_mut() {
            last.after *= last_link_from_flange;
        }
        self.refold();
        Ok(self)
    }

    /// Replaces the joint limits (SI), e.g. to restrict a robot to a cell.
    ///
    /// # Errors
    /// Wrong count, or invalid limits.
    pub fn with_limits(mut self, limits: &[JointLimits]) -> Result<Robot> {
        self.check_len(limits.len())?;
        for (joint, lim) in self.joints.iter_mut().zip(limits) {
            lim.validate(&joint.name)?;
            joint.limits = *lim;
        }
        self.reference_w = crate::manip::ReferenceCache::default();
        Ok(self)
    }

    /// Model name (e.g. `indy7`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Where the model came from.
    pub fn source(&self) -> &ModelSource {
        &self.source
    }

    /// The links the chain runs through, from the base link to the tip link, for a model
    /// read from a URDF; empty for models without named links (DH tables, [`Robot::from_chain`]).
    pub fn chain_links(&self) -> &[String] {
        &self.chain_links
    }

    /// The controller joint convention, one entry per joint (identity unless the model states
    /// one: see [`ControllerJoint`]).
    pub fn controller_map(&self) -> &[ControllerJoint] {
        &self.controller
    }

    /// The same robot with another controller joint convention.
    ///
    /// # Errors
    /// [`KinematicsError::JointCount`] for a wrong count; [`KinematicsError::InvalidModel`]
    /// naming `joints[i].controller_sign` (not +1 or -1), `joints[i].controller_offset` (not
    /// finite) or `joints[i].controller_coupling` (index out of range, the joint itself, a joint
    /// that is coupled itself, a joint of another kind, or a non-finite factor).
    pub fn with_controller_map(mut self, map: Vec<ControllerJoint>) -> Result<Robot> {
        self.check_len(map.len())?;
        for (i, m) in map.iter().enumerate() {
            let bad = |field: &str, reason: String| KinematicsError::InvalidModel {
                field: format!("joints[{i}].{field}"),
                reason,
            };
            if m.sign != 1.0 && m.sign != -1.0 {
                return Err(bad(
                    "controller_sign",
                    format!("must be 1 or -1, got {}", m.sign),
                ));
            }
            if !m.offset.is_finite() {
                return Err(bad(
                    "controller_offset",
                    format!("not finite ({})", m.offset),
                ));
            }
            if let Some((j, factor)) = m.coupling {
                let reason = if j >= map.len() {
                    Some(format!(
                        "joint index {j} is out of range (0..{})",
                        map.len()
                    ))
                } else if j == i {
                    Some("a joint cannot be coupled to itself".to_string())
                } else if map[j].coupling.is_some() {
                    Some(format!(
                        "joint '{}' is coupled itself; couplings do not chain",
                        self.joints[j].name
                    ))
                } else if self.joints[j].kind != self.joints[i].kind {
                    Some(format!(
                        "joint '{}' is of another kind (revolute/prismatic)",
                        self.joints[j].name
                    ))
                } else if !factor.is_finite() {
                    Some(format!("factor is not finite ({factor})"))
                } else {
                    None
                };
                if let Some(reason) = reason {
                    return Err(bad("controller_coupling", reason));
                }
            }
        }
        self.controller = map;
        Ok(self)
    }

    /// Model joint values from the values the controller shows (SI both), without allocating.
    ///
    /// # Errors
    /// Wrong count or non-finite values (as [`Robot::check_joints`]), for `q_controller` or
    /// `out`'s length.
    pub fn model_from_controller_into(&self, q_controller: &[f64], out: &mut [f64]) -> Result<()> {
        self.check_joints(q_controller)?;
        self.check_len(out.len())?;
        for (i, m) in self.controller.iter().enumerate() {
            let coupled = m.coupling.map_or(0.0, |(j, f)| f * q_controller[j]);
            out[i] = m.sign * q_controller[i] + m.offset + coupled;
        }
        Ok(())
    }

    /// Model joint values from the values the controller shows (SI both).
    ///
    /// # Errors
    /// As [`Robot::model_from_controller_into`].
    pub fn model_from_controller(&self, q_controller: &[f64]) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.joints.len()];
        self.model_from_controller_into(q_controller, &mut out)?;
        Ok(out)
    }

    /// The values the controller shows from model joint values (SI both), without
    /// allocating: the inverse of [`Robot::model_from_controller_into`].
    ///
    /// # Errors
    /// Wrong count or non-finite values, for `q_model` or `out`'s length.
    pub fn controller_from_model_into(&self, q_model: &[f64], out: &mut [f64]) -> Result<()> {
        self.check_joints(q_model)?;
        self.check_len(out.len())?;
        // Uncoupled joints first: a coupling only reads an uncoupled joint.
        for (i, m) in self.controller.iter().enumerate() {
            if m.coupling.is_none() {
                out[i] = (q_model[i] - m.offset) * m.sign;
            }
        }
        for (i, m) in self.controller.iter().enumerate() {
            if let Some((j, f)) = m.coupling {
                out[i] = (q_model[i] - m.offset - f * out[j]) * m.sign;
            }
        }
        Ok(())
    }

    /// The values the controller shows from model joint values (SI both).
    ///
    /// # Errors
    /// As [`Robot::controller_from_model_into`].
    pub fn controller_from_model(&self, q_model: &[f64]) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.joints.len()];
        self.controller_from_model_into(q_model, &mut out)?;
        Ok(out)
    }

    pub(crate) fn set_chain_links(&mut self, links: Vec<String>) {
        self.chain_links = links;
    }

    /// Number of joints `n`.
    pub fn n_joints(&self) -> usize {
        self.joints.len()
    }

    /// The joints in chain order.
    pub fn joints(&self) -> &[ChainJoint] {
        &self.joints
    }

    /// Joint names in chain order.
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.joints.iter().map(|j| j.name.as_str())
    }

    /// Limits in chain order.
    pub fn limits(&self) -> impl Iterator<Item = &JointLimits> {
        self.joints.iter().map(|j| &j.limits)
    }

    /// World from base.
    pub fn base(&self) -> &Isometry3<f64> {
        &self.world_from_base
    }

    /// Flange to TCP.
    pub fn tool(&self) -> &Isometry3<f64> {
        &self.flange_from_tcp
    }

    /// An upper bound of the TCP's distance from the base frame's origin over every joint
    /// value within the limits, m: the lengths of the fixed translations of the chain and
    /// the tool added up, plus the largest travel of each prismatic joint. Rotations keep
    /// lengths, so no pose of the TCP lies farther from [`Robot::base`]'s origin. Infinite
    /// when a prismatic joint is unlimited.
    pub fn reach_bound_m(&self) -> f64 {
        let fixed: f64 = self
            .joints
            .iter()
            .map(|j| j.before.translation.vector.norm() + j.after.translation.vector.norm())
            .sum::<f64>()
            + self.flange_from_tcp.translation.vector.norm();
        let travel: f64 = self
            .joints
            .iter()
            .filter(|j| j.kind == JointKind::Prismatic)
            .map(|j| {
                (j.limits.lower + j.offset)
                    .abs()
                    .max((j.limits.upper + j.offset).abs())
            })
            .sum();
        fixed + travel
    }

    /// True when every joint value lies within its limits.
    pub fn within_limits(&self, q: &[f64]) -> bool {
        q.len() == self.joints.len()
            && self
                .joints
                .iter()
                .zip(q)
                .all(|(j, v)| j.limits.contains(*v))
    }

    /// Clamps `q` into the joint limits in place.
    pub fn clamp_to_limits(&self, q: &mut [f64]) {
        for (j, v) in self.joints.iter().zip(q.iter_mut()) {
            *v = j.limits.clamp(*v);
        }
    }

    /// The index and name of the first joint outside its limits, if any.
    pub fn first_limit_violation(&self, q: &[f64]) -> Option<(usize, &str)> {
        self.joints
            .iter()
            .zip(q)
            .position(|(j, v)| !j.limits.contains(*v))
            .map(|i| (i, self.joints[i].name.as_str()))
    }

    /// The smallest distance of any joint to its nearer limit (negative when outside).
    pub fn min_distance_to_limits(&self, q: &[f64]) -> f64 {
        self.joints
            .iter()
            .zip(q)
            .map(|(j, v)| j.limits.distance_to_bound(*v))
            .fold(f64::INFINITY, f64::min)
    }

    /// Checks the count and finiteness of a joint vector.
    ///
    /// # Errors
    /// [`KinematicsError::JointCount`] or [`KinematicsError::NonFinite`] naming `q[i]`.
    pub fn check_joints(&self, q: &[f64]) -> Result<()> {
        self.check_len(q.len())?;
        // One pass without an early exit (straight-line code on the hot path); the bad index
        // is looked for only when there is one.
        if q.iter().fold(true, |ok, v| ok & v.is_finite()) {
            return Ok(());
        }
        match q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            Some((i, v)) => Err(KinematicsError::NonFinite {
                field: format!("q[{i}]"),
                value: *v,
            }),
            None => Ok(()),
        }
    }

    fn check_len(&self, got: usize) -> Result<()> {
        if got == self.joints.len() {
            Ok(())
        } else {
            Err(KinematicsError::JointCount {
                expected: self.joints.len(),
                got,
            })
        }
    }
}
