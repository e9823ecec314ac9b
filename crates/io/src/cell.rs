//! The cell file (TOML): robot, tool, the virtual work object and the registration settings.
//!
//! ```toml
//! robot = "indy7"                 # built-in name, or a model file relative to the cell file
//! length_unit = "mm"              # of every length in this file (default mm)
//! angle_unit = "deg"              # of every angle in this file (default deg)
//! tool = [0, 0, 101, 0, 0, 0]     # flange to TCP, x,y,z,u,v,w (optional)
//! # base_from_object (virtual, from CAD): a pose x,y,z,u,v,w ...
//! base_from_object = [277.31, 241.39, 413.65, 0, 0, 42.4]
//! # ... or a 4x4 matrix, rows; translation in length_unit:
//! # base_from_object_matrix = [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]
//! start_joints = [15.47, -27.05, -9.848, 28.13, -46.88, 0.09291]   # optional
//!
//! pairs = "pairs.csv"             # measured point pairs, relative to the cell file
//! path = "path.csv"               # the path CSV, relative to the cell file (optional)
//! program = "glue.script"         # the robot program, relative to the cell file (optional)
//! work_object = "rdkWObj"         # the program's frame of the registered work object (optional;
//!                                 # default: the program's one frame other than the base)
//! path_frame = "base"             # base (robot base frame, default) | object
//! base_link = "base_link"         # URDF chain start (optional)
//! tip_link = "tool0"              # URDF chain end (optional)
//! # The model's base frame in the robot base frame this file's poses use (optional; for a
//! # model whose base is not the controller's, e.g. the mounting face below it):
//! # base_from_model = [0, 0, -330, 0, 0, 0]
//! tool_axis_free = true           # tool symmetric about its z axis (default false)
//!
//! [tcp]                           # optional: calibrate the tool first (replaces `tool`)
//! poses = "tcp_poses.csv"         # joint readings q1..qn or flange poses x,y,z,u,v,w, with
//!                                 # an optional role column (see `robocal tcp`)
//! method = "6point"               # 4point | 5point | 6point (default: from the roles)
//! angle_unit = "deg"              # of the poses file's angles (default: the cell's)
//! orientation = [0, 0, 0]         # 4point only: the tool's u,v,w (the cell's angle_unit;
//!                                 # default: the `tool`'s orientation, else the flange's)
//!
//! [registration]                  # optional
//! method = "rigid"                # rigid | similarity | affine | three-point
//! measurement_sigma_mm = 0.05     # noise of each measured coordinate (optional; default:
//!                                 # estimated from the residuals); always in mm
//! # pairs = "pairs.csv"           # also accepted here (not in both places)
//!
//! # The controller's joint convention, one entry per joint in chain order (optional; replaces
//! # the model's): model value = sign * J + offset + factor * J(other joint), in this file's
//! # units. E.g. a FANUC URDF whose joint_3 is the pendant's J3 + J2:
//! # [[controller_joints]]  (joint_1, joint_2: empty tables)
//! # [[controller_joints]]
//! # coupling = { joint = "joint_2", factor = 1 }
//! ```
//!
//! Parsing is pure (no file access); resolving the robot and reading the pairs is left to the
//! caller (the CLI).

use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion};
use robocal_kinematics::pose::{AngleUnit, LengthUnit, pose_from_xyzrpy};

use crate::error::{IoError, Result};

#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCell {
    robot: String,
    #[serde(default)]
    length_unit: Option<String>,
    #[serde(default)]
    angle_unit: Option<String>,
    #[serde(default)]
    tool: Option<Vec<f64>>,
    #[serde(default)]
    base_from_object: Option<Vec<f64>>,
    #[serde(default)]
    base_from_object_matrix: Option<Vec<Vec<f64>>>,
    #[serde(default)]
    start_joints: Option<Vec<f64>>,
    #[serde(default)]
    pairs: Option<String>,
    #[serde(default)]
    path: Option<String>,
    #[serde(default)]
    program: Option<String>,
    #[serde(default)]
    path_frame: Option<String>,
    #[serde(default)]
    base_link: Option<String>,
    #[serde(default)]
    tip_link: Option<String>,
    #[serde(default)]
    work_object: Option<String>,
    #[serde(default)]
    base_from_model: Option<Vec<f64>>,
    #[serde(default)]
    controller_joints: Option<Vec<RawControllerJoint>>,
    #[serde(default)]
    tool_axis_free: Option<bool>,
    #[serde(default)]
    mode: Option<String>,
    #[serde(default)]
    w0: Option<f64>,
    #[serde(default)]
    registration: Option<RawRegistration>,
    #[serde(default)]
    tcp: Option<RawTcp>,
}

#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTcp {
    poses: String,
    #[serde(default)]
    method: Option<String>,
    #[serde(default)]
    angle_unit: Option<String>,
    #[serde(default)]
    orientation: Option<Vec<f64>>,
}

/// The cell's `[tcp]` section: the tool is calibrated from robot poses before the run.
#[derive(Debug, Clone, PartialEq)]
pub struct TcpSpec {
    /// The poses file (`poses`), as written: relative to the cell file.
    pub poses: String,
    /// The method (`method`); `None`: the one the poses file's roles call for.
    pub method: Option<robocal_registration::TcpMethod>,
    /// The unit of the poses file's angles (`angle_unit`; default the cell's).
    pub angle_unit: AngleUnit,
    /// The tool's orientation in the flange frame for the 4-point method (`orientation`,
    /// u,v,w in the cell's angle unit), if given.
    pub orientation: Option<nalgebra::UnitQuaternion<f64>>,
}

/// The frame a path's poses are given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PathFrame {
    /// The robot base frame (of the CAD cell): the default of a path without a declaration.
    #[default]
    Base,
    /// The work object's own frame (poses as drawn against the part).
    Object,
}

impl PathFrame {
    /// `base` or `object`, as written in files and flags.
    pub fn as_str(self) -> &'static str {
        match self {
            PathFrame::Base => "base",
            PathFrame::Object => "object",
        }
    }
}

impl std::str::FromStr for PathFrame {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "base" => Ok(PathFrame::Base),
            "object" => Ok(PathFrame::Object),
            other => Err(format!(
                "unknown path frame '{other}' (expected base or object)"
            )),
        }
    }
}

#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawControllerJoint {
    #[serde(default)]
    sign: Option<f64>,
    #[serde(default)]
    offset: Option<f64>,
    #[serde(default)]
    coupling: Option<RawCoupling>,
}

#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCoupling {
    joint: String,
    factor: f64,
}

/// One joint of the controller's convention as a cell file states it (`[[controller_joints]]`):
/// `q_model = sign * J + offset + factor * J(coupled joint)`, `J` the value the controller
/// shows.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerJointSpec {
    /// `1` or `-1` (default 1; checked against the robot by the caller).
    pub sign: f64,
    /// The offset in the file's units (`angle_unit` for a revolute joint, `length_unit` for
    /// a prismatic one: converted by the caller, who knows the joint kinds); default 0.
    pub offset: f64,
    /// The joint whose controller value is added, by name, and the factor.
    pub coupling: Option<(String, f64)>,
}

#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRegistration {
    #[serde(default)]
    method: Option<String>,
    #[serde(default)]
    pairs: Option<String>,
    #[serde(default)]
    measurement_sigma_mm: Option<f64>,
}

/// A parsed cell, SI.
#[derive(Debug, Clone, PartialEq)]
pub struct CellSpec {
    /// Robot: built-in name or model file (as written; relative to the cell file).
    pub robot: String,
    /// Flange to TCP as the `tool` field states it; `None` when the file gives none.
    pub tool: Option<Isometry3<f64>>,
    /// The `[tcp]` section: calibrate the tool from robot poses (see [`TcpSpec`]).
    pub tcp: Option<TcpSpec>,
    /// The virtual work object in the robot base frame (from CAD).
    pub base_from_object: Isometry3<f64>,
    /// Start joints as written, in `angle_unit` (converted by the caller, who knows the joint
    /// kinds), if given.
    pub start_joints: Option<Vec<f64>>,
    /// Units of the file.
    pub length_unit: LengthUnit,
    /// Units of the file.
    pub angle_unit: AngleUnit,
    /// Registration method (default `rigid`).
    pub registration_method: robocal_registration::Method,
    /// Point-pair file (`pairs`, or `[registration] pairs`), as written: relative to the
    /// cell file.
    pub pairs: Option<String>,
    /// Path CSV (`path`), relative to the cell file, if given.
    pub path: Option<String>,
    /// Robot program (`program`, e.g. a URScript or KRL file), relative to the cell file, if
    /// given.
    pub program: Option<String>,
    /// The frame of the path's poses (`path_frame`, default base).
    pub path_frame: PathFrame,
    /// First link of the chain in a URDF with several chains (`base_link`).
    pub base_link: Option<String>,
    /// Last link of the chain (`tip_link`).
    pub tip_link: Option<String>,
    /// The registered work object's frame as the cell's program names it (`work_object`,
    /// e.g. `rdkWObj`, `UF1`, `BASE_DATA[1]`), if given: only its motions are corrected.
    pub work_object: Option<String>,
    /// The model's base frame in the robot base frame the cell's poses use
    /// (`base_from_model`), if given.
    pub base_from_model: Option<Isometry3<f64>>,
    /// The controller's joint convention (`[[controller_joints]]`), if given: replaces the
    /// model's.
    pub controller_joints: Option<Vec<ControllerJointSpec>>,
    /// The tool is symmetric about its z axis (`tool_axis_free`, default false): the
    /// rotation about it is free, and `robocal::calibrate` searches it where the path is not
    /// feasible as programmed (`robocal_pathregen::regenerate_tool_axis_free`).
    pub tool_axis_free: bool,
    /// The noise of each measured coordinate, m (`[registration] measurement_sigma_mm`,
    /// always millimetres): the sigma of the uncertainty bounds; `None`: estimated from the
    /// registration's residuals.
    pub measurement_sigma_m: Option<f64>,
    /// How `calibrate` corrects the cell's program (`mode`: `targets` or `frame`), as
    /// written; checked by the caller, which knows the modes. `None`: targets.
    pub mode: Option<String>,
    /// The damping threshold `W0` of eq 3.17 (`w0`, SI, > 0), if given.
    pub w0: Option<f64>,
}

fn cell_err(source: &str, field: &str, reason: impl Into<String>) -> IoError {
    IoError::Cell {
        source_name: source.to_string(),
        field: field.to_string(),
        reason: reason.into(),
    }
}

fn finite_all(source: &str, field: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(cell_err(
            source,
            &format!("{field}[{i}]"),
            "not a finite number",
        )),
        None => Ok(()),
    }
}

fn pose6(source: &str, field: &str, v: &[f64], l: f64, a: f64) -> Result<Isometry3<f64>> {
    if v.len() != 6 {
        return Err(cell_err(
            source,
            field,
            format!("expected 6 numbers x,y,z,u,v,w, got {}", v.len()),
        ));
    }
    finite_all(source, field, v)?;
    Ok(pose_from_xyzrpy([
        v[0] * l,
        v[1] * l,
        v[2] * l,
        v[3] * a,
        v[4] * a,
        v[5] * a,
    ]))
}

/// A 4x4 homogeneous matrix (rows) as an isometry; its rotation part must be orthonormal
/// within 1e-3 (a CAD export prints 4 digits) and is re-orthonormalised by the SVD.
fn matrix_pose(source: &str, field: &str, rows: &[Vec<f64>], l: f64) -> Result<Isometry3<f64>> {
    if rows.len() != 4 || rows.iter().any(|r| r.len() != 4) {
        return Err(cell_err(
            source,
            field,
            "expected a 4x4 matrix (4 rows of 4 numbers)",
        ));
    }
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    finite_all(source, field, &flat)?;
    let m = Matrix4::from_row_slice(&flat);
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    let err = (r.transpose() * r - Matrix3::identity()).abs().max();
    if err > 1e-3 || r.determinant() <= 0.0 {
        return Err(cell_err(
            source,
            field,
            format!(
                "rotation part is not a rotation (|R^T R - I| = {err:.2e}, det = {:.4})",
                r.determinant()
            ),
        ));
    }
    let rot = Rotation3::from_matrix(&r);
    Ok(Isometry3::from_parts(
        Translation3::new(m[(0, 3)] * l, m[(1, 3)] * l, m[(2, 3)] * l),
        UnitQuaternion::from_rotation_matrix(&rot),
    ))
}

/// `[[controller_joints]]` with every number finite and every sign 1 or -1.
fn controller_joints(source: &str, raw: &[RawControllerJoint]) -> Result<Vec<ControllerJointSpec>> {
    raw.iter()
        .enumerate()
        .map(|(i, j)| {
            let field = |name: &str| format!("controller_joints[{i}].{name}");
            let sign = j.sign.unwrap_or(1.0);
            if sign != 1.0 && sign != -1.0 {
                return Err(cell_err(
                    source,
                    &field("sign"),
                    format!("must be 1 or -1, got {sign}"),
                ));
            }
            let offset = j.offset.unwrap_or(0.0);
            if !offset.is_finite() {
                return Err(cell_err(source, &field("offset"), "not a finite number"));
            }
            let coupling = match &j.coupling {
                None => None,
                Some(c) if !c.factor.is_finite() => {
                    return Err(cell_err(
                        source,
                        &field("coupling.factor"),
                        "not a finite number",
                    ));
                }
                Some(c) => Some((c.joint.clone(), c.factor)),
            };
            Ok(ControllerJointSpec {
                sign,
                offset,
                coupling,
            })
        })
        .collect()
}

fn tcp_spec(source: &str, raw: RawTcp, cell_angle: AngleUnit) -> Result<TcpSpec> {
    if raw.poses.trim().is_empty() {
        return Err(cell_err(
            source,
            "tcp.poses",
            "empty: name the poses file (relative to the cell file)",
        ));
    }
    let method = match raw.method {
        Some(m) => Some(
            m.parse::<robocal_registration::TcpMethod>()
                .map_err(|e| cell_err(source, "tcp.method", e))?,
        ),
        None => None,
    };
    let angle_unit = match raw.angle_unit {
        Some(u) => u
            .parse()
            .map_err(|e: robocal_kinematics::KinematicsError| {
                cell_err(source, "tcp.angle_unit", e.to_string())
            })?,
        None => cell_angle,
    };
    let orientation = match raw.orientation {
        Some(v) => {
            if v.len() != 3 {
                return Err(cell_err(
                    source,
                    "tcp.orientation",
                    format!("expected 3 numbers u,v,w, got {}", v.len()),
                ));
            }
            finite_all(source, "tcp.orientation", &v)?;
            if method.is_some_and(|m| m != robocal_registration::TcpMethod::FourPoint) {
                return Err(cell_err(
                    source,
                    "tcp.orientation",
                    "is for the 4-point method; the 5- and 6-point methods measure the \
                     orientation",
                ));
            }
            let a = cell_angle.to_si_factor();
            Some(pose_from_xyzrpy([0.0, 0.0, 0.0, v[0] * a, v[1] * a, v[2] * a]).rotation)
        }
        None => None,
    };
    Ok(TcpSpec {
        poses: raw.poses,
        method,
        angle_unit,
        orientation,
    })
}

impl CellSpec {
    /// Parses a cell file's text; `source` names it in errors.
    ///
    /// # Errors
    /// [`IoError::Cell`] naming the field (TOML syntax errors name the line).
    ///
    /// # Example
    /// ```
    /// use robocal_io::CellSpec;
    /// let cell = CellSpec::parse("robot = \"indy7\"\nbase_from_object = [500, 0, 200, 0, 0, 90]\n", "cell.toml")?;
    /// assert_eq!(cell.robot, "indy7");
    /// assert!((cell.base_from_object.translation.x - 0.5).abs() < 1e-12);
    /// assert_eq!(cell.registration_method, robocal_registration::Method::Rigid);
    /// # Ok::<(), robocal_io::IoError>(())
    /// ```
    pub fn parse(text: &str, source: &str) -> Result<CellSpec> {
        let raw = raw_cell(text, source)?;
        let (length_unit, angle_unit) = file_units(&raw, source)?;
        let l = length_unit.to_si_factor();
        let a = angle_unit.to_si_factor();
        let tool = match &raw.tool {
            Some(v) => Some(pose6(source, "tool", v, l, a)?),
            None => None,
        };
        let tcp = match raw.tcp {
            Some(t) => Some(tcp_spec(source, t, angle_unit)?),
            None => None,
        };
        let base_from_model = match &raw.base_from_model {
            Some(v) => Some(pose6(source, "base_from_model", v, l, a)?),
            None => None,
        };
        let controller_joints = match &raw.controller_joints {
            None => None,
            Some(joints) => Some(controller_joints(source, joints)?),
        };
        let base_from_object = base_from_object(
            source,
            raw.base_from_object.as_deref(),
            raw.base_from_object_matrix.as_deref(),
            (l, a),
        )?;
        if let Some(q) = &raw.start_joints {
            finite_all(source, "start_joints", q)?;
        }
        let registration = registration_settings(source, raw.registration, raw.pairs)?;
        let path_frame = match raw.path_frame.as_deref() {
            None => PathFrame::Base,
            Some(f) => f
                .parse()
                .map_err(|e: String| cell_err(source, "path_frame", e))?,
        };
        if let Some(w0) = raw.w0
            && !(w0.is_finite() && w0 > 0.0)
        {
            return Err(cell_err(
                source,
                "w0",
                format!("must be > 0 (and finite), got {w0}"),
            ));
        }
        Ok(CellSpec {
            robot: raw.robot,
            tool,
            tcp,
            base_from_object,
            start_joints: raw.start_joints,
            length_unit,
            angle_unit,
            registration_method: registration.method,
            pairs: registration.pairs,
            path: raw.path,
            program: raw.program,
            path_frame,
            base_link: raw.base_link,
            tip_link: raw.tip_link,
            work_object: raw.work_object,
            base_from_model,
            controller_joints,
            tool_axis_free: raw.tool_axis_free.unwrap_or(false),
            measurement_sigma_m: registration.measurement_sigma_m,
            mode: raw.mode,
            w0: raw.w0,
        })
    }
}

/// The cell file's TOML as its raw fields; a syntax error or an unknown field names its
/// line.
fn raw_cell(text: &str, source: &str) -> Result<RawCell> {
    toml::from_str(text).map_err(|e| {
        let line = e
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        cell_err(
            source,
            &line.map_or("toml".into(), |l| format!("line {l}")),
            e.message().to_string(),
        )
    })
}

/// The file's `length_unit` (default mm) and `angle_unit` (default deg).
fn file_units(raw: &RawCell, source: &str) -> Result<(LengthUnit, AngleUnit)> {
    let length_unit: LengthUnit = raw.length_unit.as_deref().unwrap_or("mm").parse().map_err(
        |e: robocal_kinematics::KinematicsError| cell_err(source, "length_unit", e.to_string()),
    )?;
    let angle_unit: AngleUnit = raw.angle_unit.as_deref().unwrap_or("deg").parse().map_err(
        |e: robocal_kinematics::KinematicsError| cell_err(source, "angle_unit", e.to_string()),
    )?;
    Ok((length_unit, angle_unit))
}

/// The virtual work object's pose, from exactly one of `base_from_object` (a pose) and
/// `base_from_object_matrix` (a 4x4 matrix); `(l, a)` are the file's SI factors of length
/// and angle.
fn base_from_object(
    source: &str,
    pose: Option<&[f64]>,
    matrix: Option<&[Vec<f64>]>,
    (l, a): (f64, f64),
) -> Result<Isometry3<f64>> {
    match (pose, matrix) {
        (Some(_), Some(_)) => Err(cell_err(
            source,
            "base_from_object",
            "give either base_from_object or base_from_object_matrix, not both",
        )),
        (Some(v), None) => pose6(source, "base_from_object", v, l, a),
        (None, Some(m)) => matrix_pose(source, "base_from_object_matrix", m, l),
        (None, None) => Err(cell_err(
            source,
            "base_from_object",
            "missing: the virtual work object's pose in the robot base frame",
        )),
    }
}

/// The registration settings of a cell file, checked.
struct RegistrationSettings {
    /// `[registration] method` (default rigid).
    method: robocal_registration::Method,
    /// The point-pair file, from the top level or `[registration]`.
    pairs: Option<String>,
    /// `[registration] measurement_sigma_mm`, in metres.
    measurement_sigma_m: Option<f64>,
}

/// The `[registration]` section and the top-level `pairs` (`top_pairs`): a positive sigma,
/// a known method, the pairs file given in one place at most.
fn registration_settings(
    source: &str,
    registration: Option<RawRegistration>,
    top_pairs: Option<String>,
) -> Result<RegistrationSettings> {
    let (method, reg_pairs, sigma_mm) = match registration {
        Some(r) => (r.method, r.pairs, r.measurement_sigma_mm),
        None => (None, None, None),
    };
    let measurement_sigma_m = match sigma_mm {
        Some(v) if !(v.is_finite() && v > 0.0) => {
            return Err(cell_err(
                source,
                "registration.measurement_sigma_mm",
                format!("must be a positive number of millimetres, got {v}"),
            ));
        }
        Some(v) => Some(v * 1e-3),
        None => None,
    };
    let method = match method {
        Some(name) => name
            .parse()
            .map_err(|e: String| cell_err(source, "registration.method", e))?,
        None => robocal_registration::Method::Rigid,
    };
    let pairs = match (top_pairs, reg_pairs) {
        (Some(_), Some(_)) => {
            return Err(cell_err(
                source,
                "pairs",
                "given both at the top level and in [registration]: keep one",
            ));
        }
        (a, b) => a.or(b),
    };
    Ok(RegistrationSettings {
        method,
        pairs,
        measurement_sigma_m,
    })
}
