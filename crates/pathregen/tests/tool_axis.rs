//! The tool-axis-free regeneration, checked from the outside: forward kinematics of the
//! returned joints against the programmed path, the rate bound between samples, the
//! unchanged feasible path and the parameter errors.
#![allow(clippy::unwrap_used)]

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use robocal_kinematics::{Robot, builtin};
use robocal_pathregen::{
    Params, Path, PathError, ToolAxisOutcome, ToolAxisParams, Waypoint, follow_path,
    measure_tool_axis_free, regenerate_tool_axis_free,
};

/// The Indy 7 with a bent torch: 100 mm along the flange z, its axis tilted 30 deg about the
/// flange y axis (a tool whose z axis is the flange's would turn joint 6 only).
fn torch_robot() -> Robot {
    let tool = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, 0.1),
        UnitQuaternion::from_euler_angles(0.0, 30.0_f64.to_radians(), 0.0),
    );
    builtin("indy7").unwrap().with_tool(tool).unwrap()
}

/// The wrist-singular configuration (q5 = 0: joints 4 and 6 parallel).
const Q_SINGULAR: [f64; 6] = [0.3, -0.2, -1.4, 0.4, 0.0, 0.2];

/// A straight line at constant orientation through the TCP pose of the singular
/// configuration, `half` m either side along `dir`, and start joints on the singular
/// configuration's branch at its first waypoint.
fn singular_line(robot: &Robot, dir: Vector3<f64>, half: f64) -> (Path, Vec<f64>) {
    let p = robot.fk(&Q_SINGULAR).unwrap();
    let d = dir.normalize() * half;
    let mut a = p;
    a.translation.vector -= d;
    let mut b = p;
    b.translation.vector += d;
    let path = Path::new(vec![Waypoint::linear(a), Waypoint::linear(b)]);
    // Walk back from the singular configuration to the first waypoint along the line (the
    // branch of the singular configuration, approached from q5 > 0 or < 0 either way).
    let params = Params::default();
    let back = Path::new(vec![Waypoint::linear(p), Waypoint::linear(a)]);
    let mut q = Q_SINGULAR.to_vec();
    q[4] = 0.05;
    let regen = follow_path(robot, &back, &q, &params).unwrap();
    let last = regen.samples.len() - 1;
    (path, regen.sample_joints(last).to_vec())
}

/// The rotation about z taking `programmed` onto `achieved` (their z axes agree), rad.
fn turn_about_z(programmed: &UnitQuaternion<f64>, achieved: &UnitQuaternion<f64>) -> f64 {
    let m = (programmed.inverse() * achieved).to_rotation_matrix();
    m[(1, 0)].atan2(m[(0, 0)])
}

/// Checks every sample of `joints` (flat, 6 per sample) independently against a
/// constant-orientation line path: position on the line within the tolerance, tool z axis
/// as programmed, and the turn about it within the rate bound between consecutive samples
/// (each sample's orientation is only known to the IK's rotation tolerance, hence its
/// allowance, twice: one per sample of the pair).
fn check_against_line(
    robot: &Robot,
    path: &Path,
    joints: &[f64],
    params: &Params,
    axis: &ToolAxisParams,
) -> Vec<f64> {
    let a = path.waypoints[0].pose;
    let b = path.waypoints[1].pose;
    let (pa, pb) = (a.translation.vector, b.translation.vector);
    let dir = (pb - pa).normalize();
    let z = a.rotation * Vector3::z();
    let mut psi = Vec::new();
    let mut prev: Option<(f64, Vector3<f64>)> = None;
    for q in joints.chunks(6) {
        let fk = robot.fk(q).unwrap();
        let p = fk.translation.vector;
        let along = (p - pa).dot(&dir);
        let off_line = (p - pa - dir * along).norm();
        assert!(
            off_line <= params.position_tolerance_m,
            "{off_line} m off the line"
        );
        assert!(along >= -params.position_tolerance_m);
        assert!(along <= (pb - pa).norm() + params.position_tolerance_m);
        let z_err = (fk.rotation * Vector3::z()).angle(&z);
        assert!(
            z_err <= params.rotation_tolerance_rad,
            "tool axis {z_err} rad off"
        );
        let angle = turn_about_z(&a.rotation, &fk.rotation);
        assert!(angle.abs() <= axis.max_angle_rad + params.rotation_tolerance_rad);
        if let Some((prev_angle, prev_p)) = prev {
            let ds = (p - prev_p).norm();
            let allowed = axis.max_rate_rad_per_m * ds + 2.0 * params.rotation_tolerance_rad;
            assert!(
                (angle - prev_angle).abs() <= allowed,
                "turned {} rad over {ds} m",
                (angle - prev_angle).abs()
            );
        }
        prev = Some((angle, p));
        psi.push(angle);
    }
    psi
}

#[test]
fn a_wrist_singular_line_becomes_feasible_with_the_tool_axis_free() {
    let robot = torch_robot();
    let params = Params::default();
    let (path, start) = singular_line(&robot, Vector3::z(), 0.04);
    // As programmed: through the wrist singularity, beyond the allowed deviation.
    let programmed = follow_path(&robot, &path, &start, &params).unwrap();
    let pv = programmed.verdict();
    assert!(!pv.feasible && !pv.within_max_deviation, "{pv:?}");
    assert!(pv.min_manipulability < params.w0);

    let axis = ToolAxisParams::default();
    let out = regenerate_tool_axis_free(&robot, &path, &start, &params, &axis).unwrap();
    assert_eq!(out.rotation.outcome, ToolAxisOutcome::Rotated);
    assert!(out.rotation.searched && out.rotation.free);
    assert!(!out.rotation.programmed_feasible);
    let v = out.chosen.verdict();
    assert!(v.feasible && v.within_max_deviation, "{v:?}");
    // Same waypoints and segments as the programmed path.
    assert_eq!(v.segments.len(), 1);
    assert_eq!(out.chosen.waypoint_samples.len(), 2);
    assert_eq!(out.chosen.path, path);
    // Independently: FK of the returned joints.
    let psi = check_against_line(&robot, &path, &out.chosen.joints, &params, &axis);
    // The rotation is real (not zero) and the reported segment angles are those reached.
    let seg = &out.rotation.segments[0];
    assert!(seg.max_rad - seg.min_rad >= 0.0);
    assert!(seg.start_rad.abs().max(seg.end_rad.abs()) >= axis.grid_step_rad);
    let first = psi[out.chosen.waypoint_samples[0]];
    let last = psi[out.chosen.waypoint_samples[1]];
    assert!((first - seg.start_rad).abs() <= 2.0 * params.rotation_tolerance_rad);
    assert!((last - seg.end_rad).abs() <= 2.0 * params.rotation_tolerance_rad);
    assert!(seg.max_rate_rad_per_m <= axis.max_rate_rad_per_m * (1.0 + 1e-12));
    assert!(seg.max_rotation_from_plan_rad <= params.rotation_tolerance_rad);
    // Far from the singularity now.
    assert!(
        v.min_manipulability >= params.w0,
        "{}",
        v.min_manipulability
    );
}

#[test]
fn a_feasible_path_is_left_unchanged() {
    let robot = torch_robot();
    let params = Params::default();
    let q0 = [0.2, -0.4, -1.0, 0.3, -1.2, 0.1];
    let a = robot.fk(&q0).unwrap();
    let mut b = a;
    b.translation.vector.x += 0.05;
    let path = Path::new(vec![Waypoint::linear(a), Waypoint::linear(b)]);
    let plain = follow_path(&robot, &path, &q0, &params).unwrap();
    assert!(plain.verdict().feasible);
    let out =
        regenerate_tool_axis_free(&robot, &path, &q0, &params, &ToolAxisParams::default()).unwrap();
    assert_eq!(out.rotation.outcome, ToolAxisOutcome::FeasibleAsProgrammed);
    assert!(!out.rotation.searched);
    assert!(out.rotation.profile.is_empty());
    for s in &out.rotation.segments {
        assert_eq!(
            (s.start_rad, s.end_rad, s.min_rad, s.max_rad),
            (0.0, 0.0, 0.0, 0.0)
        );
    }
    // The same motion as without the free axis, joint for joint.
    assert_eq!(out.chosen.joints, plain.joints);
}

#[test]
fn bad_tool_axis_parameters_name_the_parameter() {
    let robot = torch_robot();
    let params = Params::default();
    let (path, start) = singular_line(&robot, Vector3::z(), 0.01);
    let cases: [(ToolAxisParams, &str); 5] = [
        (
            ToolAxisParams {
                max_rate_rad_per_m: -1.0,
                ..ToolAxisParams::default()
            },
            "max_rate_rad_per_m",
        ),
        (
            ToolAxisParams {
                max_angle_rad: 0.0,
                ..ToolAxisParams::default()
            },
            "max_angle_rad",
        ),
        (
            ToolAxisParams {
                grid_step_rad: f64::NAN,
                ..ToolAxisParams::default()
            },
            "grid_step_rad",
        ),
        (
            ToolAxisParams {
                grid_step_rad: 1e-4,
                ..ToolAxisParams::default()
            },
            "grid_step_rad",
        ),
        (
            ToolAxisParams {
                knot_spacing_m: -0.01,
                ..ToolAxisParams::default()
            },
            "knot_spacing_m",
        ),
    ];
    for (axis, name) in cases {
        let err = regenerate_tool_axis_free(&robot, &path, &start, &params, &axis).unwrap_err();
        assert!(
            matches!(err, PathError::InvalidParameter { name: n, .. } if n == name),
            "{err}"
        );
        assert!(err.to_string().contains(name), "{err}");
    }
}

#[test]
fn a_turn_about_the_tool_axis_is_not_a_deviation_but_a_tilt_is() {
    let robot = torch_robot();
    let params = Params::default();
    let q0 = [0.2, -0.4, -1.0, 0.3, -1.2, 0.1];
    let a = robot.fk(&q0).unwrap();
    let path = Path::new(vec![Waypoint::linear(a)]);
    let regen = follow_path(&robot, &path, &q0, &params).unwrap();
    let turn = |axis: Vector3<f64>| {
        let mut r = regen.clone();
        r.samples[0].desired.rotation *=
            UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), 0.3);
        r.samples[0].converged = false;
        r.samples[0].rotation_deviation_rad = 0.3;
        measure_tool_axis_free(&mut r);
        r
    };
    let about_z = turn(Vector3::z());
    assert!(about_z.samples[0].rotation_deviation_rad < 1e-9);
    assert!(about_z.verdict().feasible);
    let about_x = turn(Vector3::x());
    assert!((about_x.samples[0].rotation_deviation_rad - 0.3).abs() < 1e-6);
    assert!(!about_x.verdict().feasible);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    /// Whatever the bounds, a returned profile respects them: per knot, per segment, and
    /// between consecutive samples of the followed path.
    #[test]
    fn any_profile_respects_the_rate_bound(
        rate_deg_per_mm in 0.0f64..1.5,
        grid_deg in 2.0f64..15.0,
        max_deg in 20.0f64..180.0,
        knot_mm in 2.0f64..25.0,
        dir in prop::array::uniform3(-1.0f64..1.0),
    ) {
        let dir = Vector3::from(dir);
        prop_assume!(dir.norm() > 0.2);
        let robot = torch_robot();
        let params = Params::default();
        let (path, start) = singular_line(&robot, dir, 0.03);
        let axis = ToolAxisParams {
            max_rate_rad_per_m: rate_deg_per_mm.to_radians() * 1e3,
            max_angle_rad: max_deg.to_radians(),
            grid_step_rad: grid_deg.to_radians(),
            knot_spacing_m: knot_mm * 1e-3,
        };
        let out = regenerate_tool_axis_free(&robot, &path, &start, &params, &axis).unwrap();
        let r = &out.rotation;
        for w in r.profile.windows(2) {
            let ds = w[1].path_length_m - w[0].path_length_m;
            prop_assert!((w[1].angle_rad - w[0].angle_rad).abs()
                <= axis.max_rate_rad_per_m * ds * (1.0 + 1e-9) + 1e-12);
        }
        for k in &r.profile {
            prop_assert!(k.angle_rad.abs() <= axis.max_angle_rad + 1e-12);
        }
        for s in &r.segments {
            prop_assert!(s.max_rate_rad_per_m <= axis.max_rate_rad_per_m * (1.0 + 1e-9) + 1e-12);
        }
        if r.rotated() {
            let v = out.chosen.verdict();
            // Only samples that reached their pose are on the path; check those.
            if v.feasible {
                check_against_line(&robot, &path, &out.chosen.joints, &params, &axis);
            }
        }
    }
}

/// A straight tool on the flange axis: the turn about the tool axis is joint 6 alone, which is
/// what keeps joint 6 off its limit when the programmed orientation turns it there.
#[test]
fn a_free_axis_keeps_joint_6_off_its_limit() {
    let robot = builtin("indy7")
        .unwrap()
        .with_tool(Isometry3::translation(0.0, 0.0, 0.1))
        .unwrap();
    let upper6 = robot.joints()[5].limits.upper;
    let q0 = [0.2, -0.4, -1.0, 0.3, -1.2, upper6 - 5.0_f64.to_radians()];
    let a = robot.fk(&q0).unwrap();
    // 40 mm along x while the programmed orientation turns 30 deg about the tool axis: joint 6
    // would have to go 25 deg past its limit.
    let turn = 30.0_f64.to_radians();
    let mut b = a;
    b.translation.vector.x += 0.04;
    b.rotation = a.rotation * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn);
    let path = Path::new(vec![Waypoint::linear(a), Waypoint::linear(b)]);
    let params = Params::default();
    let programmed = follow_path(&robot, &path, &q0, &params).unwrap();
    let pv = programmed.verdict();
    assert!(!pv.feasible, "{pv:?}");
    assert!(
        pv.segments[0]
            .reasons
            .contains(&robocal_pathregen::Reason::JointLimit),
        "{pv:?}"
    );
    let axis = ToolAxisParams::default();
    let out = regenerate_tool_axis_free(&robot, &path, &q0, &params, &axis).unwrap();
    assert_eq!(out.rotation.outcome, ToolAxisOutcome::Rotated);
    let v = out.chosen.verdict();
    assert!(v.feasible && v.within_max_deviation, "{v:?}");
    // The plan was followed exactly (the programmed path passes the free-axis measure too,
    // but only because joint 6 was clamped: a turn nobody planned).
    assert!(out.rotation.segments[0].max_rotation_from_plan_rad <= params.rotation_tolerance_rad);
    assert!(out.rotation.segments[0].max_rad < 0.0);
    // Independently: on the line, the tool axis as programmed, joint 6 inside its limit, and
    // the free turn (relative to the programmed slerp) within the rate bound.
    let (pa, pb) = (a.translation.vector, b.translation.vector);
    let len = (pb - pa).norm();
    let mut prev: Option<(f64, Vector3<f64>)> = None;
    for q in out.chosen.joints.chunks(6) {
        assert!(q[5] <= upper6);
        let fk = robot.fk(q).unwrap();
        let p = fk.translation.vector;
        let t = (p - pa).dot(&(pb - pa)) / (len * len);
        assert!((p - (pa + (pb - pa) * t)).norm() <= params.position_tolerance_m);
        let programmed_rot =
            a.rotation * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn * t);
        let z_err = (fk.rotation * Vector3::z()).angle(&(programmed_rot * Vector3::z()));
        assert!(z_err <= params.rotation_tolerance_rad);
        let psi = turn_about_z(&programmed_rot, &fk.rotation);
        if let Some((prev_psi, prev_p)) = prev {
            let ds = (p - prev_p).norm();
            assert!(
                (psi - prev_psi).abs()
                    <= axis.max_rate_rad_per_m * ds + 2.0 * params.rotation_tolerance_rad
            );
        }
        prev = Some((psi, p));
    }
}

/// A joint move before the singular line: the profile spans both segments, the rate bound
/// holds across the joint move (over the straight line between its ends), and the
/// regeneration keeps the original waypoints and segments.
#[test]
fn a_joint_move_then_the_singular_line() {
    let robot = torch_robot();
    let params = Params::default();
    let (line, _) = singular_line(&robot, Vector3::z(), 0.04);
    let q_far = [0.1, -0.3, -1.2, 0.2, -1.1, 0.3];
    let mut waypoints = vec![Waypoint::linear(robot.fk(&q_far).unwrap())];
    waypoints.push(Waypoint::joint(line.waypoints[0].pose));
    waypoints.push(line.waypoints[1].clone());
    let path = Path::new(waypoints);
    let axis = ToolAxisParams::default();
    let out = regenerate_tool_axis_free(&robot, &path, &q_far, &params, &axis).unwrap();
    assert_eq!(out.rotation.outcome, ToolAxisOutcome::Rotated);
    assert_eq!(out.rotation.segments.len(), 2);
    assert_eq!(out.chosen.waypoint_samples.len(), 3);
    assert_eq!(out.chosen.verdict().segments.len(), 2);
    for w in out.rotation.profile.windows(2) {
        let ds = w[1].path_length_m - w[0].path_length_m;
        assert!((w[1].angle_rad - w[0].angle_rad).abs() <= axis.max_rate_rad_per_m * ds + 1e-12);
    }
    let v = out.chosen.verdict();
    assert!(v.feasible, "{v:?}");
    // The line's samples (segment 2) are on the line with the tool axis as programmed.
    let first = out.chosen.waypoint_samples[1];
    check_against_line(
        &robot,
        &line,
        &out.chosen.joints[first * 6..],
        &params,
        &axis,
    );
}
