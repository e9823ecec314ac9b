//! Yaskawa INFORM (`.JBI`): the public jobs in `fixtures/programs/inform/` read and written
//! back byte for byte, corrections checked against an independent nalgebra computation,
//! frame mode, pulse positions, `///RCONF`, the export, refusals with file:line, and random
//! jobs that must round-trip.
#![allow(clippy::unwrap_used)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use robocal_programs::{
    Configuration, CorrectionInput, Mode, MoveKind, Program, ProgramError, SourceFile, Target,
    apply_edits, base_path, correct, correct_with_reached, dialect_by_name, export, load_program,
    parse_program, select_dialect,
};

/// Three times the 0.001 deg a rewritten angle may differ from the corrected one.
const WRITTEN_ROTATION_TOL_RAD: f64 = 3.0 * 0.001 * std::f64::consts::PI / 180.0;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/programs")
        .join(name)
}

fn parse_text(name: &str, text: &[u8]) -> robocal_programs::Result<Program> {
    parse_program("inform", vec![SourceFile::new(name, text.to_vec())])
}

/// The public jobs that are read (HOME_TRACK.JBI is refused, see below).
const READ: [&str; 3] = [
    "inform/RDKWELD.JBI",
    "inform/DROP01.JBI",
    "inform/TEST1.JBI",
];

fn correction() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.0021, -0.0013, 0.0008),
        UnitQuaternion::from_euler_angles(0.002, -0.0015, 0.003),
    )
}

fn user2() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.9, -0.35, 0.12),
        UnitQuaternion::from_euler_angles(0.0, 0.0, 0.6),
    )
}

/// The pose of printed `X, Y, Z, Rx, Ry, Rz` (mm, deg), built here from three axis rotations
/// (`R = Rz Ry Rx`), independently of the library's pose conventions.
fn inform_pose(n: &[f64]) -> Isometry3<f64> {
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), n[5].to_radians())
        * Rotation3::from_axis_angle(&Vector3::y_axis(), n[4].to_radians())
        * Rotation3::from_axis_angle(&Vector3::x_axis(), n[3].to_radians());
    Isometry3::from_parts(
        Translation3::new(n[0] * 1e-3, n[1] * 1e-3, n[2] * 1e-3),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

fn values(t: &Target) -> Vec<f64> {
    match t {
        Target::Cartesian(c) => c.fields.iter().map(|f| f.value).collect(),
        _ => Vec::new(),
    }
}

fn pose_error(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    (
        (a.translation.vector - b.translation.vector).norm(),
        a.rotation.angle_to(&b.rotation),
    )
}

/// Every Cartesian target (and via) of `after`, in the base frame (`frames` by name, none =
/// base), equals `C * F * before`; returns how many were checked.
fn check_corrected(
    before: &Program,
    after: &Program,
    frames: &HashMap<String, Isometry3<f64>>,
) -> usize {
    let c = correction();
    let mut checked = 0;
    assert_eq!(before.motions.len(), after.motions.len());
    for (a, b) in before.motions.iter().zip(&after.motions) {
        let f = a
            .frame
            .as_ref()
            .map_or(Isometry3::identity(), |f| frames[&f.name]);
        let ta = std::iter::once(&a.target).chain(a.via.iter());
        let tb = std::iter::once(&b.target).chain(b.via.iter());
        for (x, y) in ta.zip(tb) {
            if let Target::Cartesian(_) = x {
                let (dt, dr) = pose_error(
                    &(f * inform_pose(&values(y))),
                    &(c * f * inform_pose(&values(x))),
                );
                // The written-number contract: each changed number within 0.001 mm / 0.001 deg
                // of the corrected value (the printed decimals kept where that holds), so the
                // rotation may differ by up to three such steps.
                assert!(
                    dt < 2e-6 && dr < WRITTEN_ROTATION_TOL_RAD,
                    "line {}: {dt} m, {dr} rad",
                    a.line
                );
                checked += 1;
            }
        }
    }
    checked
}

#[test]
fn every_public_job_round_trips_byte_identical() {
    for name in READ {
        let p = load_program(&fixture(name), None).unwrap();
        assert_eq!(p.dialect, "inform", "{name}");
        let out = apply_edits(&p, &[], &[]).unwrap();
        assert_eq!(out[0], std::fs::read(fixture(name)).unwrap(), "{name}");
    }
}

#[test]
fn the_dialect_is_chosen_by_extension_content_and_name() {
    let d = select_dialect(Path::new("WELD.JBI"), None, None).unwrap();
    assert_eq!(d.name(), "inform");
    let text = std::fs::read(fixture("inform/DROP01.JBI")).unwrap();
    let d = select_dialect(Path::new("job.txt"), None, Some(&text)).unwrap();
    assert_eq!(d.name(), "inform");
    for alias in ["yaskawa", "Motoman", "jbi", "inform"] {
        assert_eq!(dialect_by_name(alias).unwrap().name(), "inform", "{alias}");
    }
    // A Fanuc LS program is not taken for a job, nor a job for an LS program.
    let ls = std::fs::read(fixture("robodk_path.ls")).unwrap();
    assert!(!dialect_by_name("inform").unwrap().detect(&ls));
    assert!(!dialect_by_name("fanuc-ls").unwrap().detect(&text));
}

#[test]
fn a_post_processor_job_reads_positions_frames_tools_arcs_and_pulses() {
    let p = load_program(&fixture("inform/RDKWELD.JBI"), None).unwrap();
    let kinds: Vec<(MoveKind, usize)> = p.motions.iter().map(|m| (m.kind, m.line)).collect();
    assert_eq!(
        kinds,
        [
            (MoveKind::Joint, 31),
            (MoveKind::Linear, 32),
            (MoveKind::Linear, 33),
            (MoveKind::Linear, 36),
            (MoveKind::Circular, 38),
            (MoveKind::Linear, 41),
            (MoveKind::Joint, 42),
        ]
    );
    // The pulse position is not converted: no target in robot terms, listed by line.
    let Target::Unknown(text) = &p.motions[0].target else {
        panic!("{:?}", p.motions[0].target)
    };
    assert!(text.contains("pulse position"), "{text}");
    assert_eq!(
        p.not_understood.iter().map(|n| n.line).collect::<Vec<_>>(),
        [31]
    );
    // C00001 in user frame 2 with tool 1, X Y Z mm and Rx Ry Rz deg.
    let m = &p.motions[1];
    assert_eq!(m.frame.as_ref().unwrap().name, "USER2");
    assert_eq!(m.frame.as_ref().unwrap().decl, None);
    assert_eq!(m.tool.as_ref().unwrap().name, "TOOL1");
    let t = m.target.cartesian().unwrap();
    assert_eq!(t.name.as_deref(), Some("C00001"));
    assert_eq!(t.decl_line, 13);
    let (dt, dr) = pose_error(
        &t.pose,
        &inform_pose(&[120.0, -80.0, 150.0, 180.0, 0.0, 90.0]),
    );
    assert!(dt < 1e-12 && dr < 1e-12);
    // The arc: via C00004, end C00005; its start is reached linearly (C00003).
    let arc = &p.motions[4];
    assert_eq!(arc.via.as_ref().unwrap().cartesian().unwrap().decl_line, 16);
    assert_eq!(arc.target.cartesian().unwrap().decl_line, 17);
    // RCONF is shared configuration data, as printed at its line.
    let Configuration::Stated { text, span } = &t.config else {
        panic!("{:?}", t.config)
    };
    assert_eq!((text.as_str(), span.line()), ("0,0,0,0,0,0,0,0", 12));
    let c6 = p.motions[5].target.cartesian().unwrap();
    assert!(matches!(&c6.config, Configuration::Stated { span, .. } if span.line() == 18));
    // ///POSTYPE BASE: the robot base frame.
    assert!(p.motions[6].frame.is_none());
    // The speed is not read (V= is in mm/s or cm/min by a controller parameter).
    assert!(p.motions.iter().all(|m| m.speed_m_s.is_none()));
}

#[test]
fn jobs_from_other_tools_keep_their_station_axes_and_pass_the_rest_through() {
    // DROP01: Cartesian positions in user frame 1 moved together with a station axis.
    let p = load_program(&fixture("inform/DROP01.JBI"), None).unwrap();
    assert_eq!(p.motions.len(), 12);
    assert!(p.motions.iter().all(|m| m.kind == MoveKind::Linear
        && m.frame.as_ref().is_some_and(|f| f.name == "USER1")
        && matches!(m.target, Target::Cartesian(_))));
    assert_eq!(p.not_understood.len(), 12, "every line with EC is listed");
    // TEST1: a position variable, //ARGINFO, an incremental move: nothing modelled.
    let p = load_program(&fixture("inform/TEST1.JBI"), None).unwrap();
    assert!(p.motions.is_empty());
    assert_eq!(
        p.not_understood
            .iter()
            .map(|n| n.text.as_str())
            .collect::<Vec<_>>(),
        ["IMOV LP000 V=201.0"]
    );
}

#[test]
fn a_job_on_a_base_axis_is_refused_with_its_line() {
    let e = load_program(&fixture("inform/HOME_TRACK.JBI"), None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("HOME_TRACK.JBI:20:1: MOVJ with a base axis (`BC00000`)"),
        "{e}"
    );
}

fn frames_user(names: &[(&str, Isometry3<f64>)]) -> HashMap<String, Isometry3<f64>> {
    names.iter().map(|(n, f)| (n.to_string(), *f)).collect()
}

#[test]
fn targets_mode_matches_nalgebra_and_leaves_pulse_positions_with_a_note() {
    let p = load_program(&fixture("inform/RDKWELD.JBI"), None).unwrap();
    let c = correction();
    // Without the user frame the correction is refused, naming the frame and how to give it.
    let none = HashMap::new();
    let input = CorrectionInput {
        correction: &c,
        frames: &none,
        robot: None,
    };
    let e = correct(&p, Mode::Targets, input).unwrap_err().to_string();
    assert!(e.contains("RDKWELD.JBI:32:"), "{e}");
    assert!(e.contains("--frame USER2=frame.json"), "{e}");
    let frames = frames_user(&[("USER2", user2())]);
    let input = CorrectionInput {
        correction: &c,
        frames: &frames,
        robot: None,
    };
    let out = correct(&p, Mode::Targets, input).unwrap();
    assert_eq!(out.files[0].file_name, "RDKWELD.JBI");
    let q = parse_text("RDKWELD.JBI", &out.files[0].bytes).unwrap();
    assert_eq!(check_corrected(&p, &q, &frames), 7);
    assert_eq!(out.changed, 7);
    // Only the numbers of C00001..C00007 changed: every other line is as it was, CRLF kept.
    let before = std::fs::read(fixture("inform/RDKWELD.JBI")).unwrap();
    let (a, b) = (
        before.split(|c| *c == b'\n').collect::<Vec<_>>(),
        out.files[0]
            .bytes
            .split(|c| *c == b'\n')
            .collect::<Vec<_>>(),
    );
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        let line = i + 1;
        let position = (13..=17).contains(&line) || line == 19 || line == 21;
        assert_eq!(x == y, !position, "line {line}");
        assert!(y.ends_with(b"\r") || y.is_empty(), "line {line}");
    }
    // The pulse position is left as it is, with a note on its line; RCONF is kept.
    assert!(
        out.notes
            .iter()
            .any(|n| n.line == 31 && n.message.contains("pulse position")),
        "{:?}",
        out.notes
    );
    assert!(
        out.notes
            .iter()
            .any(|n| n.line == 13 && n.message.contains("configuration not re-checked")),
        "{:?}",
        out.notes
    );
}

#[test]
fn an_identity_correction_is_byte_identical() {
    for name in READ {
        let p = load_program(&fixture(name), None).unwrap();
        let id = Isometry3::identity();
        let frames = frames_user(&[("USER1", user2()), ("USER2", user2())]);
        let input = CorrectionInput {
            correction: &id,
            frames: &frames,
            robot: None,
        };
        let out = correct(&p, Mode::Targets, input).unwrap();
        assert_eq!(out.changed, 0, "{name}");
        assert_eq!(
            out.files[0].bytes,
            std::fs::read(fixture(name)).unwrap(),
            "{name}"
        );
    }
}

#[test]
fn frame_mode_is_refused_because_a_job_does_not_carry_its_user_frame() {
    let p = load_program(&fixture("inform/DROP01.JBI"), None).unwrap();
    let c = correction();
    let frames = frames_user(&[("USER1", user2())]);
    let input = CorrectionInput {
        correction: &c,
        frames: &frames,
        robot: None,
    };
    let e = correct(&p, Mode::Frame, input).unwrap_err();
    assert!(matches!(e, ProgramError::NoDeclaredFrame { .. }), "{e}");
    let text = e.to_string();
    assert!(text.contains("targets use USER1"), "{text}");
    // The corrected frame C * USER1 in the controller's notation, to set on the pendant.
    let want = robocal_programs::inform::inform_notation(&(c * user2()));
    assert!(text.contains(&want), "{text}\n{want}");
    assert!(want.starts_with("X ") && want.contains(" Rz "), "{want}");
}

#[test]
fn rconf_is_re_checked_against_the_reached_joints_and_never_rewritten() {
    let p = load_program(&fixture("inform/RDKWELD.JBI"), None).unwrap();
    let robot = robocal_kinematics::builtin("ur5e").unwrap();
    let c = correction();
    let frames = frames_user(&[("USER2", user2())]);
    let input = CorrectionInput {
        correction: &c,
        frames: &frames,
        robot: Some(&robot),
    };
    let deg = |v: [f64; 6]| Some(v.iter().map(|d| d.to_radians()).collect::<Vec<_>>());
    let mut reached = vec![None; p.motions.len()];
    // C00001 (line 13, RCONF R/T/S = 0,0,0) reached with R = 200 deg: disagrees.
    reached[1] = deg([10.0, -80.0, 90.0, 200.0, 90.0, 0.0]);
    // C00002 (line 14) reached with all three below 180 deg: agrees.
    reached[2] = deg([10.0, -80.0, 90.0, 20.0, 90.0, 0.0]);
    let out = correct_with_reached(&p, Mode::Targets, input, &reached).unwrap();
    let note = |line: usize| {
        out.notes
            .iter()
            .find(|n| n.line == line)
            .map(|n| n.message.clone())
            .unwrap_or_default()
    };
    assert!(note(13).contains("would be 1,0,0"), "{}", note(13));
    assert!(note(13).contains("R = 200.00"), "{}", note(13));
    assert!(note(14).contains("agree"), "{}", note(14));
    // Both RCONF lines are as printed.
    let text = String::from_utf8(out.files[0].bytes.clone()).unwrap();
    assert!(text.contains("///RCONF 0,0,0,0,0,0,0,0\r\n"));
    assert!(text.contains("///RCONF 0,0,0,1,0,0,0,0\r\n"));
}

#[test]
fn the_export_writes_a_job_that_reads_back_as_the_same_motions() {
    let p = load_program(&fixture("robodk_path.ls"), None).unwrap();
    let uf2 = user2();
    let frames = frames_user(&[("UF2", uf2)]);
    let (motions, _) = base_path(&p, &frames, None).unwrap();
    // P[1] is a joint target (J1..J6), which INFORM cannot state but in pulses; see below.
    let motions: Vec<_> = motions.into_iter().filter(|m| m.joints.is_none()).collect();
    assert_eq!(motions.len(), 4);
    let tool = Isometry3::translation(0.0, 0.0, 0.2);
    let e = export(
        dialect_by_name("yaskawa").unwrap(),
        &motions,
        Some(&tool),
        "robodk_path.ls",
    )
    .unwrap();
    assert!(e.text.starts_with("/JOB\n//NAME ROBOCAL\n"), "{}", e.text);
    assert!(e.text.contains("'not carried over: speeds"), "{}", e.text);
    assert!(
        e.text
            .contains("'set tool 1 to X 0.000 Y 0.000 Z\n'200.000 mm"),
        "{}",
        e.text
    );
    assert!(
        e.text
            .lines()
            .all(|l| !l.starts_with('\'') || l.len() <= 33)
    );
    let q = parse_text("x.JBI", e.text.as_bytes()).unwrap();
    assert!(q.not_understood.is_empty(), "{:?}", q.not_understood);
    let (back, _) = base_path(&q, &HashMap::new(), None).unwrap();
    // An arc comes back as a linear motion to its start (the previous end point) plus the arc.
    let mut k = 0;
    for m in &motions {
        if m.kind == MoveKind::Circular {
            let start = &back[k];
            assert_eq!(start.kind, MoveKind::Linear);
            let prev = motions[..]
                .iter()
                .take_while(|x| !std::ptr::eq(*x, m))
                .last()
                .unwrap();
            let (dt, dr) = pose_error(start.pose.as_ref().unwrap(), prev.pose.as_ref().unwrap());
            assert!(dt < 1e-6 && dr < 2e-6, "{dt} {dr}");
            k += 1;
        }
        let b = &back[k];
        assert_eq!(b.kind, m.kind);
        // Printed to 0.001 mm and 0.0001 deg.
        let (dt, dr) = pose_error(b.pose.as_ref().unwrap(), m.pose.as_ref().unwrap());
        assert!(dt < 1e-6 && dr < 4e-6, "line {}: {dt} {dr}", m.line);
        if let (Some(x), Some(y)) = (&b.via, &m.via) {
            let (dt, dr) = pose_error(x, y);
            assert!(dt < 1e-6 && dr < 4e-6);
        }
        k += 1;
    }
    assert_eq!(k, back.len());
    // A joint target cannot be exported (INFORM states joints in pulses).
    let (jm, _) = base_path(&p, &frames, None).unwrap();
    let err = export(
        dialect_by_name("inform").unwrap(),
        &jm,
        None,
        "robodk_path.ls",
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("robodk_path.ls:24"), "{err}");
    assert!(err.contains("encoder pulses"), "{err}");
}

fn err(text: &str) -> String {
    parse_text("bad.JBI", text.as_bytes())
        .unwrap_err()
        .to_string()
}

/// A job with `pos` lines in //POS and `inst` lines in //INST.
fn job(pos: &str, inst: &str) -> String {
    format!(
        "/JOB\n//NAME BAD\n//POS\n///NPOS 1,0,0,0,0,0\n{pos}//INST\n///ATTR SC,RW\nNOP\n{inst}END\n"
    )
}

const RECT: &str = "///TOOL 0\n///POSTYPE ROBOT\n///RECTAN\n";

#[test]
fn what_is_not_understood_in_a_position_is_refused_with_file_line_and_column() {
    let cases: [(String, &str); 14] = [
        (
            "//NAME X\n//INST\nEND\n".into(),
            "bad.JBI:1:1: an INFORM job starts with /JOB",
        ),
        (
            "/JOB\n//NAME X\n//POS\nNOP\n".into(),
            "bad.JBI:1:1: the job has no //INST",
        ),
        (
            job("///POSTYPE WORLD\n", ""),
            "bad.JBI:5:11: ///POSTYPE: unknown position type `WORLD`",
        ),
        (
            job("///TOOL 0\nC00000=1,2,3,4,5,6\n", ""),
            "bad.JBI:6:1: C00000 comes before ///PULSE or ///RECTAN",
        ),
        (
            job(&format!("{RECT}C00000=1,2,3,4,5\n"), ""),
            "bad.JBI:8:1: C00000 has 5 numbers; a Cartesian position has six",
        ),
        (
            job(&format!("{RECT}C00000=1,2,3,4,5,6,7\n"), ""),
            "the seventh (Re) of a seven-axis arm is not supported",
        ),
        (
            job(&format!("{RECT}C00000=1,2.5.1,3,4,5,6\n"), ""),
            "bad.JBI:8:13: malformed number",
        ),
        (
            job(
                "///TOOL 0\n///POSTYPE USER\n///RECTAN\nC00000=1,2,3,4,5,6\n",
                "",
            ),
            "bad.JBI:8:1: C00000 is in USER coordinates but no ///USER precedes it",
        ),
        (
            job("///POSTYPE TOOL\n///RECTAN\nC00000=1,2,3,4,5,6\n", ""),
            "bad.JBI:7:1: C00000: Cartesian data in TOOL coordinates is not supported",
        ),
        (
            job(
                &format!("{RECT}C00000=1,2,3,4,5,6\nC00000=1,2,3,4,5,6\n"),
                "",
            ),
            "bad.JBI:9:1: C00000 is defined twice",
        ),
        (
            job(&format!("{RECT}///FRAME 3\n"), ""),
            "bad.JBI:8:1: unknown pseudo instruction `///FRAME` in //POS",
        ),
        (
            job(
                &format!("{RECT}C00000=1,2,3,4,5,6\n"),
                "MOVL C00001 V=10.0\n",
            ),
            "bad.JBI:12:6: target 'C00001' is used but not declared",
        ),
        (
            job(
                &format!("{RECT}C00000=1,2,3,4,5,6\nC00001=1,2,3,4,5,6\n"),
                "MOVC C00000 V=10.0\nMOVC C00001 V=10.0\nMOVL C00000 V=10.0\n",
            ),
            "bad.JBI:13:1: a run of 2 MOVC lines; only single arcs of three",
        ),
        (
            job(
                "///TOOL 0\n///POSTYPE PULSE\n///PULSE\nC00000=1,2,3,4,5,6\n",
                "MOVC C00000 V=1\nMOVC C00000 V=1\nMOVC C00000 V=1\n",
            ),
            "bad.JBI:12:1: an arc (MOVC) through a point that is not a Cartesian position",
        ),
    ];
    for (text, want) in &cases {
        let e = err(text);
        assert!(e.contains(want), "{e}\nwanted: {want}\n{text}");
    }
    // BASE coordinates of a job with base-axis positions.
    let t = "/JOB\n//NAME B\n//POS\n///NPOS 1,1,0,0,0,0\n///TOOL 0\n///POSTYPE BASE\n///RECTAN\n\
             C00000=1,2,3,4,5,6\nBC00000=5\n//INST\nNOP\nEND\n";
    assert!(err(t).contains("bad.JBI:8:1: C00000 is in BASE coordinates of a job with base-axis"));
}

fn num(v: f64, decimals: usize) -> String {
    format!("{v:.decimals$}")
}

prop_compose! {
    fn position()(x in -900.0..900.0f64, y in -900.0..900.0f64, z in -200.0..900.0f64,
                  rx in -179.0..179.0f64, ry in -85.0..85.0f64, rz in -179.0..179.0f64,
                  d in 2usize..5) -> String {
        format!("{},{},{},{},{},{}", num(x, 3), num(y, 3), num(z, 3), num(rx, d), num(ry, d), num(rz, d))
    }
}

/// A job with the `positions` in user frame 1 and one motion per `moves` entry (kind by the
/// first number, position by the second), with passed-through lines between.
fn random_job(positions: &[String], moves: &[(u8, usize)], crlf: bool, comment: &str) -> String {
    let mut s = format!(
        "/JOB\n//NAME RAND\n//POS\n///NPOS {},0,0,0,0,0\n///USER 1\n///TOOL 3\n///POSTYPE USER\n\
         ///RECTAN\n///RCONF 1,0,0,0,0,0,0,0\n",
        positions.len()
    );
    for (i, p) in positions.iter().enumerate() {
        s.push_str(&format!("C{i:05}={p}\n"));
    }
    s.push_str("//INST\n///DATE 2026/01/01 00:00\n///ATTR SC,RW\n///GROUP1 RB1\nNOP\n");
    s.push_str(&format!("'{comment}\n"));
    for (k, (kind, pick)) in moves.iter().enumerate() {
        let n = pick % positions.len();
        match kind % 3 {
            0 => s.push_str(&format!("MOVJ C{n:05} VJ=25.00\n")),
            1 => s.push_str(&format!("MOVL C{n:05} V=100.0 PL=2\n")),
            _ => s.push_str(&format!("DOUT OT#({k}) ON\nMOVL C{n:05} V=12.5\n")),
        }
    }
    s.push_str("END\n");
    if crlf { s.replace('\n', "\r\n") } else { s }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn random_jobs_round_trip_and_correct(
        positions in prop::collection::vec(position(), 1..8),
        moves in prop::collection::vec((any::<u8>(), any::<usize>()), 1..16),
        crlf in any::<bool>(),
        comment in "[ -~]{0,30}",
    ) {
        let text = random_job(&positions, &moves, crlf, &comment);
        let p = parse_text("RAND.JBI", text.as_bytes()).unwrap();
        prop_assert_eq!(p.motions.len(), moves.len());
        prop_assert_eq!(&apply_edits(&p, &[], &[]).unwrap()[0], text.as_bytes());
        let frames = frames_user(&[("USER1", user2())]);
        let c = correction();
        let input = CorrectionInput { correction: &c, frames: &frames, robot: None };
        let out = correct(&p, Mode::Targets, input).unwrap();
        let q = parse_text("RAND.JBI", &out.files[0].bytes).unwrap();
        prop_assert_eq!(check_corrected(&p, &q, &frames), moves.len());
    }
}

/// The report's table of the corrected frame comes from the dialects: one row per dialect,
/// each text checked against the pose's independent parameters.
#[test]
fn every_dialect_gives_its_notation_for_the_report() {
    let pose = Isometry3::from_parts(
        Translation3::new(0.5, -0.25, 0.125),
        UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3),
    );
    let rows = robocal_programs::notations(&pose);
    let names: Vec<&str> = rows.iter().map(|r| r.controller).collect();
    assert_eq!(
        names,
        [
            "Universal Robots (feature / pose)",
            "KUKA (BASE_DATA frame)",
            "ABB (wobjdata uframe)",
            "Fanuc (user frame)",
            "Yaskawa (user frame)"
        ]
    );
    assert!(rows.iter().all(|r| !r.units.is_empty()));
    let rv = pose.rotation.scaled_axis();
    assert!(
        rows[0].text.contains(&format!("{:.6}", rv.x)),
        "{}",
        rows[0].text
    );
    // Roll 0.1, pitch -0.2, yaw 0.3 rad: KUKA A = yaw, B = pitch, C = roll.
    let kuka = &rows[1].text;
    assert!(kuka.contains("A 17.1887, B -11.4592, C 5.7296"), "{kuka}");
    let q = pose.rotation.quaternion();
    assert!(
        rows[2].text.starts_with("[[500.000,-250.000,125.000],["),
        "{}",
        rows[2].text
    );
    assert!(
        rows[2].text.contains(&format!("{:.8}", q.w.abs())),
        "{}",
        rows[2].text
    );
    assert!(
        rows[3]
            .text
            .contains("W = 5.72958 deg, P = -11.45916 deg, R = 17.18873 deg")
    );
    assert_eq!(
        rows[4].text,
        "X 500.000 mm, Y -250.000 mm, Z 125.000 mm, Rx 5.7296 deg, Ry -11.4592 deg, Rz 17.1887 deg"
    );
}
