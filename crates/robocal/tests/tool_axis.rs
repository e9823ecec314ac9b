//! The facade with a free tool axis: the cell file's `tool_axis_free` reaches `calibrate`,
//! and `check_path` (the orientation as programmed) is unchanged by it.
#![allow(clippy::unwrap_used)]

use robocal::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use robocal::prelude::*;
use robocal::{CalibrateOptions, Cell, ToolAxis, calibrate, check_path};

const Q_SINGULAR: [f64; 6] = [0.3, -0.2, -1.4, 0.4, 0.0, 0.2];

fn torch() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.0, 0.0, 0.1),
        UnitQuaternion::from_euler_angles(0.0, 30.0_f64.to_radians(), 0.0),
    )
}

/// 80 mm along base z through the wrist-singular pose, and start joints just off it.
fn line(robot: &Robot) -> (Path, Vec<f64>) {
    let p = robot.fk(&Q_SINGULAR).unwrap();
    let d = Vector3::new(0.0, 0.0, 0.04);
    let mut a = p;
    a.translation.vector -= d;
    let mut b = p;
    b.translation.vector += d;
    let mut q = Q_SINGULAR.to_vec();
    q[4] = 0.05;
    let back = Path::new(vec![Waypoint::linear(p), Waypoint::linear(a)]);
    let r = follow_path(robot, &back, &q, &Params::default()).unwrap();
    let start = r.sample_joints(r.samples.len() - 1).to_vec();
    (
        Path::new(vec![Waypoint::linear(a), Waypoint::linear(b)]),
        start,
    )
}

#[test]
fn the_cell_files_tool_axis_free_reaches_calibrate() {
    let spec = CellSpec::parse(
        "robot = \"indy7\"\ntool = [0, 0, 100, 0, 30, 0]\nbase_from_object = [0, 0, 0, 0, 0, 0]\ntool_axis_free = true\n",
        "cell.toml",
    )
    .unwrap();
    let mut cell = Cell::from_spec(&spec, builtin("indy7").unwrap(), "cell.toml").unwrap();
    assert!(cell.tool_axis_free);
    let (path, start) = line(&cell.robot);
    let mut pairs = PointPairs::default();
    for (i, p) in [
        [0.0, 0.0, 0.0],
        [0.1, 0.0, 0.0],
        [0.0, 0.1, 0.0],
        [0.0, 0.0, 0.1],
    ]
    .iter()
    .enumerate()
    {
        pairs.base.push(Point3::new(p[0], p[1], p[2]));
        pairs.object.push(Point3::new(p[0], p[1], p[2]));
        pairs.lines.push(i + 2);
    }
    let options = CalibrateOptions {
        start_joints: Some(start.clone()),
        ..CalibrateOptions::default()
    };
    let cal = calibrate(&cell, &pairs, &path, &options).unwrap();
    assert!(cal.tool_axis.rotated(), "{:?}", cal.tool_axis);
    assert!(cal.report.feasible);
    assert_eq!(cal.report.tool_axis, cal.tool_axis);
    // The option overrides the cell; without the free axis the path is as before.
    cell.tool_axis_free = false;
    let cal = calibrate(&cell, &pairs, &path, &options).unwrap();
    assert!(!cal.tool_axis.free && !cal.report.feasible);
    let forced = CalibrateOptions {
        tool_axis_free: Some(true),
        ..options.clone()
    };
    assert!(
        calibrate(&cell, &pairs, &path, &forced)
            .unwrap()
            .tool_axis
            .rotated()
    );
}

#[test]
fn check_path_is_the_not_free_check() {
    let robot = builtin("indy7").unwrap().with_tool(torch()).unwrap();
    let (path, start) = line(&robot);
    let params = Params::default();
    // Not free: the path followed as programmed from the start, as the follower does it.
    let plain = robocal::pathregen::follow_path(&robot, &path, &start, &params).unwrap();
    let not_free = check_path(
        &robot,
        &path,
        Some(&start),
        &params,
        false,
        &ToolAxis::default(),
        &robocal::progress::NoProgress,
    )
    .unwrap();
    assert_eq!(not_free.search.chosen.joints, plain.joints);
    assert!(!not_free.tool_axis.free && !not_free.tool_axis.searched);
    assert!(!plain.verdict().feasible);
}
