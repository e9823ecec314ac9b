//! Round trips of the neutral export: exporting a fixture's motions to every dialect and
//! parsing the result gives the same motions (poses to 1e-6 m / 1e-6 rad, joints to 1e-9 rad).
#![allow(clippy::unwrap_used)]

use std::collections::HashMap;
use std::path::PathBuf;

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use robocal_programs::{
    DialectRef, PathMotion, SourceFile, Target, all_dialects, base_path, dialect_by_name, export,
    load_program, parse_program,
};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/programs")
        .join(name)
}

fn close(a: &Option<Isometry3<f64>>, b: &Option<Isometry3<f64>>) -> bool {
    match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => {
            (a.translation.vector - b.translation.vector).norm() < 1e-6
                && a.rotation.angle_to(&b.rotation) < 1e-6
        }
        _ => false,
    }
}

fn same(a: &[PathMotion], b: &[PathMotion], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x.kind, y.kind, "{what}: line {}", x.line);
        assert!(close(&x.pose, &y.pose), "{what}: line {}", x.line);
        assert!(close(&x.via, &y.via), "{what}: line {} via", x.line);
        match (&x.joints, &y.joints) {
            (None, None) => {}
            (Some(p), Some(q)) => {
                assert_eq!(p.len(), q.len());
                for (u, v) in p.iter().zip(q) {
                    assert!((u - v).abs() < 1e-9, "{what}: line {}", x.line);
                }
            }
            _ => panic!("{what}: line {}: joint target lost", x.line),
        }
    }
}

#[test]
fn export_then_parse_gives_the_same_motions() {
    let undeclared = Isometry3::from_parts(
        Translation3::new(0.8, -0.3, 0.1),
        UnitQuaternion::from_euler_angles(0.1, -0.05, 0.4),
    );
    for name in [
        "glue_bead.script",
        "pick_place.src",
        "weld_seam.src",
        "pick_place.mod",
        "robodk_deburr.mod",
        "pick_taught.ls",
        "robodk_path.ls",
    ] {
        let p = load_program(&fixture(name), None).unwrap();
        let frames: HashMap<String, Isometry3<f64>> = p
            .used_frames()
            .into_iter()
            .filter(|f| f.decl.is_none())
            .map(|f| (f.name.clone(), undeclared))
            .collect();
        let (motions, _) = base_path(&p, &frames, None).unwrap();
        // A linear motion to a joint target exists only in URScript.
        let exportable: Vec<PathMotion> = motions.clone();
        let tool = p
            .motions
            .iter()
            .find_map(|m| m.tool.as_ref().and_then(|t| t.decl))
            .map(|d| p.tools[d].pose);
        for (target, file) in [
            ("urscript", "x.script"),
            ("krl", "x.src"),
            ("rapid", "x.mod"),
            ("fanuc-ls", "x.ls"),
        ] {
            let what = format!("{name} -> {target}");
            let e = match export(
                dialect_by_name(target).unwrap(),
                &exportable,
                tool.as_ref(),
                name,
            ) {
                Ok(e) => e,
                Err(e) => {
                    let linear_joint = exportable.iter().any(|m| {
                        m.joints.is_some() && m.kind == robocal_programs::MoveKind::Linear
                    });
                    assert!(linear_joint && target != "urscript", "{what}: {e}");
                    continue;
                }
            };
            assert!(e.text.contains("not carried over"), "{what}");
            let q = parse_program(
                target,
                vec![SourceFile::new(file, e.text.clone().into_bytes())],
            )
            .unwrap_or_else(|err| panic!("{what}: {err}\n{}", e.text));
            assert!(
                q.not_understood.is_empty() || target == "fanuc-ls",
                "{what}: {:?}",
                q.not_understood
            );
            let (back, _) = base_path(&q, &HashMap::new(), None).unwrap();
            same(&exportable, &back, &what);
            if let (Some(t), "urscript" | "krl" | "rapid") = (tool, target) {
                assert!(close(&Some(t), &Some(q.tools[0].pose)), "{what}: tool");
            }
            // Every Cartesian target of the export is in the base frame.
            for m in &q.motions {
                if let Target::Cartesian(_) = m.target {
                    assert!(m.frame.as_ref().is_none_or(|f| f.decl.is_none()), "{what}");
                }
            }
        }
    }
}

#[test]
fn an_unknown_export_target_is_refused_with_the_known_names() {
    // The target is a dialect value: an unknown name is refused where it is parsed.
    let e = "cobol".parse::<DialectRef>().unwrap_err();
    assert!(e.to_string().contains("unknown dialect 'cobol'"), "{e}");
    for d in all_dialects() {
        assert!(e.to_string().contains(d.name()), "{e}");
    }
    // An alias parses to its dialect, any case.
    assert_eq!("KUKA".parse::<DialectRef>().unwrap(), "krl");
}

/// With a robot whose controller convention differs from its model (the KR 6 R900), a KRL
/// program's AXIS values are exported as the program states them (the controller's), and the
/// pose of a joint target comes from them through the convention.
#[test]
fn joint_targets_keep_the_controllers_values_through_a_robot_with_a_convention() {
    let p = load_program(&fixture("weld_seam.src"), None).unwrap();
    let robot = robocal_kinematics::builtin("kr6_r900").unwrap();
    let (motions, _) = base_path(&p, &HashMap::new(), Some(&robot)).unwrap();
    let first = &motions[0];
    let printed: Vec<f64> = [0.0_f64, -90.0, 90.0, 0.0, 45.0, 0.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    assert_eq!(first.joints.as_deref(), Some(printed.as_slice()));
    // The model's joints by the data sheet: (-A1, A2 + 90, A3 - 90, -A4, A5, -A6).
    let model: Vec<f64> = [0.0_f64, 0.0, 0.0, 0.0, 45.0, 0.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let want = robot.base().inverse() * robot.fk(&model).unwrap();
    assert!(close(&first.pose, &Some(want)));
    let e = export(
        dialect_by_name("krl").unwrap(),
        &motions,
        None,
        "weld_seam.src",
    )
    .unwrap();
    assert!(
        e.text
            .contains("PTP {AXIS: A1 0.000000000, A2 -90.000000000, A3 90.000000000"),
        "{}",
        e.text
    );
}

#[test]
fn joint_targets_outside_the_limits_are_kept_as_commanded_and_named() {
    let none = HashMap::new();
    // KUKA A1 200 deg (limit +-170), a UR q6 of 7.5 rad (limit +-2 pi) and a q5 of 1e300 rad.
    let krl = parse_program(
        "krl",
        vec![SourceFile::new(
            "p.src",
            b"DEF p()\nPTP {A1 200, A2 -90, A3 90, A4 0, A5 0, A6 0}\nEND\n".to_vec(),
        )],
    )
    .unwrap();
    let kr6 = robocal_kinematics::builtin("kr6_r900").unwrap();
    let (motions, _) = base_path(&krl, &none, Some(&kr6)).unwrap();
    let q = motions[0].model_joints.as_ref().unwrap();
    // KUKA turns A1 the other way round: the model's joint 1 is -200 deg.
    assert!((q[0] + 200f64.to_radians()).abs() < 1e-12, "{q:?}");
    let problem = robocal_programs::joint_target_problem(&kr6, q).unwrap();
    assert!(
        problem.contains("joint 1")
            && problem.contains("-200.000 deg")
            && problem.contains("outside its limits [-170.000, 170.000] deg"),
        "{problem}"
    );
    let ur5e = robocal_kinematics::builtin("ur5e").unwrap();
    for (text, joint, what) in [
        (
            "0, -1.57, 1.57, 0, 1.57, 7.5",
            "joint 6",
            "outside its limits",
        ),
        (
            "0, -1.57, 1.57, 0, 1e300, 0",
            "joint 5",
            "is not a joint position",
        ),
    ] {
        let p = parse_program(
            "urscript",
            vec![SourceFile::new(
                "p.script",
                format!("def p():\n  movej([{text}], a=1, v=1)\nend\n").into_bytes(),
            )],
        )
        .unwrap();
        let (motions, _) = base_path(&p, &none, Some(&ur5e)).unwrap();
        assert!(motions[0].pose.is_some());
        let q = motions[0].model_joints.as_ref().unwrap();
        let problem = robocal_programs::joint_target_problem(&ur5e, q).unwrap();
        assert!(
            problem.contains(joint) && problem.contains(what),
            "{problem}"
        );
    }
    // Within the limits: no problem.
    let (motions, _) = base_path(
        &load_program(&fixture("glue_bead.script"), None).unwrap(),
        &none,
        Some(&ur5e),
    )
    .unwrap();
    for m in motions.iter().filter_map(|m| m.model_joints.as_ref()) {
        assert_eq!(robocal_programs::joint_target_problem(&ur5e, m), None);
    }
}

#[test]
fn a_pose_that_overflows_in_mm_is_an_error_not_inf() {
    let none = HashMap::new();
    let p = parse_program(
        "urscript",
        vec![SourceFile::new(
            "p.script",
            b"def p():\n  movel(p[0.5, 0, 0.3, 0, 3.14, 0])\n  movel(p[1e308, 0, 0.3, 0, 3.14, 0])\nend\n"
                .to_vec(),
        )],
    )
    .unwrap();
    let (motions, _) = base_path(&p, &none, None).unwrap();
    let err = robocal_programs::to_csv(&motions, "p.script", 0.001).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("p.script:3") && text.contains("not a finite number in mm"),
        "{text}"
    );
}
