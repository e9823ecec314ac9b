//! `robocal.check`: follow a path with closed-loop IK and return the feasibility report.

use numpy::IntoPyArray;
use numpy::ndarray::Array2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use robocal_pathregen::{Params, Path, Waypoint};

use crate::convert::{self, ArrayIn};
use crate::error;
use crate::robot::{Robot, single_joints};

/// The regenerated joints (flat), the sample count and the waypoints' sample indices.
type Joints = (Vec<f64>, usize, Vec<usize>);

/// The path of `path_poses` ((n, 4, 4) or (n, 6), metres) with the moves of `moves` (one `L`
/// or `J` per waypoint; all linear when `None`).
pub(crate) fn path_from_poses(path_poses: &ArrayIn<'_>, moves: Option<&str>) -> PyResult<Path> {
    let view = path_poses.as_array();
    let poses = convert::poses(&view, "path_poses")?;
    if poses.single {
        return Err(error(
            "path_poses: expected (n, 4, 4) or (n, 6) (a path of n waypoints), got one pose",
        ));
    }
    let linear = move_types(moves, poses.poses.len())?;
    Ok(Path::new(
        poses
            .poses
            .iter()
            .zip(&linear)
            .map(|(p, &l)| {
                if l {
                    Waypoint::linear(*p)
                } else {
                    Waypoint::joint(*p)
                }
            })
            .collect(),
    ))
}

/// Move types from a string of `L` (linear) / `J` (joint) letters, one per waypoint.
pub(crate) fn move_types(moves: Option<&str>, n: usize) -> PyResult<Vec<bool>> {
    let Some(m) = moves else {
        return Ok(vec![true; n]);
    };
    let letters: Vec<char> = m
        .chars()
        .filter(|c| !c.is_whitespace() && *c != ',')
        .collect();
    if letters.len() != n {
        return Err(error(format!(
            "moves: expected {n} letters (one L or J per waypoint), got {}",
            letters.len()
        )));
    }
    letters
        .iter()
        .enumerate()
        .map(|(i, c)| match c {
            'L' | 'l' => Ok(true),
            'J' | 'j' => Ok(false),
            other => Err(error(format!(
                "moves[{i}]: '{other}' is neither L (linear) nor J (joint)"
            ))),
        })
        .collect()
}

/// Checks whether `robot` can follow the path `path_poses` ((n, 4, 4) or (n, 6) x,y,z,
/// roll,pitch,yaw; TCP in the world frame, metres, radians) starting from the joints
/// `start_q` (dof,), which choose the IK branch. Linear moves are sampled (1 mm / 0.5 deg by
/// default) and every sample is solved warm-started from the previous one with the step
/// rule `rule` (a `robocal ik --rule` name; default `wdls`, weighted DLS with
/// manipulability-adapted damping from `w0` and `mu0`). Returns the report as a dict (the document `robocal
/// check` writes as report.json: `feasible`, `max_position_deviation_m`, per-segment and
/// per-waypoint verdicts, singular regions, ...). With `include_joints=True` it also holds
/// `joints` (samples, dof) and `waypoint_samples`. Parameters left as None keep the
/// library's defaults.
#[pyfunction]
#[pyo3(signature = (robot, path_poses, start_q, *, moves=None, rule=None, w0=None, mu0=None, gain=None, epsilon_position_m=None, epsilon_rotation_rad=None, max_iterations=None, step_length_m=None, step_angle_rad=None, max_deviation_position_m=None, max_deviation_rotation_rad=None, max_joint_step_rad=None, include_joints=false))]
#[allow(clippy::too_many_arguments)]
pub fn check<'py>(
    py: Python<'py>,
    robot: &Robot,
    path_poses: ArrayIn<'py>,
    start_q: ArrayIn<'py>,
    moves: Option<&str>,
    rule: Option<&str>,
    w0: Option<f64>,
    mu0: Option<f64>,
    gain: Option<f64>,
    epsilon_position_m: Option<f64>,
    epsilon_rotation_rad: Option<f64>,
    max_iterations: Option<usize>,
    step_length_m: Option<f64>,
    step_angle_rad: Option<f64>,
    max_deviation_position_m: Option<f64>,
    max_deviation_rotation_rad: Option<f64>,
    max_joint_step_rad: Option<f64>,
    include_joints: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let rs = robot.inner();
    let path = path_from_poses(&path_poses, moves)?;
    let start = single_joints(&start_q, rs.n_joints(), "start_q")?;
    let d = Params::default();
    let rule = match rule {
        Some(name) => name.parse().map_err(error)?,
        None => d.rule,
    };
    let params = Params {
        rule,
        w0: w0.unwrap_or(d.w0),
        mu0: mu0.unwrap_or(d.mu0),
        gain: gain.unwrap_or(d.gain),
        position_tolerance_m: epsilon_position_m.unwrap_or(d.position_tolerance_m),
        rotation_tolerance_rad: epsilon_rotation_rad.unwrap_or(d.rotation_tolerance_rad),
        max_iterations: max_iterations.unwrap_or(d.max_iterations),
        step_length_m: step_length_m.unwrap_or(d.step_length_m),
        step_angle_rad: step_angle_rad.unwrap_or(d.step_angle_rad),
        max_deviation_position_m: max_deviation_position_m.unwrap_or(d.max_deviation_position_m),
        max_deviation_rotation_rad: max_deviation_rotation_rad
            .unwrap_or(d.max_deviation_rotation_rad),
        max_joint_step_rad: max_joint_step_rad.unwrap_or(d.max_joint_step_rad),
        ..d
    };
    let (json, joints) = py
        .detach(|| -> Result<(String, Option<Joints>), String> {
            // The facade's check, as `robocal check --start-joints` runs it: from the given
            // joints, on their branch (no search of other branches).
            let search = robocal::check_path(
                rs,
                &path,
                Some(&start),
                &params,
                false,
                &robocal::ToolAxis::default(),
                &robocal::progress::NoProgress,
            )
            .map_err(|e| e.to_string())?
            .search;
            let report = robocal::report_of(&search, rs, Some(&start));
            let regen = &search.chosen;
            let json = serde_json::to_string(&report).map_err(|e| format!("internal: {e}"))?;
            let joints = include_joints.then(|| {
                (
                    regen.joints.clone(),
                    regen.samples.len(),
                    regen.waypoint_samples.clone(),
                )
            });
            Ok((json, joints))
        })
        .map_err(error)?;
    let dict = py.import("json")?.call_method1("loads", (json,))?;
    if let Some((flat, n, wp)) = joints {
        let dof = rs.n_joints();
        let arr =
            Array2::from_shape_vec((n, dof), flat).map_err(|e| error(format!("internal: {e}")))?;
        let d = dict.cast::<PyDict>()?;
        d.set_item("joints", arr.into_pyarray(py))?;
        d.set_item("waypoint_samples", wp)?;
    }
    Ok(dict)
}
