//! ABB RAPID and Fanuc LS: parse, round trip, corrections checked against nalgebra, bad
//! input, and random programs that must round-trip byte for byte.
#![allow(clippy::unwrap_used)]

use std::collections::HashMap;
use std::f64::consts::FRAC_1_SQRT_2;
use std::path::PathBuf;

use nalgebra::{Isometry3, Quaternion, Rotation3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use robocal_programs::{
    Configuration, CorrectionInput, Mode, MoveKind, Program, SourceFile, Target, apply_edits,
    correct, load_program, parse_program,
};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/programs")
        .join(name)
}

fn parse_text(dialect: &str, name: &str, text: &[u8]) -> robocal_programs::Result<Program> {
    parse_program(dialect, vec![SourceFile::new(name, text.to_vec())])
}

fn correction() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.0021, -0.0013, 0.0008),
        UnitQuaternion::from_euler_angles(0.002, -0.0015, 0.003),
    )
}

/// The program without its joint-target motions (those need a robot to be corrected).
fn cartesian_only(p: &Program) -> Program {
    Program {
        motions: p
            .motions
            .iter()
            .filter(|m| {
                !matches!(m.target, Target::Joints(_)) && !matches!(m.via, Some(Target::Joints(_)))
            })
            .cloned()
            .collect(),
        ..p.clone()
    }
}

const FIXTURES: [&str; 4] = [
    "pick_place.mod",
    "robodk_deburr.mod",
    "pick_taught.ls",
    "robodk_path.ls",
];

#[test]
fn every_rapid_and_fanuc_fixture_round_trips_byte_identical() {
    for name in FIXTURES {
        let p = load_program(&fixture(name), None).unwrap();
        let out = apply_edits(&p, &[], &[]).unwrap();
        assert_eq!(out[0], std::fs::read(fixture(name)).unwrap(), "{name}");
        // The identity correction changes nothing either.
        let frames: HashMap<String, Isometry3<f64>> = ["UF1", "UF2", "UF3", "wobjFixture"]
            .iter()
            .map(|n| (n.to_string(), Isometry3::identity()))
            .collect();
        let c = correct(
            &cartesian_only(&p),
            Mode::Targets,
            CorrectionInput {
                correction: &Isometry3::identity(),
                frames: &frames,
                robot: None,
            },
        )
        .unwrap();
        assert_eq!(c.files[0].bytes, p.files[0].bytes, "{name}");
        assert_eq!(c.changed, 0);
    }
}

#[test]
fn dialect_is_chosen_by_extension_and_content() {
    assert_eq!(
        load_program(&fixture("pick_place.mod"), None)
            .unwrap()
            .dialect,
        "rapid"
    );
    assert_eq!(
        load_program(&fixture("pick_taught.ls"), None)
            .unwrap()
            .dialect,
        "fanuc-ls"
    );
    let rapid = std::fs::read(fixture("robodk_deburr.mod")).unwrap();
    let ls = std::fs::read(fixture("robodk_path.ls")).unwrap();
    let by_content = |b: &[u8]| {
        robocal_programs::select_dialect(std::path::Path::new("program.txt"), None, Some(b))
            .unwrap()
            .name()
    };
    assert_eq!(by_content(&rapid), "rapid");
    assert_eq!(by_content(&ls), "fanuc-ls");
}

fn span_text(p: &Program, span: &robocal_programs::Span) -> String {
    String::from_utf8_lossy(&p.files[span.file()].bytes[span.byte_start()..span.byte_end()])
        .into_owned()
}

#[test]
fn rapid_module_reads_targets_frames_tools_and_confdata() {
    let p = load_program(&fixture("pick_place.mod"), None).unwrap();
    let kinds: Vec<(usize, MoveKind)> = p.motions.iter().map(|m| (m.line, m.kind)).collect();
    assert_eq!(
        kinds,
        vec![
            (22, MoveKind::Joint),
            (31, MoveKind::Joint),
            (32, MoveKind::Linear),
            (35, MoveKind::Linear),
            (39, MoveKind::Circular),
            (40, MoveKind::Linear),
            (43, MoveKind::Linear),
            (44, MoveKind::Joint),
        ]
    );
    // MoveAbsJ jHome: degrees to radians.
    let Target::Joints(j) = &p.motions[0].target else {
        panic!("joint target expected")
    };
    assert!((j.joints[4] - 70f64.to_radians()).abs() < 1e-12);
    assert!(p.motions[0].frame.is_none());
    // pPick in wobjTable with tGripper; quaternion w first.
    let m = &p.motions[2];
    let Target::Cartesian(t) = &m.target else {
        panic!("cartesian target expected")
    };
    assert_eq!(t.name.as_deref(), Some("pPick"));
    assert_eq!(m.frame.as_ref().unwrap().name, "wobjTable");
    assert_eq!(m.tool.as_ref().unwrap().name, "tGripper");
    assert!((t.pose.translation.vector - Vector3::new(0.05, 0.04, 0.0055)).norm() < 1e-12);
    let expect =
        UnitQuaternion::from_quaternion(Quaternion::new(0.0, FRAC_1_SQRT_2, FRAC_1_SQRT_2, 0.0));
    assert!(t.pose.rotation.angle_to(&expect) < 1e-12);
    assert_eq!(span_text(&p, &t.fields[2].span), "5.5");
    assert_eq!(t.fields[2].span.line(), 14);
    let Configuration::Abb { cf, spans } = &t.config else {
        panic!("confdata expected")
    };
    assert_eq!(*cf, [0, 0, -1, 0]);
    assert_eq!(span_text(&p, &spans[2]), "-1");
    assert_eq!(m.speed_m_s, Some(0.1)); // vSlow is declared as 100 mm/s
    // Offs(..) is read as its base target and a constant shift (and listed); the
    // object-framed work object is listed too.
    assert!(
        matches!(&p.motions[3].target, Target::Cartesian(t) if t.name.as_deref() == Some("pPick"))
    );
    assert_eq!(
        p.motions[3].offset,
        Some(robocal_programs::TargetOffset::InFrame(Vector3::new(
            0.0, 0.0, 0.06
        )))
    );
    let nu: Vec<usize> = p.not_understood.iter().map(|n| n.line).collect();
    assert_eq!(nu, vec![11, 35]);
    // MoveC: via first; the inline literal of line 40.
    assert!(
        matches!(&p.motions[4].via, Some(Target::Cartesian(v)) if v.name.as_deref() == Some("pArcVia"))
    );
    assert!(p.motions[4].frame.as_ref().unwrap().decl.is_none());
    let Target::Cartesian(inline) = &p.motions[5].target else {
        panic!("inline target expected")
    };
    assert!(inline.name.is_none());
    assert_eq!(span_text(&p, &inline.fields[2].span), "-8");
    // Declarations: the tool frame and the table's user frame.
    assert_eq!(p.tools.len(), 1);
    assert!((p.tools[0].pose.translation.vector.z - 0.1365).abs() < 1e-12);
    assert_eq!(p.frames.len(), 1);
    assert_eq!(p.frames[0].name, "wobjTable");
    assert_eq!(p.frames[0].line, 10);
}

#[test]
fn fanuc_program_reads_positions_frames_and_config() {
    let p = load_program(&fixture("pick_taught.ls"), None).unwrap();
    let lines: Vec<usize> = p.motions.iter().map(|m| m.line).collect();
    assert_eq!(lines, vec![26, 28, 29, 33, 34, 36, 37, 39, 43]);
    let Target::Joints(home) = &p.motions[0].target else {
        panic!("joint target expected")
    };
    assert!((home.joints[4] + 75f64.to_radians()).abs() < 1e-12);
    assert_eq!(p.motions[0].frame.as_ref().unwrap().name, "UF1");
    assert_eq!(p.motions[0].tool.as_ref().unwrap().name, "UT2");
    let Target::Cartesian(pick) = &p.motions[2].target else {
        panic!("cartesian target expected")
    };
    assert_eq!(pick.name.as_deref(), Some("P[3]"));
    assert_eq!(span_text(&p, &pick.fields[2].span), "12.250");
    let Configuration::Fanuc { text, .. } = &pick.config else {
        panic!("CONFIG expected")
    };
    assert_eq!(text, "N U T, 0, 0, 0");
    // W, P, R = 180, 0, -90 deg: R = Rz(-90) Ry(0) Rx(180).
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), -90f64.to_radians())
        * Rotation3::from_axis_angle(&Vector3::x_axis(), 180f64.to_radians());
    assert!(pick.pose.rotation.to_rotation_matrix().angle_to(&r) < 1e-12);
    assert_eq!(p.motions[2].speed_m_s, Some(0.25));
    // C P[4] / : P[5]
    let c = &p.motions[4];
    assert_eq!(c.kind, MoveKind::Circular);
    assert!(matches!(&c.via, Some(Target::Cartesian(v)) if v.name.as_deref() == Some("P[4]")));
    assert!(matches!(&c.target, Target::Cartesian(v) if v.name.as_deref() == Some("P[5]")));
    // PR[1] is held by the controller; Tool_Offset is not modelled: both listed.
    assert!(matches!(&p.motions[6].target, Target::Unknown(t) if t == "PR[1]"));
    let nu: Vec<usize> = p.not_understood.iter().map(|n| n.line).collect();
    assert_eq!(nu, vec![36, 37]);
    assert_eq!(p.motions[7].frame.as_ref().unwrap().name, "UF3");
    // No frame values in an LS file.
    assert!(p.frames.is_empty() && p.tools.is_empty());
}

/// The pose of printed RAPID numbers `x y z q1 q2 q3 q4`, built with nalgebra directly.
fn rapid_pose(n: &[f64]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(n[0] / 1000.0, n[1] / 1000.0, n[2] / 1000.0),
        UnitQuaternion::from_quaternion(Quaternion::new(n[3], n[4], n[5], n[6])),
    )
}

/// The pose of printed Fanuc numbers `X Y Z W P R`: `Rz(R) Ry(P) Rx(W)`.
fn fanuc_pose(n: &[f64]) -> Isometry3<f64> {
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), n[5].to_radians())
        * Rotation3::from_axis_angle(&Vector3::y_axis(), n[4].to_radians())
        * Rotation3::from_axis_angle(&Vector3::x_axis(), n[3].to_radians());
    Isometry3::from_parts(
        Translation3::new(n[0] / 1000.0, n[1] / 1000.0, n[2] / 1000.0),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

fn values(t: &Target) -> Vec<f64> {
    match t {
        Target::Cartesian(c) => c.fields.iter().map(|f| f.value).collect(),
        _ => Vec::new(),
    }
}

/// How far a rewritten pose may be from the corrected one: each number is written with the
/// decimals the program printed it with unless that is more than 0.001 mm / 0.001 deg off
/// (`rewrite::number_edit_within`), so the position is within sqrt(3) * 0.001 mm and the
/// rotation (three angles) within 3 * 0.001 deg; a quaternion keeps 1e-8 per component.
const WRITTEN_ROTATION_TOL_RAD: f64 = 3.0 * 0.001 * std::f64::consts::PI / 180.0;

fn pose_error(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    (
        (a.translation.vector - b.translation.vector).norm(),
        a.rotation.angle_to(&b.rotation),
    )
}

/// Every Cartesian target (and via) of `after` equals `C * F * before` in the base frame.
fn check_corrected(
    before: &Program,
    after: &Program,
    frame: &Isometry3<f64>,
    pose: fn(&[f64]) -> Isometry3<f64>,
) {
    let c = correction();
    for (a, b) in before.motions.iter().zip(&after.motions) {
        let ta = std::iter::once(&a.target).chain(a.via.iter());
        let tb = std::iter::once(&b.target).chain(b.via.iter());
        for (x, y) in ta.zip(tb) {
            if let Target::Cartesian(_) = x {
                let (dt, dr) =
                    pose_error(&(frame * pose(&values(y))), &(c * frame * pose(&values(x))));
                assert!(
                    dt < 2e-6 && dr < WRITTEN_ROTATION_TOL_RAD,
                    "line {}: {dt} m, {dr} rad",
                    a.line
                );
            }
        }
    }
}

#[test]
fn rapid_targets_mode_matches_nalgebra_and_keeps_the_rest() {
    let p = load_program(&fixture("robodk_deburr.mod"), None).unwrap();
    let c = correction();
    let frames = HashMap::new();
    let input = CorrectionInput {
        correction: &c,
        frames: &frames,
        robot: None,
    };
    let out = correct(&cartesian_only(&p), Mode::Targets, input).unwrap();
    assert!(
        out.notes
            .iter()
            .any(|n| n.message.contains("configuration not re-checked"))
    );
    let q = parse_text("rapid", "robodk_deburr.mod", &out.files[0].bytes).unwrap();
    let u = rapid_pose(
        &p.frames[0]
            .fields
            .iter()
            .map(|f| f.value)
            .collect::<Vec<_>>(),
    );
    check_corrected(&p, &q, &u, rapid_pose);
    for m in &q.motions {
        if let Target::Cartesian(t) = &m.target {
            let v = values(&m.target);
            let n = v[3..].iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!(
                (n - 1.0).abs() < 1e-7,
                "line {}: quaternion norm {n}",
                m.line
            );
            // Printed with at least the original precision.
            assert!(t.fields.iter().all(|f| f.decimals >= 6));
        }
    }
    // Lines without Cartesian targets are byte-identical.
    let old = String::from_utf8(p.files[0].bytes.clone()).unwrap();
    let new = String::from_utf8(out.files[0].bytes.clone()).unwrap();
    for (a, b) in old.lines().zip(new.lines()) {
        if !a.contains("MoveL [[") && !a.contains("MoveJ [[") && !a.contains("MoveC [[") {
            assert_eq!(a, b);
        }
    }
}

#[test]
fn rapid_frame_mode_changes_only_the_uframe() {
    let p = load_program(&fixture("robodk_deburr.mod"), None).unwrap();
    let c = correction();
    let frames = HashMap::new();
    let input = CorrectionInput {
        correction: &c,
        frames: &frames,
        robot: None,
    };
    let out = correct(&p, Mode::Frame, input).unwrap();
    let old = String::from_utf8(p.files[0].bytes.clone()).unwrap();
    let new = String::from_utf8(out.files[0].bytes.clone()).unwrap();
    let changed: Vec<usize> = old
        .lines()
        .zip(new.lines())
        .enumerate()
        .filter(|(_, (a, b))| a != b)
        .map(|(i, _)| i + 1)
        .collect();
    assert_eq!(changed, vec![7]);
    let q = parse_text("rapid", "x.mod", new.as_bytes()).unwrap();
    let u0 = rapid_pose(
        &p.frames[0]
            .fields
            .iter()
            .map(|f| f.value)
            .collect::<Vec<_>>(),
    );
    let u1 = rapid_pose(
        &q.frames[0]
            .fields
            .iter()
            .map(|f| f.value)
            .collect::<Vec<_>>(),
    );
    let (dt, dr) = pose_error(&u1, &(c * u0));
    assert!(
        dt < 2e-6 && dr < WRITTEN_ROTATION_TOL_RAD,
        "{dt} m, {dr} rad"
    );
    // pick_place.mod also uses a work object that is not modelled: frame mode is refused.
    let p = load_program(&fixture("pick_place.mod"), None).unwrap();
    let e = correct(&p, Mode::Frame, input).unwrap_err().to_string();
    assert!(e.contains("wobjFixture"), "{e}");
    assert!(e.contains("[["), "{e}");
}

#[test]
fn fanuc_targets_mode_needs_the_user_frame_and_matches_nalgebra() {
    let p = load_program(&fixture("robodk_path.ls"), None).unwrap();
    let cart = cartesian_only(&p);
    let c = correction();
    let none = HashMap::new();
    let input = CorrectionInput {
        correction: &c,
        frames: &none,
        robot: None,
    };
    let e = correct(&cart, Mode::Targets, input)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("robodk_path.ls:") || e.contains("robodk_path.ls:"),
        "{e}"
    );
    assert!(e.contains("--frame UF2=frame.json"), "{e}");
    let uf2 = Isometry3::from_parts(
        Translation3::new(0.6, -0.2, 0.3),
        UnitQuaternion::from_euler_angles(0.0, 0.0, 0.5),
    );
    let frames: HashMap<String, Isometry3<f64>> = [("UF2".to_string(), uf2)].into();
    let input = CorrectionInput {
        correction: &c,
        frames: &frames,
        robot: None,
    };
    let out = correct(&cart, Mode::Targets, input).unwrap();
    let q = parse_text("fanuc-ls", "robodk_path.ls", &out.files[0].bytes).unwrap();
    check_corrected(&p, &q, &uf2, fanuc_pose);
    // Frame mode: the LS file declares no frame; the refusal prints X..R for the pendant.
    let e = correct(&p, Mode::Frame, input).unwrap_err().to_string();
    assert!(e.contains("W = "), "{e}");
}

fn err(dialect: &str, text: &str) -> String {
    parse_text(dialect, "bad", text.as_bytes())
        .unwrap_err()
        .to_string()
}

#[test]
fn bad_rapid_names_line_and_column() {
    let head = "MODULE M\n  CONST robtarget p1:=[[1,2,3],[1,0,0,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];\n  PROC main()\n";
    let tail = "  ENDPROC\nENDMODULE\n";
    let e = err(
        "rapid",
        &format!("{head}    MoveL p2,v100,fine,tool0;\n{tail}"),
    );
    assert!(e.starts_with("bad:4:11:") && e.contains("'p2'"), "{e}");
    let e = err(
        "rapid",
        "MODULE M\n  CONST robtarget p1:=[[1,2.5.1,3],[1,0,0,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];\nENDMODULE\n",
    );
    assert!(e.starts_with("bad:2:27: malformed number"), "{e}");
    let e = err(
        "rapid",
        "MODULE M\n  CONST robtarget p1:=[[1,2,3],[1,0,0,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9];\nENDMODULE\n",
    );
    assert!(
        e.starts_with("bad:2:") && e.contains("unbalanced bracket"),
        "{e}"
    );
    let e = err(
        "rapid",
        "MODULE M\n  CONST robtarget p1:=[[1,2,3],[1,0,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];\nENDMODULE\n",
    );
    assert!(
        e.starts_with("bad:2:32:") && e.contains("quaternion"),
        "{e}"
    );
    let e = err(
        "rapid",
        &format!(
            "{head}    MoveL [[1,2,3],[1,0,0,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]],v100,fine,tool0\n{tail}"
        ),
    );
    assert!(e.starts_with("bad:4:") && e.contains("`;`"), "{e}");
    let e = err(
        "rapid",
        &format!("{head}    MoveAbsJ p1,v100,fine,tool0;\n{tail}"),
    );
    assert!(
        e.starts_with("bad:4:14:") && e.contains("jointtarget"),
        "{e}"
    );
}

#[test]
fn bad_fanuc_names_line_and_column() {
    let head = "/PROG T\n/ATTR\n/MN\n   1:J P[1] 100% FINE    ;\n   2:L P[2] 100mm/sec FINE    ;\n/POS\nP[1]{\n   GP1:\n\tUF : 0, UT : 1,\n\tJ1= 0.0 deg, J2= 0.0 deg, J3= 0.0 deg, J4= 0.0 deg, J5= -90.0 deg, J6= 0.0 deg\n};\n";
    let e = err("fanuc-ls", &format!("{head}/END\n"));
    assert!(e.starts_with("bad:5:8:") && e.contains("'P[2]'"), "{e}");
    let p2 = "P[2]{\n   GP1:\n\tUF : 0, UT : 1, CONFIG : 'N U T, 0, 0, 0',\n\tX = 1.0 mm, Y = 2.0.0 mm, Z = 3.0 mm,\n\tW = 0.0 deg, P = 0.0 deg, R = 0.0 deg\n};\n/END\n";
    let e = err("fanuc-ls", &format!("{head}{p2}"));
    assert!(e.starts_with("bad:15:18: malformed number"), "{e}");
    let p2 = "P[2]{\n   GP1:\n\tUF : 0, UT : 1, CONFIG : 'N U T, 0, 0, 0',\n\tX = 1.0 mm, Y = 2.0 mm, Z = 3.0 mm,\n\tW = 0.0 deg, P = 0.0 deg, R = 0.0 deg\n/END\n";
    let e = err("fanuc-ls", &format!("{head}{p2}"));
    assert!(e.starts_with("bad:") && e.contains("not closed"), "{e}");
    let e = err("fanuc-ls", "/PROG T\n/ATTR\n/END\n");
    assert!(e.starts_with("bad:1:1:") && e.contains("/MN"), "{e}");
}

// ---------------------------------------------------------------------------
// Random programs
// ---------------------------------------------------------------------------

fn num(v: f64, decimals: usize) -> String {
    format!("{v:.decimals$}")
}

prop_compose! {
    fn rapid_target()(x in -900.0..900.0f64, y in -900.0..900.0f64, z in -200.0..900.0f64,
                      axis in prop::array::uniform3(-1.0..1.0f64), angle in 0.0..3.1f64,
                      d in 0usize..7, cf in prop::array::uniform4(-3i32..4)) -> String {
        let a = Vector3::new(axis[0], axis[1], axis[2] + 1e-3);
        let q = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(a), angle);
        format!(
            "[[{},{},{}],[{},{},{},{}],[{},{},{},{}],[9E+09,9E9,9E+09,9E+09,9E+09,9E+09]]",
            num(x, d), num(y, d), num(z, d),
            num(q.w, 8), num(q.i, 8), num(q.j, 8), num(q.k, 8),
            cf[0], cf[1], cf[2], cf[3]
        )
    }
}

fn rapid_program(targets: &[String], moves: &[(u8, usize)], crlf: bool, comment: &str) -> String {
    let mut s = String::from("MODULE Rand\n");
    s.push_str(&format!("  ! {comment}\n"));
    s.push_str("  PERS wobjdata wob:=[FALSE,TRUE,\"\",[[400,-100,50],[0.9238795,0,0,0.3826834]],[[0,0,0],[1,0,0,0]]];\n");
    for (i, t) in targets.iter().enumerate() {
        s.push_str(&format!("  CONST robtarget t{i}:={t};\n"));
    }
    s.push_str("  PROC main()\n");
    for &(kind, i) in moves {
        let i = i % targets.len();
        let j = (i + 1) % targets.len();
        let line = match kind % 4 {
            0 => format!("    MoveJ t{i},v1000,z50,tool0\\WObj:=wob;"),
            1 => format!("    moveL T{i}, v200, fine, tool0 \\WObj:=wob;  ! to t{i}"),
            2 => format!("    MoveC t{i},t{j},v100\\T:=2,z10,tool0\\WObj:=wob;"),
            _ => format!("    MoveL {},v50,z1,tool0,\\WObj:=wob;", targets[i]),
        };
        s.push_str(&line);
        s.push('\n');
        if kind % 3 == 0 {
            s.push_str("    SetDO do1,1;\n    WaitTime 0.25;\n");
        }
    }
    s.push_str("  ENDPROC\nENDMODULE\n");
    if crlf { s.replace('\n', "\r\n") } else { s }
}

prop_compose! {
    fn fanuc_position()(x in -900.0..900.0f64, y in -900.0..900.0f64, z in -200.0..900.0f64,
                        w in -179.0..179.0f64, p in -89.0..89.0f64, r in -179.0..179.0f64,
                        d in 1usize..7, joint in prop::bool::weighted(0.2)) -> (bool, [f64; 6], usize) {
        (joint, [x, y, z, w, p, r], d)
    }
}

fn fanuc_program(
    positions: &[(bool, [f64; 6], usize)],
    moves: &[(u8, usize)],
    crlf: bool,
) -> String {
    let mut s = String::from(
        "/PROG  RAND\n/ATTR\nOWNER\t\t= MNEDITOR;\nCOMMENT\t\t= \"random\";\nDEFAULT_GROUP\t= 1,*,*,*,*;\n/MN\n   1:  UFRAME_NUM=1 ;\n   2:  UTOOL_NUM=1 ;\n",
    );
    for (n, &(kind, i)) in moves.iter().enumerate() {
        let n = n + 3;
        let i = i % positions.len() + 1;
        let j = i % positions.len() + 1;
        match kind % 4 {
            0 => s.push_str(&format!("{n:4}:J P[{i}] 50% FINE    ;\n")),
            1 => s.push_str(&format!("{n:4}:L P[{i}:seam] 250mm/sec CNT50    ;\n")),
            2 => s.push_str(&format!(
                "{n:4}:C P[{i}]    \n    :  P[{j}] 100mm/sec CNT20    ;\n"
            )),
            _ => s.push_str(&format!("{n:4}:  DO[2]=ON ;\n")),
        }
    }
    s.push_str("/POS\n");
    for (k, (joint, v, d)) in positions.iter().enumerate() {
        let d = *d;
        s.push_str(&format!("P[{}]{{\n   GP1:\n\tUF : 1, UT : 1,", k + 1));
        if *joint {
            s.push_str(&format!(
                "\t\n\tJ1= {} deg,\tJ2= {} deg,\tJ3= {} deg,\n\tJ4= {} deg,\tJ5= {} deg,\tJ6= {} deg\n}};\n",
                num(v[3], d), num(v[4] / 3.0, d), num(v[5] / 4.0, d), num(v[3] / 2.0, d), num(v[4], d), num(v[5], d)
            ));
        } else {
            s.push_str(&format!(
                "\t\tCONFIG : 'N U T, 0, 0, 0',\n\tX = {:>12} mm,\tY = {:>12} mm,\tZ = {:>12} mm,\n\tW = {:>12} deg,\tP = {:>12} deg,\tR = {:>12} deg\n}};\n",
                num(v[0], d), num(v[1], d), num(v[2], d), num(v[3], d), num(v[4], d), num(v[5], d)
            ));
        }
    }
    s.push_str("/END\n");
    if crlf { s.replace('\n', "\r\n") } else { s }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn random_rapid_programs_round_trip_and_correct(
        targets in prop::collection::vec(rapid_target(), 1..8),
        moves in prop::collection::vec((any::<u8>(), any::<usize>()), 1..16),
        crlf in any::<bool>(),
        comment in "[ -~]{0,30}",
    ) {
        let text = rapid_program(&targets, &moves, crlf, &comment);
        let p = parse_text("rapid", "rand.mod", text.as_bytes()).unwrap();
        prop_assert_eq!(p.motions.len(), moves.len());
        prop_assert_eq!(&apply_edits(&p, &[], &[]).unwrap()[0], text.as_bytes());
        for m in &p.motions {
            if let Target::Cartesian(t) = &m.target {
                for f in &t.fields {
                    prop_assert_eq!(f.value, span_text(&p, &f.span).parse::<f64>().unwrap());
                }
            }
        }
        let c = correction();
        let frames = HashMap::new();
        let input = CorrectionInput { correction: &c, frames: &frames, robot: None };
        let out = correct(&p, Mode::Targets, input).unwrap();
        let q = parse_text("rapid", "rand.mod", &out.files[0].bytes).unwrap();
        let u = rapid_pose(&p.frames[0].fields.iter().map(|f| f.value).collect::<Vec<_>>());
        check_corrected(&p, &q, &u, rapid_pose);
    }

    #[test]
    fn random_fanuc_programs_round_trip_and_correct(
        positions in prop::collection::vec(fanuc_position(), 1..8),
        moves in prop::collection::vec((any::<u8>(), any::<usize>()), 1..16),
        crlf in any::<bool>(),
    ) {
        let text = fanuc_program(&positions, &moves, crlf);
        let p = parse_text("fanuc-ls", "rand.ls", text.as_bytes()).unwrap();
        prop_assert_eq!(p.motions.len(), moves.iter().filter(|(k, _)| k % 4 != 3).count());
        prop_assert_eq!(&apply_edits(&p, &[], &[]).unwrap()[0], text.as_bytes());
        let uf1 = Isometry3::from_parts(
            Translation3::new(0.5, 0.1, -0.05),
            UnitQuaternion::from_euler_angles(0.1, -0.05, 1.2),
        );
        let frames: HashMap<String, Isometry3<f64>> = [("UF1".to_string(), uf1)].into();
        let c = correction();
        let cart = cartesian_only(&p);
        let input = CorrectionInput { correction: &c, frames: &frames, robot: None };
        let out = correct(&cart, Mode::Targets, input).unwrap();
        let q = parse_text("fanuc-ls", "rand.ls", &out.files[0].bytes).unwrap();
        check_corrected(&cart, &cartesian_only(&q), &uf1, fanuc_pose);
    }
}
