//! The program use cases of the facade: a program's path built from its motions with each
//! waypoint's provenance, and a calibration whose written program is read back and checked.
#![allow(clippy::unwrap_used)]

use std::collections::HashMap;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use robocal::programs::{Mode, MoveKind, SourceFile, Target, base_path, parse_program};
use robocal::{CalibrateOptions, Cell, ProgramInput, ProgramPath, VerdictClass, calibrate_program};
use robocal_io::PointPairs;
use robocal_kinematics::builtin;
use robocal_pathregen::{MoveType, Tag};

/// A URScript program: a joint home, a joint move to a pose, a line and an arc.
fn program_text(poses: &[Isometry3<f64>; 4], home: &[f64]) -> String {
    let p = |pose: &Isometry3<f64>| {
        let r = pose.rotation.scaled_axis();
        let t = pose.translation.vector;
        format!(
            "p[{:.6}, {:.6}, {:.6}, {:.6}, {:.6}, {:.6}]",
            t.x, t.y, t.z, r.x, r.y, r.z
        )
    };
    let q: Vec<String> = home.iter().map(|v| format!("{v:.5}")).collect();
    format!(
        "def job():\n  movej([{}], a=1.4, v=1.05)\n  movej({}, a=1.2, v=1.05)\n  movel({}, a=0.5, v=0.05)\n  movec({}, {}, a=0.5, v=0.05)\nend\n",
        q.join(", "),
        p(&poses[0]),
        p(&poses[1]),
        p(&poses[2]),
        p(&poses[3])
    )
}

fn setup() -> (robocal_kinematics::Robot, Vec<f64>, [Isometry3<f64>; 4]) {
    let robot = builtin("ur5e").unwrap();
    let home = vec![
        0.0,
        -1.22173,
        1.74533,
        -2.0944,
        -std::f64::consts::FRAC_PI_2,
        1.3439,
    ];
    let start = robot.fk(&home).unwrap();
    let at = |dx: f64, dy: f64, dz: f64| Isometry3::translation(dx, dy, dz) * start;
    (
        robot,
        home,
        [
            at(0.0, 0.0, -0.05),
            at(0.05, 0.0, -0.05),
            at(0.075, 0.025, -0.05),
            at(0.1, 0.0, -0.05),
        ],
    )
}

fn parse(text: &str) -> robocal::programs::Program {
    parse_program(
        "urscript",
        vec![SourceFile::new("job.script", text.as_bytes().to_vec())],
    )
    .unwrap()
}

#[test]
fn a_programs_path_is_built_from_its_motions_with_their_lines() {
    let (robot, home, poses) = setup();
    let program = parse(&program_text(&poses, &home));
    let path = ProgramPath::new(&program, &HashMap::new(), Some(&robot)).unwrap();
    // Home, the joint move, the line, then the arc cut into 1 mm pieces.
    assert_eq!(path.motions.len(), 4);
    assert!(path.path.len() > 4 + 50, "{}", path.path.len());
    assert_eq!(path.path.len(), path.waypoint_motion.len());
    let lines: Vec<usize> = path.motions.iter().map(|m| m.line).collect();
    assert_eq!(lines, [2, 3, 4, 5]);
    assert!(path.motions[0].joint_target && !path.motions[1].joint_target);
    let ends = path.end_waypoints();
    assert_eq!(ends[..3], [0, 1, 2]);
    assert_eq!(ends[3], path.path.len() - 1);
    assert_eq!(path.path.waypoints[1].move_type, MoveType::Joint);
    assert_eq!(path.path.waypoints[2].move_type, MoveType::Linear);
    // The arc's inner samples are via points of motion 4; its end point is the target, exact
    // (no text in between).
    for w in &path.path.waypoints[3..path.path.len() - 1] {
        assert!(w.has_tag(Tag::Via));
    }
    let (motions, _) = base_path(&program, &HashMap::new(), Some(&robot)).unwrap();
    for (m, &w) in motions.iter().zip(&ends) {
        assert_eq!(path.path.waypoints[w].pose, m.pose.unwrap());
    }
    assert_eq!(motions[3].kind, MoveKind::Circular);
    let labels = path.waypoint_labels();
    assert_eq!(labels[0], "job.script:2");
    assert_eq!(labels[path.path.len() - 2], "job.script:5");
}

/// The FANUC LR Mate 200iD as its ROS-Industrial-style description gives it (mounting face at
/// `base_link`, the controller's world frame at the link `base`, joint_3 = J3 + J2), made the
/// controller's robot by the cell file alone.
const FANUC_URDF: &str = include_str!("../../../fixtures/robots/lrmate200id_rosi.urdf");

#[test]
fn a_fanuc_home_lands_where_the_controller_puts_it_through_the_cells_convention() {
    let cell_text = "robot = \"lrmate200id_rosi.urdf\"\nbase_link = \"base\"\n\
        base_from_object = [500, 0, 0, 0, 0, 0]\n\
        [[controller_joints]]\n[[controller_joints]]\n\
        [[controller_joints]]\ncoupling = { joint = \"joint_2\", factor = 1 }\n\
        [[controller_joints]]\n[[controller_joints]]\n[[controller_joints]]\n";
    let spec = robocal_io::CellSpec::parse(cell_text, "cell.toml").unwrap();
    let urdf = robocal_kinematics::robot_from_urdf_str_with(
        FANUC_URDF,
        &robocal_kinematics::ChainSelection::new(spec.base_link.as_deref(), None),
    )
    .unwrap();
    let cell = Cell::from_spec(&spec, urdf, "cell.toml").unwrap();
    let program = "/PROG  HOMING\n/ATTR\n/MN\n   1:J P[1:HOME] 100% FINE    ;\n/POS\nP[1:\"HOME\"]{\n   GP1:\n\tUF : 0, UT : 1,\t\n\tJ1=     0.000 deg,\tJ2=    15.000 deg,\tJ3=   -20.000 deg,\n\tJ4=     0.000 deg,\tJ5=     0.000 deg,\tJ6=     0.000 deg\n};\n/END\n";
    let program = parse_program(
        "fanuc",
        vec![SourceFile::new("homing.ls", program.as_bytes().to_vec())],
    )
    .unwrap();
    let frames: HashMap<String, Isometry3<f64>> =
        [("UF0".to_string(), Isometry3::identity())].into();
    let path = ProgramPath::new(&program, &frames, Some(&cell.robot)).unwrap();
    // By hand: the upper arm (330 mm from the J2 axis, 50 mm in front of J1, at the world
    // frame's height) leans forward by J2, the forearm points J3 above the horizon with the
    // J4 axis 35 mm above it, 335 + 80 mm to the faceplate.
    let (j2, j3) = (15f64.to_radians(), (-20f64).to_radians());
    let want = nalgebra::Vector3::new(
        0.050 + 0.330 * j2.sin() + 0.415 * j3.cos() - 0.035 * j3.sin(),
        0.0,
        0.330 * j2.cos() + 0.415 * j3.sin() + 0.035 * j3.cos(),
    );
    let got = path.path.waypoints[0].pose.translation.vector;
    assert!((got - want).norm() < 1e-9, "{got:?} vs {want:?}");
    // A base offset in the cell moves the model's base: here the mounting face as the base.
    let shifted = robocal_io::CellSpec::parse(
        &cell_text.replace(
            "base_link = \"base\"\n",
            "base_from_model = [0, 0, -330, 0, 0, 0]\n",
        ),
        "cell.toml",
    )
    .unwrap();
    let from_mount =
        robocal_kinematics::robot_from_urdf_str(FANUC_URDF, Some("base"), None).unwrap();
    let shifted = Cell::from_spec(&shifted, from_mount, "cell.toml").unwrap();
    let q = shifted
        .robot
        .model_from_controller(&[0.0, j2, j3, 0.0, 0.0, 0.0])
        .unwrap();
    let got = shifted.robot.fk(&q).unwrap().translation.vector;
    assert!((got - (want - nalgebra::Vector3::new(0.0, 0.0, 0.330))).norm() < 1e-9);
    // A convention that does not fit the robot is refused with the field named.
    let short = robocal_io::CellSpec::parse(
        "robot = \"x.urdf\"\nbase_from_object = [0, 0, 0, 0, 0, 0]\n[[controller_joints]]\n",
        "cell.toml",
    )
    .unwrap();
    let err = Cell::from_spec(&short, cell.robot.clone(), "cell.toml").unwrap_err();
    assert!(err.to_string().contains("controller_joints"), "{err}");
    let unknown =
        robocal_io::CellSpec::parse(&cell_text.replace("joint_2", "J2"), "cell.toml").unwrap();
    let err = Cell::from_spec(&unknown, cell.robot.clone(), "cell.toml").unwrap_err();
    assert!(err.to_string().contains("no joint named 'J2'"), "{err}");
}

#[test]
fn a_fanuc_motion_is_named_by_its_pendant_line_and_target() {
    let file = format!(
        "{}/../../fixtures/programs/pick_taught.ls",
        env!("CARGO_MANIFEST_DIR")
    );
    let program = robocal::programs::load_program(std::path::Path::new(&file), None).unwrap();
    let robot = builtin("lrmate200id").unwrap();
    // The program's user frames are set on the controller: give them (here at the base).
    let frames: HashMap<String, Isometry3<f64>> = (0..10)
        .map(|n| (format!("UF{n}"), Isometry3::identity()))
        .collect();
    let path = ProgramPath::new(&program, &frames, Some(&robot)).unwrap();
    assert!(!path.motions.is_empty());
    for m in &path.motions {
        let motion = &program.motions[m.motion];
        let text = String::from_utf8_lossy(program.files[0].line_bytes(motion.line)).into_owned();
        let pendant: usize = text
            .trim_start()
            .split(':')
            .next()
            .unwrap()
            .trim()
            .parse()
            .unwrap();
        assert_eq!(m.pendant_line, Some(pendant), "{text}");
        if let Target::Cartesian(c) = &motion.target {
            let name = c.name.clone().unwrap();
            assert!(name.starts_with("P["), "{name}");
            assert!(
                m.label().ends_with(&format!("(line {pendant}: {name})")),
                "{}",
                m.label()
            );
        }
    }
}

#[test]
fn calibrating_a_program_writes_the_program_it_checked_and_checks_it_again() {
    let (robot, home, poses) = setup();
    let program = parse(&program_text(&poses, &home));
    // The CAD work object at the first pose; the real one 2 mm further along x.
    let base_from_virtual = poses[0];
    let shift = Isometry3::from_parts(
        Translation3::new(0.002, 0.0, 0.0),
        UnitQuaternion::identity(),
    );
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
        let o = Point3::new(p[0], p[1], p[2]);
        pairs.base.push(shift * base_from_virtual * o);
        pairs.object.push(o);
        pairs.lines.push(i + 2);
    }
    let mut cell = Cell::new(robot, base_from_virtual);
    cell.start_joints = Some(home.clone());
    let options = CalibrateOptions::default();
    let frames = HashMap::new();
    let correction = robocal::programs::CorrectionOptions::default();
    let input = ProgramInput {
        program: &program,
        frames: &frames,
        mode: Mode::Targets,
        correction: &correction,
        tool_from: None,
    };
    let result = calibrate_program(
        &cell,
        &pairs,
        input,
        &options,
        &robocal_progress::NoProgress,
    )
    .unwrap();
    assert_eq!(
        result.written.expected,
        VerdictClass::of(&result.calibration.report)
    );
    assert!(result.written.agrees);
    assert_eq!(result.written.verdict, VerdictClass::Feasible);
    // The written program, read back: every Cartesian target 2 mm further along x.
    let written = parse(std::str::from_utf8(&result.corrected.files[0].bytes).unwrap());
    let (before, _) = base_path(&program, &frames, Some(&cell.robot)).unwrap();
    let (after, _) = base_path(&written, &frames, Some(&cell.robot)).unwrap();
    for (b, a) in before
        .iter()
        .zip(&after)
        .filter(|(b, _)| b.joints.is_none())
    {
        let d = a.pose.unwrap().translation.vector - b.pose.unwrap().translation.vector;
        assert!(
            (d.x - 0.002).abs() < 2e-6 && d.y.abs() < 2e-6 && d.z.abs() < 2e-6,
            "{d}"
        );
    }
    assert_eq!(result.moved.cartesian_count, 3);
    assert_eq!(result.moved.joint_count, 1);
    // The joint home before the work object's motions is out of scope: left as is, byte for
    // byte, and checked where the program has it (not moved by the correction).
    let home_verdict = &result.corrected.motions[0];
    assert_eq!(home_verdict.verdict, robocal::programs::Verdict::LeftAsIs);
    assert_eq!(result.calibration.waypoint_correction_m[0], 0.0);
    // An unmoved home has no error bar, and is neither the worst target nor the next point.
    let report = &result.calibration.report;
    assert!(report.waypoints[0].uncertainty_95_m.is_none());
    assert!(report.waypoints[1].uncertainty_95_m.is_some());
    let u = result.calibration.assessment.uncertainty.as_ref().unwrap();
    assert!(!u.moved[0] && u.moved[1]);
    assert_ne!(u.worst_waypoint, Some(0));
    assert_ne!(u.next_point.map(|n| n.index), Some(0));
    assert_eq!(result.moved.joint_max_m, 0.0);
    let text = std::str::from_utf8(&result.corrected.files[0].bytes).unwrap();
    let original = program_text(&poses, &home);
    assert_eq!(text.lines().nth(1), original.lines().nth(1));
    assert!((result.moved.cartesian_max_m - 0.002).abs() < 1e-9);
    let doc = &result.calibration.report.extra["written_program"];
    assert_eq!(doc["verdict"], "feasible");
    assert_eq!(doc["files"][0], "job.script");
    // Frame mode has no frame to change here (URScript targets in the base frame): refused.
    let input = ProgramInput {
        mode: Mode::Frame,
        ..input
    };
    let err = calibrate_program(
        &cell,
        &pairs,
        input,
        &options,
        &robocal_progress::NoProgress,
    )
    .unwrap_err();
    assert!(err.to_string().contains("frame"), "{err}");
}

#[test]
fn a_regenerated_calibration_writes_the_poses_it_reached_and_the_written_program_agrees() {
    let (robot, home, _) = setup();
    // A line 100 mm along x and back: the line's end (line 4) is the farthest the path goes.
    let start = robot.fk(&home).unwrap();
    let at = |dx: f64| Isometry3::translation(dx, 0.0, -0.05) * start;
    let p = |pose: &Isometry3<f64>| {
        let r = pose.rotation.scaled_axis();
        let t = pose.translation.vector;
        format!(
            "p[{:.6}, {:.6}, {:.6}, {:.6}, {:.6}, {:.6}]",
            t.x, t.y, t.z, r.x, r.y, r.z
        )
    };
    let q: Vec<String> = home.iter().map(|v| format!("{v:.5}")).collect();
    let text = format!(
        "def job():\n  movej([{}], a=1.4, v=1.05)\n  movej({}, a=1.2, v=1.05)\n  movel({}, a=0.5, v=0.05)\n  movel({}, a=0.5, v=0.05)\nend\n",
        q.join(", "),
        p(&at(0.0)),
        p(&at(0.1)),
        p(&at(0.0)),
    );
    let program = parse(&text);
    let base_from_virtual = at(0.0);
    let shift = Isometry3::from_parts(
        Translation3::new(0.002, 0.0, 0.0),
        UnitQuaternion::identity(),
    );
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
        let o = Point3::new(p[0], p[1], p[2]);
        pairs.base.push(shift * base_from_virtual * o);
        pairs.object.push(o);
        pairs.lines.push(i + 2);
    }
    let options = CalibrateOptions::default();
    let frames = HashMap::new();
    let correction = robocal::programs::CorrectionOptions::default();
    let input = ProgramInput {
        program: &program,
        frames: &frames,
        mode: Mode::Targets,
        correction: &correction,
        tool_from: None,
    };
    let run = |robot: robocal_kinematics::Robot, input: ProgramInput<'_>| {
        let mut cell = Cell::new(robot, base_from_virtual);
        cell.start_joints = Some(home.clone());
        calibrate_program(
            &cell,
            &pairs,
            input,
            &options,
            &robocal_progress::NoProgress,
        )
    };
    // First as the robot is: feasible. Then with a joint stopped 0.03 deg short of where the
    // corrected line's end (the farthest reach of the path) needs it: the check holds the
    // joint at its limit there and regenerates the end within the allowed deviation.
    let free = run(robot.clone(), input).unwrap();
    assert_eq!(free.written.verdict, VerdictClass::Feasible);
    let chosen = &free.calibration.search.chosen;
    let line_end = free.cad_path.end_waypoints()[2];
    let at_end = chosen
        .sample_joints(chosen.waypoint_samples[line_end])
        .to_vec();
    // A joint (and a direction) in which the line's end is the extreme of the whole path,
    // well beyond the home the program starts at.
    let delta = 0.03f64.to_radians();
    let (joint, sign) = (0..6)
        .flat_map(|i| [(i, 1.0), (i, -1.0)])
        .find(|&(i, s)| {
            let values: Vec<f64> = (0..chosen.samples.len())
                .map(|k| s * chosen.sample_joints(k)[i])
                .collect();
            let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let min = values.iter().copied().fold(f64::INFINITY, f64::min);
            max - s * at_end[i] < 1e-4 && max - min > 0.02 && s * home[i] < max - 2.0 * delta
        })
        .expect("some joint is at its extreme at the line's end");
    let mut limits: Vec<_> = robot.limits().copied().collect();
    if sign > 0.0 {
        limits[joint].upper = at_end[joint] - delta;
    } else {
        limits[joint].lower = at_end[joint] + delta;
    }
    let limited = robot.clone().with_limits(&limits).unwrap();
    let result = run(limited.clone(), input).unwrap();
    let report = &result.calibration.report;
    assert_eq!(VerdictClass::of(report), VerdictClass::Regenerated);
    let chosen = &result.calibration.search.chosen;
    let k = chosen.waypoint_samples[line_end];
    let reached = chosen.samples[k].achieved;
    let asked = chosen.samples[k].desired;
    let off = (reached.translation.vector - asked.translation.vector).norm();
    assert!(off > 1e-5 && off < 1e-3, "{off}");
    // The written program's line target is the pose reached, not C * V.
    let written = parse(std::str::from_utf8(&result.corrected.files[0].bytes).unwrap());
    let (after, _) = base_path(&written, &frames, Some(&limited)).unwrap();
    let line = after.iter().find(|m| m.line == 4).unwrap().pose.unwrap();
    let to_reached = (line.translation.vector - reached.translation.vector).norm();
    assert!(to_reached < 2e-6, "{to_reached}");
    assert!(line.rotation.angle_to(&reached.rotation) < 2e-5);
    let doc = &report.extra["written_program"];
    assert_eq!(doc["regenerated_targets_written"][0], "job.script:4");
    // Read back and checked again: at least as good as the first check.
    assert!(result.written.agrees);
    assert!(result.written.verdict <= VerdictClass::Regenerated);

    // Frame mode cannot carry a regenerated pose: the run stops naming the target.
    let err = run(
        limited,
        ProgramInput {
            mode: Mode::Frame,
            ..input
        },
    )
    .unwrap_err();
    assert!(
        matches!(err, robocal::Error::RegeneratedNotWritable { .. }),
        "{err}"
    );
    assert!(err.to_string().contains("job.script:4"), "{err}");
}

/// A RAPID robtarget declaration of `pose` (robot base frame, mm, quaternion `w x y z`).
fn rapid_target(name: &str, pose: &Isometry3<f64>) -> String {
    let t = pose.translation.vector * 1000.0;
    let q = pose.rotation.into_inner();
    format!(
        "  CONST robtarget {name} := [[{:.6},{:.6},{:.6}],[{:.9},{:.9},{:.9},{:.9}],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];\n",
        t.x, t.y, t.z, q.w, q.i, q.j, q.k
    )
}

/// A RAPID module whose `main` calls its procedures in another order than the file has
/// them, calls one twice, and never calls another: in execution order the motions are
/// line 13 (pA), 14 (pC), 10 (pB); line 7 (pD) is never run.
fn rapid_calls(poses: &[Isometry3<f64>; 4]) -> String {
    let mut text = String::from("MODULE Order\n");
    for (name, pose) in ["pA", "pB", "pC", "pD"].iter().zip(poses) {
        text.push_str(&rapid_target(name, pose));
    }
    text.push_str(
        "  PROC unused()\n    MoveL pD, v100, fine, tool0;\n  ENDPROC\n\
         \x20 PROC second()\n    MoveL pB, v100, fine, tool0;\n  ENDPROC\n\
         \x20 PROC first()\n    MoveJ pA, v100, fine, tool0;\n    MoveL pC, v100, fine, tool0;\n  ENDPROC\n\
         \x20 PROC main()\n    first;\n    second;\n    first;\n  ENDPROC\nENDMODULE\n",
    );
    text
}

#[test]
fn a_rapid_programs_path_follows_the_calls_of_main_and_its_listing_stays_in_file_order() {
    let (robot, home, poses) = setup();
    let text = rapid_calls(&poses);
    let program = parse_program(
        "rapid",
        vec![SourceFile::new("order.mod", text.as_bytes().to_vec())],
    )
    .unwrap();
    assert_eq!(
        text.lines().nth(12).unwrap().trim(),
        "MoveJ pA, v100, fine, tool0;"
    );
    // The program model lists its motions in file order.
    let file_order: Vec<usize> = program.motions.iter().map(|m| m.line).collect();
    assert_eq!(file_order, [7, 10, 13, 14]);
    let frames = HashMap::new();
    let (listed, _) = base_path(&program, &frames, Some(&robot)).unwrap();
    let listed: Vec<usize> = listed.iter().map(|m| m.line).collect();
    assert_eq!(listed, [7, 10, 13, 14]);
    // The path follows the calls: first (pA, pC), then second (pB); the second call of
    // `first` is followed once, at its first call; `unused` is not in the path.
    let path = ProgramPath::new(&program, &frames, Some(&robot)).unwrap();
    assert!(path.execution_order);
    let lines: Vec<usize> = path.motions.iter().map(|m| m.line).collect();
    assert_eq!(lines, [13, 14, 10]);
    assert_eq!(
        path.waypoint_labels(),
        [
            "order.mod:13 (pA)",
            "order.mod:14 (pC)",
            "order.mod:10 (pB)"
        ]
    );
    assert_eq!(path.path.waypoints[0].move_type, MoveType::Joint);
    assert_eq!(path.path.waypoints[2].move_type, MoveType::Linear);
    for (w, want) in path
        .path
        .waypoints
        .iter()
        .zip([poses[0], poses[2], poses[1]])
    {
        let d = (w.pose.translation.vector - want.translation.vector).norm();
        assert!(d < 1e-8, "{d}");
    }
    // The motion never called is stated, not checked.
    let not_reached: Vec<usize> = path.not_reached.iter().map(|m| m.line).collect();
    assert_eq!(not_reached, [7]);
    assert!(
        path.notes
            .iter()
            .any(|n| n.line == 7 && n.message.contains("not reached from the program's entry")),
        "{:?}",
        path.notes
    );
    let order = path.order_json();
    assert_eq!(order["order"], "execution");
    assert_eq!(order["not_reached"][0]["line"], 7);
    assert!(
        order["followed"]
            .as_str()
            .unwrap()
            .contains("checked at its first call only")
    );

    // Calibrated: the checks (first and of the written program) report per line in the
    // order they followed; the correction's listing stays in file order, and the motion
    // never called says it was not checked.
    let base_from_virtual = poses[0];
    let shift = Isometry3::from_parts(
        Translation3::new(0.002, 0.0, 0.0),
        UnitQuaternion::identity(),
    );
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
        let o = Point3::new(p[0], p[1], p[2]);
        pairs.base.push(shift * base_from_virtual * o);
        pairs.object.push(o);
        pairs.lines.push(i + 2);
    }
    let mut cell = Cell::new(robot, base_from_virtual);
    cell.start_joints = Some(home);
    let options = CalibrateOptions::default();
    let correction = robocal::programs::CorrectionOptions::default();
    let input = ProgramInput {
        program: &program,
        frames: &frames,
        mode: Mode::Targets,
        correction: &correction,
        tool_from: None,
    };
    let result = calibrate_program(
        &cell,
        &pairs,
        input,
        &options,
        &robocal_progress::NoProgress,
    )
    .unwrap();
    let checked: Vec<usize> = result.lines.iter().map(|l| l.motion.line).collect();
    assert_eq!(checked, [13, 14, 10]);
    let written: Vec<usize> = result
        .written
        .check
        .lines
        .iter()
        .map(|l| l.motion.line)
        .collect();
    assert_eq!(written, [13, 14, 10]);
    assert_eq!(
        result.written.check.report.extra["program_order"]["order"],
        "execution"
    );
    let report = &result.calibration.report;
    assert_eq!(report.extra["program_order"]["not_reached"][0]["line"], 7);
    let verdicts = result.verdicts_json();
    let listed: Vec<u64> = verdicts["motions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["line"].as_u64().unwrap())
        .collect();
    assert_eq!(listed, [7, 10, 13, 14]);
    let unused = &result.corrected.motions[0];
    assert_eq!(unused.line, 7);
    assert!(
        unused.reason.contains("not reached from main: not checked"),
        "{}",
        unused.reason
    );
    assert!(result.corrected.notes.iter().any(|n| n.line == 7));
    for m in &result.corrected.motions[1..] {
        assert!(!m.reason.contains("not reached"), "{}", m.reason);
    }
}
