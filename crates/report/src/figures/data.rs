//! [`FigureData`] from a path regeneration: the series in display units (mm, deg), the
//! waypoints along the path, the infeasible stretches and the joints.

use robocal_kinematics::{JointKind, Robot};
use robocal_pathregen::{Path, Regeneration, Verdict, sample_reasons};

use super::{FigureData, JointTrace, JointUnit, WaypointMark};

impl FigureData {
    /// The figure data of a regeneration: `robot` gives the joint names, kinds and limits,
    /// `cad` the uncorrected path (if any), `waypoint_labels` the label of each waypoint
    /// (`P1`, `P2`, ... when `None`).
    pub fn from_regeneration(
        title: &str,
        regen: &Regeneration,
        verdict: &Verdict,
        robot: &Robot,
        cad: Option<&Path>,
        waypoint_labels: Option<&[String]>,
    ) -> FigureData {
        let samples = &regen.samples;
        let path_length_mm: Vec<f64> = samples.iter().map(|s| s.path_length_m * 1e3).collect();
        let waypoints = waypoint_marks_of(regen, waypoint_labels);
        let infeasible_mm = infeasible_intervals(regen);
        let joints = joint_traces(regen, robot);
        FigureData {
            title: title.to_string(),
            path_length_mm,
            cad_mm: cad
                .map(|p| {
                    p.waypoints
                        .iter()
                        .map(|w| mm(&w.pose.translation.vector))
                        .collect()
                })
                .unwrap_or_default(),
            corrected_mm: samples
                .iter()
                .map(|s| mm(&s.desired.translation.vector))
                .collect(),
            regenerated_mm: samples
                .iter()
                .map(|s| mm(&s.achieved.translation.vector))
                .collect(),
            waypoints,
            position_deviation_mm: samples
                .iter()
                .map(|s| s.position_deviation_m * 1e3)
                .collect(),
            rotation_deviation_deg: samples
                .iter()
                .map(|s| s.rotation_deviation_rad.to_degrees())
                .collect(),
            allowed_position_mm: regen.params.max_deviation_position_m * 1e3,
            allowed_rotation_deg: regen.params.max_deviation_rotation_rad.to_degrees(),
            singular_mm: verdict
                .singular_regions
                .iter()
                .map(|r| (r.start_m * 1e3, r.end_m * 1e3))
                .collect(),
            infeasible_mm,
            joints,
            manipulability: samples.iter().map(|s| s.manipulability).collect(),
            w0: regen.params.w0,
            bounds: Vec::new(),
        }
    }
}

/// A position in metres as `[x, y, z]` in millimetres.
fn mm(v: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [v.x * 1e3, v.y * 1e3, v.z * 1e3]
}

/// Every waypoint that has a sample, at its distance along the path (mm), labelled from
/// `labels` or `P1`, `P2`, ...
fn waypoint_marks_of(regen: &Regeneration, labels: Option<&[String]>) -> Vec<WaypointMark> {
    regen
        .waypoint_samples
        .iter()
        .enumerate()
        .filter_map(|(i, &k)| {
            let s = regen.samples.get(k)?;
            let label = labels
                .and_then(|l| l.get(i).cloned())
                .unwrap_or_else(|| format!("P{}", i + 1));
            Some(WaypointMark {
                label,
                at_mm: s.path_length_m * 1e3,
            })
        })
        .collect()
}

/// The runs of consecutive infeasible samples as `[start, end]` along the path, mm.
fn infeasible_intervals(regen: &Regeneration) -> Vec<(f64, f64)> {
    let mut infeasible_mm: Vec<(f64, f64)> = Vec::new();
    let mut open: Option<(f64, f64)> = None;
    for (k, s) in regen.samples.iter().enumerate() {
        let bad = !sample_reasons(s, &regen.params, k == 0).is_empty();
        let x = s.path_length_m * 1e3;
        match (&mut open, bad) {
            (Some(run), true) => run.1 = x,
            (None, true) => open = Some((x, x)),
            (Some(run), false) => {
                infeasible_mm.push(*run);
                open = None;
            }
            (None, false) => {}
        }
    }
    infeasible_mm.extend(open);
    infeasible_mm
}

/// Every joint of `robot` along the regenerated path, in deg (revolute) or mm (prismatic),
/// with its limits in the same unit; a sample without joint values is NaN.
fn joint_traces(regen: &Regeneration, robot: &Robot) -> Vec<JointTrace> {
    let n_samples = regen.samples.len();
    robot
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let (unit, f) = match j.kind {
                JointKind::Revolute => (JointUnit::Deg, 180.0 / std::f64::consts::PI),
                JointKind::Prismatic => (JointUnit::Mm, 1e3),
            };
            JointTrace {
                name: j.name.clone(),
                unit,
                values: (0..n_samples)
                    .map(|k| {
                        regen
                            .joints
                            .get(k * regen.n_joints + i)
                            .map_or(f64::NAN, |v| v * f)
                    })
                    .collect(),
                lower: j.limits.lower * f,
                upper: j.limits.upper * f,
            }
        })
        .collect()
}
