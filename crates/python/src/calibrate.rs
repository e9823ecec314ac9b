//! `robocal.calibrate`: register the real work object, move the path onto it and check it,
//! through the `robocal` facade (what `robocal calibrate` runs).

use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyArray3};
use pyo3::prelude::*;
use robocal::{CalibrateOptions, Cell};
use robocal_io::PointPairs;
use robocal_pathregen::Params;
use robocal_registration::Method;

use crate::check::path_from_poses;
use crate::convert::{self, ArrayIn};
use crate::error;
use crate::robot::{Robot, single_joints};

/// One `(4, 4)` pose (or `(6,)` x, y, z, roll, pitch, yaw) argument.
pub(crate) fn single_pose(a: &ArrayIn<'_>, what: &str) -> PyResult<nalgebra::Isometry3<f64>> {
    let view = a.as_array();
    let p = convert::poses(&view, what)?;
    match (p.single, p.poses.as_slice()) {
        (true, [pose]) => Ok(*pose),
        _ => Err(error(format!(
            "{what}: expected one pose, (4, 4) or (6,), got shape {}",
            convert::shape_str(view.shape())
        ))),
    }
}

/// Point pairs from `base_pts` and `object_pts` ((n, 3) each, metres); row i is "line" i + 1
/// in the library's messages.
pub(crate) fn point_pairs(
    base_pts: &ArrayIn<'_>,
    object_pts: &ArrayIn<'_>,
) -> PyResult<PointPairs> {
    let base = convert::points(&base_pts.as_array(), "base_pts")?;
    let object = convert::points(&object_pts.as_array(), "object_pts")?;
    if base.len() != object.len() {
        return Err(error(format!(
            "base_pts has {} points, object_pts has {}: they must be pairs",
            base.len(),
            object.len()
        )));
    }
    let lines = (1..=base.len()).collect();
    Ok(PointPairs {
        base,
        object,
        lines,
    })
}

/// Calibrates a robot program path to the real work object.
///
/// `base_pts` (n, 3) are measured points in the robot base frame and `object_pts` (n, 3)
/// the same points in the work-object (CAD) frame, metres. `path_poses` ((n, 4, 4) or
/// (n, 6)) is the TCP path in the work-object frame; `base_from_virtual` ((4, 4) or (6,))
/// places the CAD work object in the robot base frame. The real work object is fitted with
/// `method` (rigid, similarity, affine, three-point), the path is moved onto it and followed
/// with closed-loop IK from `start_q` (or, without it, on the best IK branch; with
/// `allow_branch_change` other branches of `start_q` are tried when the result is infeasible),
/// with the step rule `rule` (a `robocal ik --rule` name; default `wdls`) damped from `w0` and
/// `mu0` (eq 3.17; the library's defaults 0.01 and 0.1).
///
/// Returns `(report, base_path)`: the report.json document as a dict, with a `calibration`
/// section (`base_from_real`, `base_correction`, residuals, per-waypoint corrections in m),
/// and the corrected path as an (n, 4, 4) array in the robot base frame, metres.
#[pyfunction]
#[pyo3(signature = (robot, base_pts, object_pts, path_poses, base_from_virtual, *, start_q=None, method="rigid", moves=None, allow_branch_change=false, rule=None, w0=None, mu0=None, step_length_m=None, step_angle_rad=None, max_deviation_position_m=None, max_deviation_rotation_rad=None, max_joint_step_rad=None))]
#[allow(clippy::too_many_arguments)]
pub fn calibrate<'py>(
    py: Python<'py>,
    robot: &Robot,
    base_pts: ArrayIn<'py>,
    object_pts: ArrayIn<'py>,
    path_poses: ArrayIn<'py>,
    base_from_virtual: ArrayIn<'py>,
    start_q: Option<ArrayIn<'py>>,
    method: &str,
    moves: Option<&str>,
    allow_branch_change: bool,
    rule: Option<&str>,
    w0: Option<f64>,
    mu0: Option<f64>,
    step_length_m: Option<f64>,
    step_angle_rad: Option<f64>,
    max_deviation_position_m: Option<f64>,
    max_deviation_rotation_rad: Option<f64>,
    max_joint_step_rad: Option<f64>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyArray3<f64>>)> {
    let rs = robot.inner();
    let pairs = point_pairs(&base_pts, &object_pts)?;
    let path = path_from_poses(&path_poses, moves)?;
    let bfv = single_pose(&base_from_virtual, "base_from_virtual")?;
    let method: Method = method
        .parse()
        .map_err(|e: String| error(format!("method: {e}")))?;
    let start = match &start_q {
        Some(q) => Some(single_joints(q, rs.n_joints(), "start_q")?),
        None => None,
    };
    let mut cell = Cell::new(rs.clone(), bfv);
    cell.method = method;
    let d = Params::default();
    let rule = match rule {
        Some(name) => name.parse().map_err(error)?,
        None => d.rule,
    };
    let options = CalibrateOptions {
        params: Params {
            rule,
            w0: w0.unwrap_or(d.w0),
            mu0: mu0.unwrap_or(d.mu0),
            step_length_m: step_length_m.unwrap_or(d.step_length_m),
            step_angle_rad: step_angle_rad.unwrap_or(d.step_angle_rad),
            max_deviation_position_m: max_deviation_position_m
                .unwrap_or(d.max_deviation_position_m),
            max_deviation_rotation_rad: max_deviation_rotation_rad
                .unwrap_or(d.max_deviation_rotation_rad),
            max_joint_step_rad: max_joint_step_rad.unwrap_or(d.max_joint_step_rad),
            ..d
        },
        start_joints: start,
        allow_branch_change,
        // The Python API takes the path in the work-object frame (see above).
        path_frame: Some(robocal::PathFrame::Object),
        ..CalibrateOptions::default()
    };
    let (json, moved) = py
        .detach(
            || -> Result<(String, Vec<nalgebra::Matrix4<f64>>), String> {
                let cal = robocal::calibrate(&cell, &pairs, &path, &options)
                    .map_err(|e| e.to_string())?;
                let json =
                    serde_json::to_string(&cal.report).map_err(|e| format!("internal: {e}"))?;
                Ok((
                    json,
                    cal.base_path
                        .waypoints
                        .iter()
                        .map(|w| w.pose.to_homogeneous())
                        .collect(),
                ))
            },
        )
        .map_err(error)?;
    let report = py.import("json")?.call_method1("loads", (json,))?;
    let arr = Array3::from_shape_fn((moved.len(), 4, 4), |(i, r, c)| moved[i][(r, c)]);
    Ok((report, arr.into_pyarray(py)))
}
