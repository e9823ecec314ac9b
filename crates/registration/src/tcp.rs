//! Tool (TCP) calibration: the tool transform `flange_from_tcp` from flange poses in which the
//! tool tip touches one fixed point from different orientations, with the diagnostics of a
//! registration (residual per pose, exact leave-one-out, outlier flags, 95 % bounds) and a
//! refusal when the orientations are too similar to determine the TCP.
//!
//! # The position (every method)
//!
//! Pose `i` is `base_from_flange_i = (R_i, p_i)`. The tip `t` (flange frame) touches the fixed
//! point `P` (base frame): `R_i t + p_i = P`. Eliminating `P` (its least-squares value given
//! `t` is the mean `Rbar t + pbar`) leaves the centred system
//!
//! `D t = -c`, `D_i = R_i - Rbar`, `c_i = p_i - pbar` (`3N x 3`),
//!
//! solved by the SVD of `D` (never by the normal equations); then `P = Rbar t + pbar`. The
//! singular values of `D / sqrt(N)` are RMS chord lengths of the orientation differences
//! about the axes perpendicular to each right singular vector: the smallest, as an angle
//! `2 asin(s / 2)`, is the *orientation spread* that says whether the poses determine `t`.
//!
//! # The orientation
//!
//! - `4point`: given (the flange's own orientation unless stated).
//! - `5point`: a `z` row keeps the orientation `R_k` of the `point` row `k` above it with the
//!   TCP moved from the fixed point along the tool's `+z`, so the tool's `z` axis in the
//!   flange frame is `normalize(R_k^T (p_z - p_k))`; the tool frame is the smallest rotation
//!   of the flange frame that takes its `z` onto that axis.
//! - `6point`: an `x` row likewise gives the tool's `x` axis, made perpendicular to `z`
//!   (Gram-Schmidt); `y = z x x`.
//!
//! # The bounds
//!
//! The touch error is taken as independent, isotropic and Gaussian in the base frame with a
//! per-coordinate sigma estimated from the residuals, `s^2 = SSE / (3N - 6)`; the orientation
//! readings are taken as exact. Then (linearised, exact for the position, which is linear)
//! `Cov(t) = s^2 (D^T D)^-1`, `Cov(P) = Rbar Cov(t) Rbar^T + s^2 / N I`, and a direction from
//! a move of length `d` has a per-axis angular variance `2 s^2 / d^2`. Each 95 % bound is the
//! radius within which the error's norm falls with 95 % probability, from those covariances
//! and the `3N - 6` degrees of freedom of `s` (see `quantile::norm_quantile`). The test suite
//! measures the coverage over random pose sets.

mod quantile;

use std::fmt;

use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Point3, Rotation3, UnitQuaternion, Vector3};

use crate::error::{RegistrationError, Result, finite};
use crate::fit::MAX_COORDINATE_M;

/// Most poses one tool calibration takes (a bound on the work, not a practical limit).
pub const MAX_TCP_POSES: usize = 10_000;

/// Fewest `point` rows every method needs: four poses give 12 equations for the 6 unknowns
/// (tip in the flange frame, fixed point in the base frame) and 6 degrees of freedom for the
/// residuals.
pub const MIN_TCP_POINT_POSES: usize = 4;

/// The confidence of every bound this module reports.
pub const TCP_CONFIDENCE: f64 = 0.95;

/// What a pose says (the `role` column of a poses file).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TcpRole {
    /// The tool tip touches the fixed point.
    Point,
    /// The orientation of the `point` row above it, the tip moved from the fixed point along
    /// the tool's `+z`.
    Z,
    /// The orientation of the `point` row above it, the tip moved from the fixed point along
    /// the tool's `+x`.
    X,
}

impl TcpRole {
    /// Every role, in the order of the docs.
    pub const ALL: [TcpRole; 3] = [TcpRole::Point, TcpRole::Z, TcpRole::X];

    /// The name in a poses file.
    pub fn name(self) -> &'static str {
        match self {
            TcpRole::Point => "point",
            TcpRole::Z => "z",
            TcpRole::X => "x",
        }
    }
}

impl fmt::Display for TcpRole {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for TcpRole {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let t = s.trim();
        TcpRole::ALL
            .into_iter()
            .find(|r| r.name().eq_ignore_ascii_case(t))
            .ok_or_else(|| format!("unknown role '{t}' (expected point, z or x)"))
    }
}

/// A tool-calibration method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TcpMethod {
    /// The position from `N >= 4` `point` rows; the orientation given.
    FourPoint,
    /// The position, and the tool's `z` axis from one `z` row.
    FivePoint,
    /// The position, and the whole orientation from one `z` and one `x` row.
    SixPoint,
}

impl TcpMethod {
    /// Every method.
    pub const ALL: [TcpMethod; 3] = [
        TcpMethod::FourPoint,
        TcpMethod::FivePoint,
        TcpMethod::SixPoint,
    ];

    /// The name on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            TcpMethod::FourPoint => "4point",
            TcpMethod::FivePoint => "5point",
            TcpMethod::SixPoint => "6point",
        }
    }

    /// The method the roles of a poses file call for: `6point` with an `x` row, else `5point`
    /// with a `z` row, else `4point`.
    pub fn from_roles(roles: impl IntoIterator<Item = TcpRole>) -> TcpMethod {
        let mut method = TcpMethod::FourPoint;
        for r in roles {
            match r {
                TcpRole::X => return TcpMethod::SixPoint,
                TcpRole::Z => method = TcpMethod::FivePoint,
                TcpRole::Point => {}
            }
        }
        method
    }

    fn needs(self, role: TcpRole) -> bool {
        matches!(
            (self, role),
            (TcpMethod::FivePoint | TcpMethod::SixPoint, TcpRole::Z)
                | (TcpMethod::SixPoint, TcpRole::X)
        )
    }
}

impl fmt::Display for TcpMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for TcpMethod {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let t = s.trim();
        TcpMethod::ALL
            .into_iter()
            .find(|m| m.name().eq_ignore_ascii_case(t))
            .ok_or_else(|| format!("unknown method '{t}' (expected 4point, 5point or 6point)"))
    }
}

/// One flange pose of a tool calibration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TcpPose {
    /// The flange in the robot base frame (metres).
    pub base_from_flange: Isometry3<f64>,
    /// What the pose says.
    pub role: TcpRole,
}

/// Thresholds of the checks. The defaults suit a pointer touched by hand at a few tenths of a
/// millimetre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TcpOptions {
    /// An orientation spread (see the module docs) below this many degrees is a refusal: the
    /// touch error would be magnified more than 57 times along the weakest direction. Default 1.
    pub refuse_spread_deg: f64,
    /// Below this many degrees, a warning. Default 10.
    pub weak_spread_deg: f64,
    /// A pose is a likely outlier when its externally studentised residual
    /// `sqrt(e_i^T (I - H_ii)^-1 e_i)` exceeds `outlier_factor * sqrt(3) * sigma_(-i)`
    /// (`H_ii` its 3x3 block of the hat matrix, `sigma_(-i)` the per-coordinate sigma without
    /// it). Default 3.
    pub outlier_factor: f64,
    /// ... and its leave-one-out residual exceeds this floor (metres). Default `1e-6`.
    pub outlier_floor_m: f64,
    /// A `z` or `x` row whose orientation differs from that of its `point` row by more than
    /// this (degrees) is refused. Default 0.5.
    pub max_role_rotation_deg: f64,
    /// A `z` or `x` row closer to its `point` row than this (metres) is refused. Default 5 mm.
    pub min_direction_length_m: f64,
    /// An `x` direction further than this from perpendicular to `z` (degrees) is refused;
    /// Default 30.
    pub max_perpendicularity_error_deg: f64,
    /// ... further than this, a warning. Default 2.
    pub warn_perpendicularity_error_deg: f64,
}

impl Default for TcpOptions {
    fn default() -> Self {
        Self {
            refuse_spread_deg: 1.0,
            weak_spread_deg: 10.0,
            outlier_factor: 3.0,
            outlier_floor_m: 1e-6,
            max_role_rotation_deg: 0.5,
            min_direction_length_m: 0.005,
            max_perpendicularity_error_deg: 30.0,
            warn_perpendicularity_error_deg: 2.0,
        }
    }
}

/// A non-fatal finding of a tool calibration.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum TcpWarning {
    /// The orientations leave one direction of the TCP weakly determined.
    WeakOrientations {
        /// The orientation spread about the weakest direction (degrees).
        spread_deg: f64,
        /// The weakest direction of the TCP, a unit vector in the flange frame.
        direction_flange: [f64; 3],
        /// What pose to add.
        suggestion: String,
    },
    /// A pose whose leave-one-out residual stands out.
    LikelyOutlier {
        /// Index of the pose (0-based, in the order given).
        index: usize,
        /// Its leave-one-out residual (metres).
        leave_one_out_m: f64,
        /// Per-coordinate residual sigma of the fit without it (metres).
        sigma_without_m: f64,
    },
    /// The `x` row's direction is not perpendicular to the tool's `z`; the perpendicular part
    /// was used.
    NotPerpendicular {
        /// Index of the `x` pose (0-based).
        index: usize,
        /// `|90 deg - angle(x, z)|` in degrees.
        error_deg: f64,
    },
}

impl fmt::Display for TcpWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TcpWarning::WeakOrientations {
                spread_deg,
                direction_flange: d,
                suggestion,
            } => write!(
                f,
                "the orientations are similar: spread {spread_deg:.2} deg about the weakest \
                 direction (flange frame [{:.3}, {:.3}, {:.3}]), so the TCP along it is \
                 sensitive to the touch error; {suggestion}",
                d[0], d[1], d[2]
            ),
            TcpWarning::LikelyOutlier {
                index,
                leave_one_out_m,
                sigma_without_m,
            } => write!(
                f,
                "pose #{} is a likely outlier: leave-one-out residual {:.4} mm, while the \
                 other poses fit with sigma {:.4} mm; touch the point again",
                index + 1,
                leave_one_out_m * 1e3,
                sigma_without_m * 1e3
            ),
            TcpWarning::NotPerpendicular { index, error_deg } => write!(
                f,
                "pose #{} (x): its direction is {error_deg:.2} deg from perpendicular to the \
                 tool's z; its part perpendicular to z was used",
                index + 1
            ),
        }
    }
}

/// The result of a tool calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct TcpCalibration {
    /// The method used.
    pub method: TcpMethod,
    /// The tool transform: the TCP in the flange frame (metres).
    pub flange_from_tcp: Isometry3<f64>,
    /// The fixed point in the robot base frame (metres).
    pub point_base: Point3<f64>,
    /// `R_i t + p_i - P` per pose (metres); `None` for `z` and `x` rows.
    pub residuals: Vec<Option<Vector3<f64>>>,
    /// Norms of the residuals (metres); `None` for `z` and `x` rows.
    pub residual_norms_m: Vec<Option<f64>>,
    /// `sqrt(1/N sum |r_i|^2)` over the `point` rows (metres).
    pub rms_m: f64,
    /// `max |r_i|` (metres).
    pub max_m: f64,
    /// `|(I - H_ii)^-1 e_i|`, the residual of pose `i` under the fit to the others (metres),
    /// exact for this linear fit; `None` for `z` and `x` rows.
    pub leave_one_out_m: Vec<Option<f64>>,
    /// Indices of the poses flagged as likely outliers.
    pub outliers: Vec<usize>,
    /// The per-coordinate touch sigma estimated from the residuals (metres).
    pub sigma_m: f64,
    /// Degrees of freedom of `sigma_m`: `3N - 6`.
    pub dof: usize,
    /// `Cov(t)`, the TCP position's covariance in the flange frame (m^2).
    pub tcp_covariance_m2: Matrix3<f64>,
    /// 95 % bound on the TCP position error (metres).
    pub uncertainty_95_m: f64,
    /// 95 % bound on the fixed point's position error (metres).
    pub point_uncertainty_95_m: f64,
    /// 95 % bound on the tool orientation error (radians): the tilt of `z` (5-point) or the
    /// whole rotation (6-point); `None` when the orientation was given.
    pub uncertainty_95_rad: Option<f64>,
    /// Orientation spreads about the three principal directions (radians), largest first.
    pub orientation_spread_rad: [f64; 3],
    /// The weakest direction of the TCP, a unit vector in the flange frame.
    pub weakest_direction_flange: Vector3<f64>,
    /// Non-fatal findings.
    pub warnings: Vec<TcpWarning>,
}

fn bad_pose(index: usize, role: TcpRole, reason: impl Into<String>) -> RegistrationError {
    RegistrationError::BadTcpPose {
        index,
        role,
        reason: reason.into(),
    }
}

fn check_pose(index: usize, pose: &Isometry3<f64>) -> Result<()> {
    let t = pose.translation.vector;
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let v = finite(|| format!("poses[{index}].translation.{axis}"), t[k])?;
        if v.abs() > MAX_COORDINATE_M {
            return Err(RegistrationError::CoordinateOutOfRange {
                field: format!("poses[{index}].translation.{axis}"),
                value: v,
                limit: MAX_COORDINATE_M,
            });
        }
    }
    let q = pose.rotation.quaternion();
    for (k, name) in ["i", "j", "k", "w"].iter().enumerate() {
        finite(|| format!("poses[{index}].rotation.{name}"), q.coords[k])?;
    }
    Ok(())
}

/// The flange axis (x, y or z) most nearly perpendicular to `v`, by name.
fn most_perpendicular_axis(v: &Vector3<f64>) -> &'static str {
    let a = v.abs();
    if a.x <= a.y && a.x <= a.z {
        "x"
    } else if a.y <= a.z {
        "y"
    } else {
        "z"
    }
}

fn suggestion(v: &Vector3<f64>) -> String {
    format!(
        "add a pose turned by 30 deg or more from the others about the flange's {} axis \
         (any axis perpendicular to [{:.3}, {:.3}, {:.3}] helps)",
        most_perpendicular_axis(v),
        v.x,
        v.y,
        v.z
    )
}

/// The `point` row a `z` or `x` row refers to (the last one above it), checked to keep its
/// orientation; returns that row's index and the flange-frame direction and length of the move.
fn direction_row(
    poses: &[TcpPose],
    index: usize,
    options: &TcpOptions,
) -> Result<(usize, Vector3<f64>, f64)> {
    let role = poses[index].role;
    let Some(reference) = (0..index).rev().find(|&k| poses[k].role == TcpRole::Point) else {
        return Err(bad_pose(
            index,
            role,
            format!(
                "a {role} row needs a point row above it (the pose whose orientation it keeps)"
            ),
        ));
    };
    let r = &poses[reference].base_from_flange;
    let m = &poses[index].base_from_flange;
    let turn = r.rotation.angle_to(&m.rotation).to_degrees();
    if turn > options.max_role_rotation_deg {
        return Err(bad_pose(
            index,
            role,
            format!(
                "its orientation differs by {turn:.3} deg from that of pose #{} (the point row \
                 above it); a {role} row keeps that orientation (at most {} deg off)",
                reference + 1,
                options.max_role_rotation_deg
            ),
        ));
    }
    let d = r.rotation.inverse() * (m.translation.vector - r.translation.vector);
    let length = d.norm();
    if length.is_nan() || length < options.min_direction_length_m {
        return Err(bad_pose(
            index,
            role,
            format!(
                "it is {:.3} mm from pose #{}; move the tool at least {} mm along its +{role}",
                length * 1e3,
                reference + 1,
                options.min_direction_length_m * 1e3
            ),
        ));
    }
    Ok((reference, d / length, length))
}

/// Calibrates the tool transform from flange poses (see the module docs for the method).
///
/// `given_rotation` is the tool's orientation in the flange frame for the 4-point method
/// (`None`: the flange's own); the 5- and 6-point methods measure it and refuse a given one.
///
/// # Errors
/// [`RegistrationError::NonFinite`] / [`RegistrationError::CoordinateOutOfRange`] for a bad
/// pose value; [`RegistrationError::TcpPoseCount`] for fewer than
/// [`MIN_TCP_POINT_POSES`] `point` rows or more than [`MAX_TCP_POSES`] poses;
/// [`RegistrationError::BadTcpPose`] for a role the method does not use, a missing or
/// repeated `z` / `x` row, one that turned, moved too little or whose `x` is nearly parallel
/// to `z`, a given orientation with the 5- or 6-point method;
/// [`RegistrationError::PosesTooSimilar`] when the orientation spread is below
/// [`TcpOptions::refuse_spread_deg`], with the direction and the pose to add.
pub fn calibrate_tcp(
    poses: &[TcpPose],
    method: TcpMethod,
    given_rotation: Option<UnitQuaternion<f64>>,
    options: &TcpOptions,
) -> Result<TcpCalibration> {
    check_inputs(poses, method, given_rotation)?;
    let (z_row, x_row) = direction_rows(poses, method)?;
    let points = point_rows(poses, method)?;
    let fit = fit_position(poses, &points, options)?;
    let mut stats = residual_statistics(poses.len(), &points, &fit, options);
    if fit.spread_deg < options.weak_spread_deg {
        let v = fit.weakest_direction_flange;
        stats.warnings.insert(
            0,
            TcpWarning::WeakOrientations {
                spread_deg: fit.spread_deg,
                direction_flange: [v.x, v.y, v.z],
                suggestion: suggestion(&v),
            },
        );
    }

    // Bounds on the position.
    let nf = points.len() as f64;
    let variance = stats.sigma_m * stats.sigma_m;
    let tcp_covariance_m2 = fit.inverse_gram * variance;
    let point_covariance = fit.r_mean * tcp_covariance_m2 * fit.r_mean.transpose()
        + Matrix3::identity() * (variance / nf);
    let dof_f = stats.dof as f64;
    let uncertainty_95_m =
        quantile::norm_quantile(&eigenvalues(&tcp_covariance_m2), dof_f, TCP_CONFIDENCE);
    let point_uncertainty_95_m =
        quantile::norm_quantile(&eigenvalues(&point_covariance), dof_f, TCP_CONFIDENCE);

    let rows = OrientationRows {
        poses,
        method,
        given_rotation,
        z_row,
        x_row,
        variance,
        dof: dof_f,
    };
    let (rotation, uncertainty_95_rad) = tool_orientation(&rows, options, &mut stats.warnings)?;
    let (t, point, sigma_m) = (fit.t, fit.point, stats.sigma_m);
    let flange_from_tcp = Isometry3::from_parts(t.into(), rotation);
    let finite_result = t.iter().chain(point.iter()).all(|x| x.is_finite())
        && sigma_m.is_finite()
        && rotation.coords.iter().all(|x| x.is_finite());
    if !finite_result {
        return Err(RegistrationError::NonFiniteResult {
            what: "the tool calibration".into(),
            reason: format!(
                "the arithmetic overflowed (residual sigma {sigma_m} m); are the poses in metres?"
            ),
        });
    }
    Ok(TcpCalibration {
        method,
        flange_from_tcp,
        point_base: Point3::from(point),
        residuals: stats.residuals,
        residual_norms_m: stats.residual_norms_m,
        rms_m: stats.rms_m,
        max_m: stats.max_m,
        leave_one_out_m: stats.leave_one_out_m,
        outliers: stats.outliers,
        sigma_m,
        dof: stats.dof,
        tcp_covariance_m2,
        uncertainty_95_m,
        point_uncertainty_95_m,
        uncertainty_95_rad,
        orientation_spread_rad: fit.orientation_spread_rad,
        weakest_direction_flange: fit.weakest_direction_flange,
        warnings: stats.warnings,
    })
}

/// Checks what a calibration is given before any arithmetic: the number of poses, every pose
/// value finite and in range, and a given orientation only for the 4-point method, finite.
fn check_inputs(
    poses: &[TcpPose],
    method: TcpMethod,
    given_rotation: Option<UnitQuaternion<f64>>,
) -> Result<()> {
    if poses.len() > MAX_TCP_POSES {
        return Err(RegistrationError::TcpPoseCount {
            method,
            needed: format!("at most {MAX_TCP_POSES} poses"),
            got: poses.len(),
        });
    }
    for (i, p) in poses.iter().enumerate() {
        check_pose(i, &p.base_from_flange)?;
    }
    if given_rotation.is_some() && method != TcpMethod::FourPoint {
        return Err(RegistrationError::GivenOrientationNotUsed { method });
    }
    if let Some(q) = given_rotation {
        for (k, name) in ["i", "j", "k", "w"].iter().enumerate() {
            finite(|| format!("given_rotation.{name}"), q.coords[k])?;
        }
    }
    Ok(())
}

/// The indices of the `z` and `x` rows, `(z, x)`: a role the method does not use, a `z` / `x`
/// row with no `point` row above it, a second one, or one the method needs and that is
/// missing, is an error.
fn direction_rows(poses: &[TcpPose], method: TcpMethod) -> Result<(Option<usize>, Option<usize>)> {
    let mut z_row = None;
    let mut x_row = None;
    for (i, p) in poses.iter().enumerate() {
        match p.role {
            TcpRole::Point => {}
            role if !method.needs(role) => {
                return Err(bad_pose(
                    i,
                    role,
                    format!(
                        "the {method} method does not use {role} rows (a z row calls for \
                         5point, an x row for 6point)"
                    ),
                ));
            }
            role => {
                let slot = if role == TcpRole::Z {
                    &mut z_row
                } else {
                    &mut x_row
                };
                if !poses[..i].iter().any(|p| p.role == TcpRole::Point) {
                    return Err(bad_pose(
                        i,
                        role,
                        format!(
                            "a {role} row needs a point row above it (the pose whose \
                             orientation it keeps)"
                        ),
                    ));
                }
                if let Some(first) = *slot {
                    return Err(bad_pose(
                        i,
                        role,
                        format!(
                            "a second {role} row (the first is pose #{}); give one",
                            first + 1
                        ),
                    ));
                }
                *slot = Some(i);
            }
        }
    }
    for role in [TcpRole::Z, TcpRole::X] {
        let present = if role == TcpRole::Z { z_row } else { x_row };
        if method.needs(role) && present.is_none() {
            return Err(RegistrationError::TcpPoseCount {
                method,
                needed: format!("one {role} row"),
                got: 0,
            });
        }
    }
    Ok((z_row, x_row))
}

/// The indices of the `point` rows, at least [`MIN_TCP_POINT_POSES`] of them.
fn point_rows(poses: &[TcpPose], method: TcpMethod) -> Result<Vec<usize>> {
    let points: Vec<usize> = (0..poses.len())
        .filter(|&i| poses[i].role == TcpRole::Point)
        .collect();
    let n = points.len();
    if n < MIN_TCP_POINT_POSES {
        return Err(RegistrationError::TcpPoseCount {
            method,
            needed: format!("at least {MIN_TCP_POINT_POSES} point rows"),
            got: n,
        });
    }
    Ok(points)
}

/// The least-squares TCP position of the centred system `D t = -c` and what its SVD says.
struct PositionFit {
    /// `R_k` of every `point` row, in the order of [`point_rows`].
    rotations: Vec<Matrix3<f64>>,
    /// `p_k` of every `point` row.
    positions: Vec<Vector3<f64>>,
    /// `Rbar`, the mean of the rotation matrices.
    r_mean: Matrix3<f64>,
    /// `U` of the SVD of `D` (`3N x 3`).
    u: DMatrix<f64>,
    /// The TCP in the flange frame.
    t: Vector3<f64>,
    /// `(D^T D)^-1 = V S^-2 V^T`.
    inverse_gram: Matrix3<f64>,
    /// The fixed point in the base frame, `P = Rbar t + pbar`.
    point: Vector3<f64>,
    /// Orientation spreads about the principal directions (radians), largest first.
    orientation_spread_rad: [f64; 3],
    /// The weakest direction of the TCP (flange frame).
    weakest_direction_flange: Vector3<f64>,
    /// The smallest spread in degrees.
    spread_deg: f64,
}

/// `R_k` and `p_k` of the `point` rows.
fn point_poses(poses: &[TcpPose], points: &[usize]) -> (Vec<Matrix3<f64>>, Vec<Vector3<f64>>) {
    let rotations: Vec<Matrix3<f64>> = points
        .iter()
        .map(|&i| {
            *poses[i]
                .base_from_flange
                .rotation
                .to_rotation_matrix()
                .matrix()
        })
        .collect();
    let positions: Vec<Vector3<f64>> = points
        .iter()
        .map(|&i| poses[i].base_from_flange.translation.vector)
        .collect();
    (rotations, positions)
}

/// Solves `D t = -c` over the `point` rows by the SVD of `D`, `t = -V S^-1 U^T c`, and refuses
/// an orientation spread below [`TcpOptions::refuse_spread_deg`].
fn fit_position(poses: &[TcpPose], points: &[usize], options: &TcpOptions) -> Result<PositionFit> {
    let n = points.len();
    let nf = n as f64;
    let (rotations, positions) = point_poses(poses, points);
    let r_mean = rotations.iter().fold(Matrix3::zeros(), |a, r| a + r) / nf;
    let p_mean = positions.iter().fold(Vector3::zeros(), |a, p| a + p) / nf;
    let mut d = DMatrix::<f64>::zeros(3 * n, 3);
    let mut c = DVector::<f64>::zeros(3 * n);
    for k in 0..n {
        d.view_mut((3 * k, 0), (3, 3))
            .copy_from(&(rotations[k] - r_mean));
        c.rows_mut(3 * k, 3).copy_from(&(positions[k] - p_mean));
    }
    let svd = d.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Err(RegistrationError::NonFiniteResult {
            what: "the tool calibration".into(),
            reason: "the SVD of the orientation differences did not converge".into(),
        });
    };
    let singular_values = svd.singular_values;
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| singular_values[b].total_cmp(&singular_values[a]));
    let chord = |s: f64| 2.0 * (s / nf.sqrt() / 2.0).min(1.0).asin();
    let orientation_spread_rad = order.map(|k| chord(singular_values[k]));
    let weakest = order[2];
    let weakest_direction_flange =
        Vector3::new(v_t[(weakest, 0)], v_t[(weakest, 1)], v_t[(weakest, 2)]);
    let spread_deg = orientation_spread_rad[2].to_degrees();
    if spread_deg.is_nan() || spread_deg < options.refuse_spread_deg {
        let v = weakest_direction_flange;
        return Err(RegistrationError::PosesTooSimilar {
            spread_deg,
            weakest_direction: [v.x, v.y, v.z],
            reason: format!(
                "the orientations of the {n} point rows differ by {spread_deg:.3} deg about the \
                 weakest direction (flange frame [{:.3}, {:.3}, {:.3}]; at least {} deg needed); \
                 {}",
                v.x,
                v.y,
                v.z,
                options.refuse_spread_deg,
                suggestion(&v)
            ),
        });
    }
    let mut t = Vector3::zeros();
    let mut inverse_gram = Matrix3::zeros(); // (D^T D)^-1 = V S^-2 V^T
    for k in 0..3 {
        let s = singular_values[k];
        let vk = Vector3::new(v_t[(k, 0)], v_t[(k, 1)], v_t[(k, 2)]);
        let uk = u.column(k);
        t -= vk * (uk.dot(&c) / s);
        inverse_gram += vk * vk.transpose() / (s * s);
    }
    let point = r_mean * t + p_mean;
    Ok(PositionFit {
        rotations,
        positions,
        r_mean,
        u,
        t,
        inverse_gram,
        point,
        orientation_spread_rad,
        weakest_direction_flange,
        spread_deg,
    })
}

/// The residuals of a position fit, their statistics, the exact leave-one-out residuals and
/// the outliers they flag (per pose index, `None` for `z` and `x` rows).
struct ResidualStatistics {
    residuals: Vec<Option<Vector3<f64>>>,
    residual_norms_m: Vec<Option<f64>>,
    leave_one_out_m: Vec<Option<f64>>,
    rms_m: f64,
    max_m: f64,
    sigma_m: f64,
    dof: usize,
    outliers: Vec<usize>,
    /// The outlier warnings, in pose order.
    warnings: Vec<TcpWarning>,
}

/// Residuals `e_k = R_k t + p_k - P`, `s^2 = SSE / (3N - 6)`, and for every `point` row the
/// leave-one-out residual `(I - H_kk)^-1 e_k` with `H_kk = U_k U_k^T + I / N`, flagged as an
/// outlier by the rule of [`TcpOptions::outlier_factor`].
fn residual_statistics(
    pose_count: usize,
    points: &[usize],
    fit: &PositionFit,
    options: &TcpOptions,
) -> ResidualStatistics {
    let n = points.len();
    let nf = n as f64;
    let (t, point, u) = (fit.t, fit.point, &fit.u);
    let mut residuals = vec![None; pose_count];
    let mut residual_norms_m = vec![None; pose_count];
    let mut leave_one_out_m = vec![None; pose_count];
    let mut errors = Vec::with_capacity(n);
    for k in 0..n {
        let e = fit.rotations[k] * t + fit.positions[k] - point;
        residuals[points[k]] = Some(e);
        residual_norms_m[points[k]] = Some(e.norm());
        errors.push(e);
    }
    let sse: f64 = errors.iter().map(|e| e.norm_squared()).sum();
    let dof = 3 * n - 6;
    let sigma_m = (sse / dof as f64).sqrt();
    let rms_m = (sse / nf).sqrt();
    let max_m = errors.iter().map(|e| e.norm()).fold(0.0, f64::max);
    let mut warnings = Vec::new();
    let mut outliers = Vec::new();
    let dof_without = (3 * (n - 1)) as f64 - 6.0;
    for k in 0..n {
        // H_kk = U_k U_k^T + I / N: the centred columns and the mean are orthogonal.
        let uk = Matrix3::from_fn(|r, col| u[(3 * k + r, col)]);
        let h = uk * uk.transpose() + Matrix3::identity() / nf;
        let Some(loo) = (Matrix3::identity() - h).lu().solve(&errors[k]) else {
            continue;
        };
        if !loo.iter().all(|x| x.is_finite()) {
            continue;
        }
        leave_one_out_m[points[k]] = Some(loo.norm());
        let quadratic = errors[k].dot(&loo).max(0.0);
        if dof_without >= 1.0 {
            let sigma_without_m = ((sse - quadratic).max(0.0) / dof_without).sqrt();
            if quadratic.sqrt() > options.outlier_factor * 3f64.sqrt() * sigma_without_m
                && loo.norm() > options.outlier_floor_m
            {
                outliers.push(points[k]);
                warnings.push(TcpWarning::LikelyOutlier {
                    index: points[k],
                    leave_one_out_m: loo.norm(),
                    sigma_without_m,
                });
            }
        }
    }
    ResidualStatistics {
        residuals,
        residual_norms_m,
        leave_one_out_m,
        rms_m,
        max_m,
        sigma_m,
        dof,
        outliers,
        warnings,
    }
}

/// The eigenvalues of a symmetric 3x3 matrix, in nalgebra's order.
fn eigenvalues(m: &Matrix3<f64>) -> Vec<f64> {
    m.symmetric_eigenvalues()
        .iter()
        .copied()
        .collect::<Vec<_>>()
}

/// What the orientation step of a calibration reads: the poses, the method, a given
/// orientation, the `z` / `x` rows and the touch variance with its degrees of freedom.
struct OrientationRows<'a> {
    poses: &'a [TcpPose],
    method: TcpMethod,
    given_rotation: Option<UnitQuaternion<f64>>,
    z_row: Option<usize>,
    x_row: Option<usize>,
    /// `s^2`, the per-coordinate touch variance (m^2).
    variance: f64,
    /// The degrees of freedom of `s`.
    dof: f64,
}

/// The tool's orientation in the flange frame and its 95 % bound (radians, `None` when
/// given): the given one (4-point), the smallest turn of `z` onto the `z` row's direction
/// (5-point, bound on the tilt `2 s^2 / d_z^2` per axis), or the frame of the `z` and `x` rows
/// (6-point, see [`six_point_orientation`]).
fn tool_orientation(
    rows: &OrientationRows<'_>,
    options: &TcpOptions,
    warnings: &mut Vec<TcpWarning>,
) -> Result<(UnitQuaternion<f64>, Option<f64>)> {
    let method = rows.method;
    match method {
        TcpMethod::FourPoint => Ok((
            rows.given_rotation.unwrap_or_else(UnitQuaternion::identity),
            None,
        )),
        TcpMethod::FivePoint | TcpMethod::SixPoint => {
            let Some(zi) = rows.z_row else {
                return Err(RegistrationError::TcpPoseCount {
                    method,
                    needed: "one z row".into(),
                    got: 0,
                });
            };
            let (_, z_axis, z_length) = direction_row(rows.poses, zi, options)?;
            let tilt_variance = 2.0 * rows.variance / (z_length * z_length);
            if method == TcpMethod::FivePoint {
                let rotation = UnitQuaternion::rotation_between(&Vector3::z(), &z_axis)
                    .unwrap_or_else(|| {
                        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
                    });
                let bound = quantile::norm_quantile(
                    &[tilt_variance, tilt_variance],
                    rows.dof,
                    TCP_CONFIDENCE,
                );
                Ok((rotation, Some(bound)))
            } else {
                six_point_orientation(rows, z_axis, tilt_variance, options, warnings)
            }
        }
    }
}

/// The 6-point orientation: the `x` row's direction made perpendicular to the tool's `z`
/// (Gram-Schmidt, refused beyond [`TcpOptions::max_perpendicularity_error_deg`]), `y = z x x`,
/// and the bound on the whole rotation (tilt variance twice, turn `2 s^2 / d_x^2`).
fn six_point_orientation(
    rows: &OrientationRows<'_>,
    z_axis: Vector3<f64>,
    tilt_variance: f64,
    options: &TcpOptions,
    warnings: &mut Vec<TcpWarning>,
) -> Result<(UnitQuaternion<f64>, Option<f64>)> {
    let Some(xi) = rows.x_row else {
        return Err(RegistrationError::TcpPoseCount {
            method: rows.method,
            needed: "one x row".into(),
            got: 0,
        });
    };
    let (_, x_raw, x_length) = direction_row(rows.poses, xi, options)?;
    let error_deg = (90.0 - x_raw.dot(&z_axis).clamp(-1.0, 1.0).acos().to_degrees()).abs();
    if error_deg > options.max_perpendicularity_error_deg {
        return Err(bad_pose(
            xi,
            TcpRole::X,
            format!(
                "its direction is {error_deg:.2} deg from perpendicular to the \
                 tool's z (at most {} deg); move along the tool's +x",
                options.max_perpendicularity_error_deg
            ),
        ));
    }
    if error_deg > options.warn_perpendicularity_error_deg {
        warnings.push(TcpWarning::NotPerpendicular {
            index: xi,
            error_deg,
        });
    }
    let x_axis = (x_raw - z_axis * x_raw.dot(&z_axis)).normalize();
    let y_axis = z_axis.cross(&x_axis);
    let matrix = Matrix3::from_columns(&[x_axis, y_axis, z_axis]);
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(matrix));
    let turn_variance = 2.0 * rows.variance / (x_length * x_length);
    let bound = quantile::norm_quantile(
        &[tilt_variance, tilt_variance, turn_variance],
        rows.dof,
        TCP_CONFIDENCE,
    );
    Ok((rotation, Some(bound)))
}
