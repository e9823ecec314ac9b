//! `robocal.tcp`: the tool transform (flange to TCP) from robot poses in which the tool tip
//! touches one fixed point, through the `robocal` facade (what `robocal tcp` runs).

use nalgebra::Isometry3;
use numpy::PyArray1;
use pyo3::prelude::*;
use robocal::tcp::{ToolCalibration, calibrate_tool};
use robocal_io::{FlangeReading, TcpPoseRow, TcpPoses, parse_tcp_poses_csv, read_text};
use robocal_kinematics::pose::{AngleUnit, xyzrpy_from_pose};
use robocal_registration::{MAX_TCP_POSES, TcpMethod, TcpOptions, TcpRole};

use crate::convert::{self, ArrayIn};
use crate::error;
use crate::robot::Robot;

/// A tool calibration (lengths in metres, angles in radians).
#[pyclass(module = "robocal", name = "TcpResult", frozen, get_all)]
pub struct TcpResult {
    /// `flange_from_tcp`, (4, 4): the TCP in the flange frame.
    pub tool: Py<PyAny>,
    /// The same as `[x, y, z, roll, pitch, yaw]`, (6,), m and rad, `R = Rz(yaw) Ry(pitch)
    /// Rx(roll)`.
    pub tool_xyzrpy: Py<PyAny>,
    /// The fixed point the tip touched, robot base frame, (3,), m.
    pub point_base: Py<PyAny>,
    /// `4point`, `5point` or `6point`.
    pub method: String,
    /// Per pose: the TCP's distance from the fixed point, (n,), m; NaN for `z` / `x` rows.
    pub residuals: Py<PyAny>,
    /// Per pose: the same with the pose left out of the fit, (n,), m; NaN for `z` / `x`.
    pub leave_one_out_m: Py<PyAny>,
    /// Indices (0-based) of the poses flagged as likely outliers.
    pub outliers: Vec<usize>,
    /// The line of every pose in the poses file (1-based; for arrays the row, from 1).
    pub lines: Vec<usize>,
    /// RMS of the residuals, m.
    pub rms_m: f64,
    /// The per-coordinate touch sigma estimated from the residuals, m.
    pub sigma_m: f64,
    /// Its degrees of freedom, `3N - 6`.
    pub dof: usize,
    /// 95 % bound of the TCP position error, m.
    pub uncertainty_95_m: f64,
    /// 95 % bound of the tool orientation error, rad; `None` when the orientation was given.
    pub uncertainty_95_rad: Option<f64>,
    /// 95 % bound of the fixed point's position error, m.
    pub point_uncertainty_95_m: f64,
    /// Orientation spread about the three principal directions, (3,), rad, largest first.
    pub orientation_spread_rad: Py<PyAny>,
    /// Findings that do not stop the calibration (similar orientations, likely outliers), as
    /// sentences naming the poses by line.
    pub warnings: Vec<String>,
}

#[pymethods]
impl TcpResult {
    fn __repr__(&self) -> String {
        format!(
            "TcpResult(method={:?}, uncertainty_95_m={:.3e}, rms_m={:.3e}, warnings={})",
            self.method,
            self.uncertainty_95_m,
            self.rms_m,
            self.warnings.len()
        )
    }
}

fn role_of(text: &str, row: usize) -> PyResult<TcpRole> {
    if text.trim().is_empty() {
        return Ok(TcpRole::Point);
    }
    text.parse()
        .map_err(|e: String| error(format!("roles[{row}]: {e}")))
}

fn angle_unit_of(text: &str) -> PyResult<AngleUnit> {
    text.parse()
        .map_err(|e: robocal_kinematics::KinematicsError| error(format!("angle_unit: {e}")))
}

/// The poses of the array inputs as a poses "file" whose lines are the rows (from 1).
fn poses_from_arrays(
    joints: Option<&ArrayIn<'_>>,
    flange_poses: Option<&ArrayIn<'_>>,
    roles: Option<Vec<String>>,
    robot: Option<&Robot>,
    angle: f64,
) -> PyResult<TcpPoses> {
    let (readings, joint_count, source) = match (joints, flange_poses) {
        (Some(q), None) => {
            let (rows, dof) = joint_readings(q, robot, angle)?;
            (rows, Some(dof), "joints")
        }
        (None, Some(p)) => (flange_readings(p, angle)?, None, "flange_poses"),
        _ => {
            return Err(error(
                "give the poses one way: a poses file, joints (n, dof) or flange_poses \
                 (n, 4, 4) / (n, 6)",
            ));
        }
    };
    if readings.is_empty() || readings.len() > MAX_TCP_POSES {
        return Err(error(format!(
            "{source}: {} poses; a tool calibration takes 1 to {MAX_TCP_POSES}",
            readings.len()
        )));
    }
    let roles: Vec<TcpRole> = match roles {
        Some(r) => {
            if r.len() != readings.len() {
                return Err(error(format!(
                    "roles: {} entries for {} poses",
                    r.len(),
                    readings.len()
                )));
            }
            r.iter()
                .enumerate()
                .map(|(i, t)| role_of(t, i))
                .collect::<PyResult<_>>()?
        }
        None => vec![TcpRole::Point; readings.len()],
    };
    Ok(TcpPoses {
        source_name: source.to_string(),
        rows: readings
            .into_iter()
            .zip(roles)
            .enumerate()
            .map(|(i, (reading, role))| TcpPoseRow {
                line: i + 1,
                role,
                reading,
            })
            .collect(),
        joint_count,
    })
}

/// Joint readings (n, dof) of `robot`, angles scaled to SI by `angle`, and the robot's
/// number of joints.
fn joint_readings(
    q: &ArrayIn<'_>,
    robot: Option<&Robot>,
    angle: f64,
) -> PyResult<(Vec<FlangeReading>, usize)> {
    let Some(robot) = robot else {
        return Err(error(
            "joints: a robot is needed to turn joint readings into flange poses",
        ));
    };
    let dof = robot.inner().n_joints();
    let (flat, n, _) = convert::joint_rows(&q.as_array(), dof, "joints")?;
    let rows: Vec<FlangeReading> = flat
        .chunks(dof)
        .map(|r| FlangeReading::Joints(r.iter().map(|v| v * angle).collect()))
        .collect();
    if rows.len() != n {
        return Err(error("joints: expected (n, dof) joint readings"));
    }
    Ok((rows, dof))
}

/// Flange poses, (n, 4, 4) matrices or (n, 6) `x, y, z, roll, pitch, yaw` rows (m, the
/// angles scaled to SI by `angle`).
fn flange_readings(p: &ArrayIn<'_>, angle: f64) -> PyResult<Vec<FlangeReading>> {
    let view = p.as_array();
    let poses = match view.shape() {
        [_, 6] => view
            .outer_iter()
            .enumerate()
            .map(|(i, r)| {
                convert::pose_from_xyzrpy_checked(
                    [r[0], r[1], r[2], r[3] * angle, r[4] * angle, r[5] * angle],
                    &format!("flange_poses[{i}]"),
                )
            })
            .collect::<PyResult<Vec<Isometry3<f64>>>>()?,
        [_, 4, 4] => convert::poses(&view, "flange_poses")?.poses,
        shape => {
            return Err(error(format!(
                "flange_poses: expected shape (n, 4, 4) or (n, 6), got {}",
                convert::shape_str(shape)
            )));
        }
    };
    Ok(poses.into_iter().map(FlangeReading::Pose).collect())
}

fn result(py: Python<'_>, c: &ToolCalibration) -> TcpResult {
    let fit = &c.fit;
    let nan = |v: &Option<f64>| v.unwrap_or(f64::NAN);
    let p = fit.point_base;
    TcpResult {
        tool: convert::matrix4_to_py(py, &fit.flange_from_tcp.to_homogeneous())
            .into_any()
            .unbind(),
        tool_xyzrpy: PyArray1::from_slice(py, &xyzrpy_from_pose(&fit.flange_from_tcp))
            .into_any()
            .unbind(),
        point_base: PyArray1::from_slice(py, &[p.x, p.y, p.z])
            .into_any()
            .unbind(),
        method: fit.method.name().to_string(),
        residuals: PyArray1::from_iter(py, fit.residual_norms_m.iter().map(nan))
            .into_any()
            .unbind(),
        leave_one_out_m: PyArray1::from_iter(py, fit.leave_one_out_m.iter().map(nan))
            .into_any()
            .unbind(),
        outliers: fit.outliers.clone(),
        lines: c.lines.clone(),
        rms_m: fit.rms_m,
        sigma_m: fit.sigma_m,
        dof: fit.dof,
        uncertainty_95_m: fit.uncertainty_95_m,
        uncertainty_95_rad: fit.uncertainty_95_rad,
        point_uncertainty_95_m: fit.point_uncertainty_95_m,
        orientation_spread_rad: PyArray1::from_slice(py, &fit.orientation_spread_rad)
            .into_any()
            .unbind(),
        warnings: c.warnings.clone(),
    }
}

/// Calibrates the tool (flange to TCP) from robot poses in which the tool tip touches one
/// fixed point from different orientations (`robocal tcp`).
///
/// The poses come one way: `poses`, a CSV file as `robocal tcp --poses` reads it (joint
/// readings `q1..qn` or flange poses `x,y,z,u,v,w` in mm and degrees, an optional `role`
/// column); `joints`, (n, dof) joint readings as the controller shows them (mapped through
/// the robot model's controller convention); or `flange_poses`, (n, 4, 4) or (n, 6)
/// `[x, y, z, roll, pitch, yaw]` flange poses in the robot base frame, metres. `roles` gives
/// `point`, `z` or `x` per array row (default all `point`). `robot` is needed for joint
/// readings. `angle_unit` (`deg` or `rad`) is the unit of the file's angles (default `deg`,
/// as on the command line) and of the arrays' angles (default `rad`, as everywhere in this
/// package). `method`: `4point` (the position; the orientation is `orientation`, a (3,)
/// roll, pitch, yaw in rad, else the flange's), `5point` or `6point` (also the orientation,
/// from `z` / `x` rows); default: what the roles call for.
///
/// Raises `RobocalError` with the reason (and the pose to add or fix) when the poses cannot
/// determine the TCP.
#[pyfunction]
#[pyo3(signature = (robot=None, poses=None, *, joints=None, flange_poses=None, roles=None, method=None, angle_unit=None, orientation=None))]
#[allow(clippy::too_many_arguments)]
pub fn tcp<'py>(
    py: Python<'py>,
    robot: Option<&Robot>,
    poses: Option<std::path::PathBuf>,
    joints: Option<ArrayIn<'py>>,
    flange_poses: Option<ArrayIn<'py>>,
    roles: Option<Vec<String>>,
    method: Option<&str>,
    angle_unit: Option<&str>,
    orientation: Option<ArrayIn<'py>>,
) -> PyResult<TcpResult> {
    let unit = match angle_unit {
        Some(u) => Some(angle_unit_of(u)?),
        None => None,
    };
    let file = match poses {
        Some(path) => {
            if joints.is_some() || flange_poses.is_some() || roles.is_some() {
                return Err(error(
                    "give the poses one way: a poses file, or joints / flange_poses (with roles)",
                ));
            }
            let name = path.display().to_string();
            let text = read_text(&path).map_err(error)?;
            parse_tcp_poses_csv(&text, unit.unwrap_or(AngleUnit::Deg), &name).map_err(error)?
        }
        None => poses_from_arrays(
            joints.as_ref(),
            flange_poses.as_ref(),
            roles,
            robot,
            unit.unwrap_or(AngleUnit::Rad).to_si_factor(),
        )?,
    };
    let method = match method {
        Some(m) => Some(
            m.parse::<TcpMethod>()
                .map_err(|e| error(format!("method: {e}")))?,
        ),
        None => None,
    };
    let orientation = match &orientation {
        Some(o) => {
            let v: Vec<f64> = o.as_array().iter().copied().collect();
            let [u, p, w] = v.as_slice() else {
                return Err(error(format!(
                    "orientation: expected 3 numbers roll, pitch, yaw (rad), got {}",
                    v.len()
                )));
            };
            Some(
                convert::pose_from_xyzrpy_checked([0.0, 0.0, 0.0, *u, *p, *w], "orientation")?
                    .rotation,
            )
        }
        None => None,
    };
    let robot = robot.map(Robot::inner);
    let calibration = py
        .detach(|| calibrate_tool(&file, robot, method, orientation, &TcpOptions::default()))
        .map_err(error)?;
    Ok(result(py, &calibration))
}
