//! Corrections checked against an independent nalgebra computation from the printed numbers.
#![allow(clippy::unwrap_used)]

use std::collections::HashMap;
use std::path::PathBuf;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use robocal_programs::{
    CorrectionInput, Mode, Program, ProgramError, SourceFile, Target, correct, load_program,
    parse_program,
};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/programs")
        .join(name)
}

/// `correct` in targets mode.
fn targets(
    p: &Program,
    c: &Isometry3<f64>,
    frames: &HashMap<String, Isometry3<f64>>,
    robot: Option<&robocal_kinematics::Robot>,
) -> Result<robocal_programs::Corrected, ProgramError> {
    targets_reached(p, c, frames, robot, &[])
}

/// `correct_with_reached` in targets mode.
fn targets_reached(
    p: &Program,
    c: &Isometry3<f64>,
    frames: &HashMap<String, Isometry3<f64>>,
    robot: Option<&robocal_kinematics::Robot>,
    reached: &[Option<Vec<f64>>],
) -> Result<robocal_programs::Corrected, ProgramError> {
    let input = CorrectionInput {
        correction: c,
        frames,
        robot,
    };
    robocal_programs::correct_with_reached(p, Mode::Targets, input, reached)
}

fn c_small() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.0042, -0.0031, 0.0017),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.9f64.to_radians())
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -0.3f64.to_radians()),
    )
}

/// KUKA numbers to a pose, straight from nalgebra: Rz(A) Ry(B) Rx(C), mm, deg.
fn kuka(v: &[f64]) -> Isometry3<f64> {
    let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), v[3].to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), v[4].to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), v[5].to_radians());
    Isometry3::from_parts(
        Translation3::new(v[0] / 1000.0, v[1] / 1000.0, v[2] / 1000.0),
        r,
    )
}

fn ur(v: &[f64]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(v[0], v[1], v[2]),
        UnitQuaternion::from_scaled_axis(Vector3::new(v[3], v[4], v[5])),
    )
}

fn reparse(p: &Program, out: &robocal_programs::Corrected) -> Program {
    let files = p
        .files
        .iter()
        .zip(&out.files)
        .map(|(f, o)| SourceFile::new(f.name.clone(), o.bytes.clone()))
        .collect();
    parse_program(p.dialect.name(), files).unwrap()
}

fn printed(t: &Target) -> Vec<f64> {
    t.cartesian()
        .unwrap()
        .fields
        .iter()
        .map(|f| f.value)
        .collect()
}

/// How far a rewritten pose may be from the corrected one: each number is written with the
/// decimals the program printed it with unless that is more than 0.001 mm / 0.001 deg off
/// (`rewrite::number_edit_within`), so the position is within sqrt(3) * 0.001 mm and the
/// rotation (three angles) within 3 * 0.001 deg; a quaternion keeps 1e-8 per component.
const WRITTEN_ROTATION_TOL_RAD: f64 = 3.0 * 0.001 * std::f64::consts::PI / 180.0;

fn close(a: &Isometry3<f64>, b: &Isometry3<f64>, pos: f64, rot: f64) -> bool {
    (a.translation.vector - b.translation.vector).norm() < pos
        && a.rotation.angle_to(&b.rotation) < rot
}

#[test]
fn identity_correction_is_byte_identical() {
    let robot = robocal_kinematics::builtin("ur5e").unwrap();
    for n in ["glue_bead.script", "pick_place.src", "weld_seam.src"] {
        let p = load_program(&fixture(n), None).unwrap();
        let frames: HashMap<_, _> = [(
            "BASE_DATA[2]".to_string(),
            Isometry3::translation(0.5, 0.2, 0.0),
        )]
        .into();
        let out = targets(&p, &Isometry3::identity(), &frames, Some(&robot)).unwrap();
        for (f, o) in p.files.iter().zip(&out.files) {
            assert_eq!(f.bytes, o.bytes, "{n}");
        }
        assert_eq!(out.changed, 0);
    }
}

#[test]
fn urscript_targets_move_by_the_correction_in_their_frame() {
    let p = load_program(&fixture("glue_bead.script"), None).unwrap();
    let robot = robocal_kinematics::builtin("ur5e").unwrap();
    let c = c_small();
    let none = HashMap::new();
    let out = targets(&p, &c, &none, Some(&robot)).unwrap();
    let q = reparse(&p, &out);
    let plane = ur(&p.frames[0]
        .fields
        .iter()
        .map(|f| f.value)
        .collect::<Vec<_>>());
    for (a, b) in p.motions.iter().zip(&q.motions) {
        assert_eq!(a.line, b.line);
        match (&a.target, &b.target) {
            (Target::Cartesian(_), Target::Cartesian(_)) => {
                let f = if a.frame.is_some() {
                    plane
                } else {
                    Isometry3::identity()
                };
                let want = f.inverse() * c * f * ur(&printed(&a.target));
                let got = ur(&printed(&b.target));
                assert!(
                    close(&want, &got, 2e-6, WRITTEN_ROTATION_TOL_RAD),
                    "line {}",
                    a.line
                );
            }
            (Target::Joints(ja), Target::Joints(jb)) => {
                let fa = robot.fk_flange(&ja.joints).unwrap();
                let fb = robot.fk_flange(&jb.joints).unwrap();
                assert!(close(&(c * fa), &fb, 1e-5, 1e-5), "line {}", a.line);
                for (x, y) in ja.joints.iter().zip(&jb.joints) {
                    assert!((x - y).abs() < 0.1, "line {}: branch kept", a.line);
                }
            }
            (Target::Unknown(_), Target::Unknown(_)) => {}
            _ => panic!("target kind changed at line {}", a.line),
        }
    }
    // Lines without targets are untouched.
    let (old, new) = (
        &p.files[0],
        SourceFile::new("x", out.files[0].bytes.clone()),
    );
    for l in [1, 2, 4, 7, 8, 11, 14, 16, 20, 25, 27] {
        assert_eq!(old.line_bytes(l), new.line_bytes(l), "line {l}");
    }
    // The frame declaration is not moved in targets mode.
    assert_eq!(old.line_bytes(8), new.line_bytes(8));
}

#[test]
fn krl_pair_targets_need_the_undefined_base_and_move_in_it() {
    let p = load_program(&fixture("pick_place.src"), None).unwrap();
    let robot = robocal_kinematics::builtin("ur5e").unwrap();
    let c = c_small();
    let none = HashMap::new();
    let e = targets(&p, &c, &none, Some(&robot)).unwrap_err();
    assert!(
        e.to_string()
            .contains("pick_place.src:29:1: the target is in frame 'BASE_DATA[2]'"),
        "{e}"
    );
    let base2 = Isometry3::from_parts(
        Translation3::new(0.8, -0.3, 0.1),
        UnitQuaternion::from_euler_angles(0.0, 0.0, 0.4),
    );
    let frames: HashMap<_, _> = [("BASE_DATA[2]".to_string(), base2)].into();
    let e = targets(&p, &c, &frames, None).unwrap_err();
    assert!(
        e.to_string()
            .contains(":43:1: a joint target needs the robot"),
        "{e}"
    );
    let out = targets(&p, &c, &frames, Some(&robot)).unwrap();
    // The .src is byte-identical (targets live in the .dat), except the inline axis target.
    let src_old = &p.files[0];
    let src_new = SourceFile::new("s", out.files[0].bytes.clone());
    for l in 1..=src_old.line_count() {
        if l != 44 {
            assert_eq!(src_old.line_bytes(l), src_new.line_bytes(l), "line {l}");
        }
    }
    assert!(
        out.files[0]
            .bytes
            .windows(2)
            .filter(|w| w == b"\r\n")
            .count()
            == 51
    );
    assert_eq!(out.files[1].file_name, "pick_place.dat");
    let q = reparse(&p, &out);
    for (a, b) in p.motions.iter().zip(&q.motions) {
        if let (Target::Cartesian(_), Target::Cartesian(_)) = (&a.target, &b.target) {
            let want = base2.inverse() * c * base2 * kuka(&printed(&a.target));
            assert!(
                close(
                    &want,
                    &kuka(&printed(&b.target)),
                    2e-6,
                    WRITTEN_ROTATION_TOL_RAD
                ),
                "line {}",
                a.line
            );
        }
    }
    assert!(
        out.notes
            .iter()
            .any(|n| n.message.contains("configuration not re-checked") && n.line == 10)
    );
}

#[test]
fn frame_mode_moves_only_the_declared_base() {
    let p = load_program(&fixture("weld_seam.src"), None).unwrap();
    let c = c_small();
    let none = HashMap::new();
    let out = correct(
        &p,
        Mode::Frame,
        CorrectionInput {
            correction: &c,
            frames: &none,
            robot: None,
        },
    )
    .unwrap();
    let old = &p.files[0];
    let new = SourceFile::new("w", out.files[0].bytes.clone());
    for l in 1..=old.line_count() {
        if l != 6 {
            assert_eq!(old.line_bytes(l), new.line_bytes(l), "line {l}");
        }
    }
    let q = reparse(&p, &out);
    let want = c * kuka(
        &p.frames[0]
            .fields
            .iter()
            .map(|f| f.value)
            .collect::<Vec<_>>(),
    );
    let got = kuka(
        &q.frames[0]
            .fields
            .iter()
            .map(|f| f.value)
            .collect::<Vec<_>>(),
    );
    assert!(close(&want, &got, 2e-6, WRITTEN_ROTATION_TOL_RAD));
}

#[test]
fn frame_mode_refuses_a_program_without_its_frame_and_prints_it() {
    let p = load_program(&fixture("pick_place.src"), None).unwrap();
    let none = HashMap::new();
    let e = correct(
        &p,
        Mode::Frame,
        CorrectionInput {
            correction: &c_small(),
            frames: &none,
            robot: None,
        },
    )
    .unwrap_err();
    assert!(matches!(e, ProgramError::NoDeclaredFrame { .. }));
    let m = e.to_string();
    assert!(
        m.contains("targets use BASE_DATA[2]") && m.contains("{X 4.200, Y -3.100, Z 1.700, A 0.9"),
        "{m}"
    );
    let ur = parse_program(
        "urscript",
        vec![SourceFile::new(
            "a.script",
            b"movel(p[0.1,0.2,0.3,0,0,0], v=0.1)\n".to_vec(),
        )],
    )
    .unwrap();
    let e = correct(
        &ur,
        Mode::Frame,
        CorrectionInput {
            correction: &c_small(),
            frames: &none,
            robot: None,
        },
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("p[0.004200, -0.003100, 0.001700,"),
        "{e}"
    );
}

#[test]
fn a_named_target_used_in_two_frames_is_a_conflict() {
    let text = b"global a=p[0.1,0.2,0.3,0,0,0]\nglobal F=p[0.5,0,0,0,0,0.5]\nmovel(a, v=0.1)\nmovel(pose_trans(F, a), v=0.1)\n";
    let p = parse_program("urscript", vec![SourceFile::new("a.script", text.to_vec())]).unwrap();
    let none = HashMap::new();
    let e = targets(&p, &c_small(), &none, None).unwrap_err();
    assert!(matches!(e, ProgramError::ConflictingEdit { .. }), "{e}");
    assert!(e.to_string().starts_with("a.script:1:"), "{e}");
}

/// The KR 6 R900 sixx's controller convention, written out by hand from its data sheet (not
/// through the library's map): model = (-A1, A2 + 90, A3 - 90, -A4, A5, -A6), degrees in,
/// radians out.
fn kr6_model_from_axes(a: &[f64]) -> Vec<f64> {
    [-a[0], a[1] + 90.0, a[2] - 90.0, -a[3], a[4], -a[5]]
        .iter()
        .map(|d| d.to_radians())
        .collect()
}

#[test]
fn krl_axis_targets_are_corrected_in_the_controllers_joint_convention() {
    let p = load_program(&fixture("weld_seam.src"), None).unwrap();
    let robot = robocal_kinematics::builtin("kr6_r900").unwrap();
    let c = c_small();
    let none = HashMap::new();
    let out = targets(&p, &c, &none, Some(&robot)).unwrap();
    let q = reparse(&p, &out);
    let base = *robot.base();
    let mut checked = 0;
    for (a, b) in p.motions.iter().zip(&q.motions) {
        let (Target::Joints(ja), Target::Joints(jb)) = (&a.target, &b.target) else {
            continue;
        };
        let deg = |j: &robocal_programs::JointTarget| -> Vec<f64> {
            j.joints[..6].iter().map(|v| v.to_degrees()).collect()
        };
        let (da, db) = (deg(ja), deg(jb));
        let fa = robot.fk_flange(&kr6_model_from_axes(&da)).unwrap();
        let fb = robot.fk_flange(&kr6_model_from_axes(&db)).unwrap();
        // The flange moves by the base-frame correction: world = base * C * base^-1 * world.
        let want = base * c * base.inverse() * fa;
        assert!(close(&want, &fb, 1e-5, 1e-5), "line {}", a.line);
        for (x, y) in da.iter().zip(&db) {
            assert!(
                (x - y).abs() < 5.0,
                "line {}: A-values stay on the branch",
                a.line
            );
        }
        checked += 1;
    }
    assert_eq!(checked, 2, "both AXIS targets of weld_seam.src");
}

/// With the joints the corrected target is reached with, KUKA's `T` is recomputed from them
/// (bit i = axis i+1 negative, in the controller's convention) and `S` is kept.
#[test]
fn krl_turn_bits_are_recomputed_from_the_reached_joints() {
    let p = load_program(&fixture("weld_seam.src"), None).unwrap();
    let robot = robocal_kinematics::builtin("kr6_r900").unwrap();
    let c = c_small();
    let none = HashMap::new();
    let line = p.motions[1].line;
    assert!(matches!(p.motions[1].target, Target::Cartesian(_)));
    let mut reached = vec![None; p.motions.len()];
    // A1, A2 and A6 negative: T = 0b100011.
    reached[1] = Some(kr6_model_from_axes(&[-10.0, -80.0, 95.0, 5.0, 40.0, -3.0]));
    let out = targets_reached(&p, &c, &none, Some(&robot), &reached).unwrap();
    let text = String::from_utf8(out.files[0].bytes.clone()).unwrap();
    let new_line = text.lines().nth(line - 1).unwrap();
    assert!(new_line.contains("S 'B010', T 'B100011'}"), "{new_line}");
    let note = out.notes.iter().find(|n| n.line == line).unwrap();
    assert!(
        note.message
            .contains("T changed from 'B000010' to 'B100011'")
            && note.message.contains("S kept (not re-checked)"),
        "{}",
        note.message
    );
    // The rest of the line is as printed.
    assert!(
        new_line.starts_with("PTP {X ") && new_line.ends_with("} C_PTP"),
        "{new_line}"
    );
    // Without the reached joints the configuration is kept and said to be not re-checked.
    let plain = targets(&p, &c, &none, Some(&robot)).unwrap();
    assert!(
        plain
            .notes
            .iter()
            .any(|n| n.line == line && n.message.contains("configuration not re-checked"))
    );
}

/// Fanuc's turn numbers of J1, J4, J6 are recomputed; the letters are kept.
#[test]
fn fanuc_turn_numbers_are_recomputed_from_the_reached_joints() {
    let p = load_program(&fixture("pick_taught.ls"), None).unwrap();
    let robot = robocal_kinematics::builtin("lrmate200id").unwrap();
    let uf1 = Isometry3::translation(0.1, 0.0, 0.0);
    let frames: HashMap<String, Isometry3<f64>> = ["UF1", "UF2", "UF3"]
        .iter()
        .map(|n| (n.to_string(), uf1))
        .collect();
    let k = p
        .motions
        .iter()
        .position(|m| matches!(m.target, Target::Cartesian(_)))
        .unwrap();
    let mut reached = vec![None; p.motions.len()];
    // Controller J6 at 200 deg is one turn: the model joints by the library's own map (the
    // convention itself is checked against the data sheet in the kinematics tests).
    let ctrl: Vec<f64> = [5.0, 10.0, -20.0, 0.0, -60.0, 200.0]
        .iter()
        .map(|d: &f64| d.to_radians())
        .collect();
    reached[k] = Some(robot.model_from_controller(&ctrl).unwrap());
    let out = targets_reached(&p, &c_small(), &frames, Some(&robot), &reached).unwrap();
    let text = String::from_utf8(out.files[0].bytes.clone()).unwrap();
    assert_eq!(
        text.matches("CONFIG : 'N U T, 0, 0, 1'").count(),
        1,
        "exactly the reached target's CONFIG changes"
    );
    assert!(
        out.notes.iter().any(|n| n
            .message
            .contains("from 'N U T, 0, 0, 0' to 'N U T, 0, 0, 1'")),
        "{:?}",
        out.notes
    );
}

/// A KUKA orientation printed with `B` beyond a quarter turn (`B 96`): an identity correction
/// leaves the file byte-identical, and a small correction keeps the printed triple's branch
/// (`B` near 96, not `B 84` with `A` and `C` half a turn away) while the pose is the corrected
/// one (Rz(A) Ry(B) Rx(C), against nalgebra).
#[test]
fn a_kuka_b_beyond_a_quarter_turn_keeps_its_triple() {
    let text = "DEF p( )\n  $BASE = {X 0, Y 0, Z 0, A 0, B 0, C 0}\n  LIN {X 500.0, Y 20.0, Z 300.0, A 10.0, B 96.0, C 170.0}\nEND\n";
    let p = robocal_programs::parse_program(
        "krl",
        vec![robocal_programs::SourceFile::new(
            "p.src",
            text.as_bytes().to_vec(),
        )],
    )
    .unwrap();
    let frames = HashMap::new();
    let run = |c: &Isometry3<f64>| {
        let input = robocal_programs::CorrectionInput {
            correction: c,
            frames: &frames,
            robot: None,
        };
        let options = robocal_programs::CorrectionOptions {
            scope: robocal_programs::Scope::All,
            ..Default::default()
        };
        robocal_programs::correct_motions(&p, robocal_programs::Mode::Targets, input, &options, &[])
            .unwrap()
    };
    let same = run(&Isometry3::identity());
    assert_eq!(same.files[0].bytes, text.as_bytes());
    let c = Isometry3::from_parts(
        Translation3::new(0.002, -0.001, 0.0005),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.2_f64.to_radians()),
    );
    let out = run(&c);
    let new = String::from_utf8(out.files[0].bytes.clone()).unwrap();
    let line = new.lines().nth(2).unwrap();
    let num = |key: &str| -> f64 {
        let at = line.find(&format!("{key} ")).unwrap() + key.len() + 1;
        line[at..]
            .split([',', '}'])
            .next()
            .unwrap()
            .trim()
            .parse()
            .unwrap()
    };
    assert!((num("B") - 96.0).abs() < 1.0, "{line}");
    let kuka = |x: f64, y: f64, z: f64, a: f64, b: f64, cc: f64| {
        Isometry3::from_parts(
            Translation3::new(x / 1e3, y / 1e3, z / 1e3),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a.to_radians())
                * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), b.to_radians())
                * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), cc.to_radians()),
        )
    };
    let want = c * kuka(500.0, 20.0, 300.0, 10.0, 96.0, 170.0);
    let got = kuka(num("X"), num("Y"), num("Z"), num("A"), num("B"), num("C"));
    assert!(
        (got.translation.vector - want.translation.vector).norm() < 2e-6,
        "{line}"
    );
    // Each angle is written with its printed decimals unless that is more than 0.001 deg off.
    assert!(
        got.rotation.angle_to(&want.rotation) < 3.0 * 0.001_f64.to_radians(),
        "{line}"
    );
}
