//! A RAPID motion whose work object is a routine parameter that the calls from `main` set to
//! different work objects: its frame per call, the verdict in each mode and scope, and the
//! frame the checked path takes it in. Corrected frames are checked against nalgebra
//! computations from the printed numbers.
#![allow(clippy::unwrap_used)]

use std::collections::HashMap;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use robocal_programs::{
    Corrected, CorrectionInput, CorrectionOptions, Mode, Program, ProgramError, Scope, SourceFile,
    Target, Verdict, base_path, correct_motions, parse_program,
};

/// `work` is called with wA and with wB; line 13 moves in whichever the call passes.
/// `wC` is used by one direct motion (line 10).
const PROGRAM: &str = "MODULE PC
  PERS tooldata tGun:=[TRUE,[[0,0,100],[1,0,0,0]],[1,[0,0,1],[1,0,0,0],0,0,0]];
  PERS wobjdata wA:=[FALSE,TRUE,\"\",[[400,-100,300],[1,0,0,0]],[[0,0,0],[1,0,0,0]]];
  PERS wobjdata wB:=[FALSE,TRUE,\"\",[[400,100,300],[0.7071068,0,0,0.7071068]],[[0,0,0],[1,0,0,0]]];
  PERS wobjdata wC:=[FALSE,TRUE,\"\",[[600,0,200],[1,0,0,0]],[[0,0,0],[1,0,0,0]]];
  CONST robtarget p1:=[[10,20,30],[0,0,1,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p2:=[[50,20,30],[0,0,1,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  PROC main()
    MoveL p1,v100,fine,tGun\\WObj:=wA;
    MoveL p1,v100,fine,tGun\\WObj:=wC;
    work wA;
    work wB;
  ENDPROC
  PROC work(PERS wobjdata wo)
    MoveL p2,v100,fine,tGun\\WObj:=wo;
  ENDPROC
ENDMODULE
";

const ROUTINE_LINE: usize = 15;

/// How far a rewritten frame may be from the corrected one: a micrometre a printed millimetre
/// component rounds to (three of them), and 0.001 deg for each of three angles.
const WRITTEN_TOL: (f64, f64) = (2e-6, 3.0 * 0.001 * std::f64::consts::PI / 180.0);

fn close(a: &Isometry3<f64>, b: &Isometry3<f64>) -> bool {
    (a.translation.vector - b.translation.vector).norm() < WRITTEN_TOL.0
        && a.rotation.angle_to(&b.rotation) < WRITTEN_TOL.1
}

fn parse(text: &str) -> Program {
    parse_program(
        "rapid",
        vec![SourceFile::new(
            if text.starts_with("MODULE TP") {
                "tp.mod"
            } else {
                "pc.mod"
            },
            text.as_bytes().to_vec(),
        )],
    )
    .unwrap()
}

/// 1 deg about z, 0.5 deg about x and a few millimetres.
fn c_rot() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.0042, -0.0031, 0.0017),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1f64.to_radians())
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.5f64.to_radians()),
    )
}

fn correct(
    p: &Program,
    mode: Mode,
    scope: Scope,
    wo: Option<&str>,
) -> Result<Corrected, ProgramError> {
    let frames = HashMap::new();
    let c = c_rot();
    let input = CorrectionInput {
        correction: &c,
        frames: &frames,
        robot: None,
    };
    let options = CorrectionOptions {
        scope,
        work_object: wo.map(str::to_string),
        ..CorrectionOptions::default()
    };
    correct_motions(p, mode, input, &options, &[])
}

fn at(out: &Corrected, line: usize) -> (Verdict, String) {
    let m = out.motions.iter().find(|m| m.line == line).unwrap();
    (m.verdict, m.reason.clone())
}

fn reparse(out: &Corrected) -> Program {
    parse(std::str::from_utf8(&out.files[0].bytes).unwrap())
}

/// The declared pose of frame `name`.
fn frame(p: &Program, name: &str) -> Isometry3<f64> {
    p.frames.iter().find(|f| f.name == name).unwrap().pose
}

fn line(text: &[u8], n: usize) -> String {
    String::from_utf8_lossy(text)
        .lines()
        .nth(n - 1)
        .unwrap()
        .to_string()
}

#[test]
fn the_reader_keeps_the_frame_of_each_call() {
    let p = parse(PROGRAM);
    let i = p
        .motions
        .iter()
        .position(|m| m.line == ROUTINE_LINE)
        .unwrap();
    let per_call = p.parameter_frames_of(i).unwrap();
    let names: Vec<(String, usize)> = per_call
        .calls
        .iter()
        .map(|c| (c.frame.as_ref().unwrap().name.clone(), c.line))
        .collect();
    assert_eq!(names, [("wA".to_string(), 11), ("wB".to_string(), 12)]);
    // Each call's frame points at its declaration.
    for c in &per_call.calls {
        let f = c.frame.as_ref().unwrap();
        assert_eq!(p.frames[f.decl.unwrap()].name, f.name);
    }
    assert!(p.motions[i].issues.contains(&per_call.issue));
    // The calls are followed, so they are not listed as passed over.
    assert!(
        p.not_understood
            .iter()
            .all(|n| n.line != 11 && n.line != 12),
        "{:?}",
        p.not_understood
    );
}

#[test]
fn frame_mode_corrects_each_call_through_its_own_frame() {
    let p = parse(PROGRAM);
    let out = correct(&p, Mode::Frame, Scope::WorkObject, Some("wA")).unwrap();
    let (v, why) = at(&out, ROUTINE_LINE);
    assert_eq!(v, Verdict::CorrectedThroughFrame, "{why}");
    assert!(why.contains("wA at pc.mod:11"), "{why}");
    assert!(
        why.contains("left as is in the calls with another frame (wB at pc.mod:12)"),
        "{why}"
    );
    assert_eq!(at(&out, 10).0, Verdict::LeftAsIs);
    // wA becomes C * wA; wB, wC and every motion line stay as they are.
    let q = reparse(&out);
    assert!(close(&frame(&q, "wA"), &(c_rot() * frame(&p, "wA"))));
    for (n, text) in String::from_utf8_lossy(&out.files[0].bytes)
        .lines()
        .enumerate()
    {
        if n + 1 != 3 {
            assert_eq!(text, PROGRAM.lines().nth(n).unwrap(), "line {}", n + 1);
        }
    }
    // With every motion in scope, each call's frame moves.
    let all = correct(&p, Mode::Frame, Scope::All, None).unwrap();
    assert_eq!(at(&all, ROUTINE_LINE).0, Verdict::CorrectedThroughFrame);
    let q = reparse(&all);
    for name in ["wA", "wB", "wC"] {
        let want = c_rot() * frame(&p, name);
        let got = frame(&q, name);
        assert!(close(&got, &want), "{name}: {got} against {want}");
    }
}

#[test]
fn targets_mode_does_not_correct_a_line_that_runs_in_two_frames() {
    let p = parse(PROGRAM);
    let out = correct(&p, Mode::Targets, Scope::WorkObject, Some("wA")).unwrap();
    let (v, why) = at(&out, ROUTINE_LINE);
    assert_eq!(v, Verdict::NotCorrected);
    assert!(why.contains("wA at pc.mod:11, wB at pc.mod:12"), "{why}");
    assert!(why.contains("frame mode corrects each call"), "{why}");
    // p2 (declared on line 7) stays as it is; p1 moves with the wA motion.
    assert_eq!(
        line(&out.files[0].bytes, 7),
        PROGRAM.lines().nth(6).unwrap()
    );
}

#[test]
fn a_routine_called_only_in_other_frames_is_left_as_is() {
    let p = parse(PROGRAM);
    for mode in [Mode::Targets, Mode::Frame] {
        let out = correct(&p, mode, Scope::WorkObject, Some("wC")).unwrap();
        let (v, why) = at(&out, ROUTINE_LINE);
        assert_eq!(v, Verdict::LeftAsIs, "{mode:?}: {why}");
        assert!(
            why.contains("other frame in every call (wA at pc.mod:11, wB at pc.mod:12"),
            "{why}"
        );
    }
    // A work object only the calls pass is still a frame the program uses.
    let out = correct(&p, Mode::Frame, Scope::WorkObject, Some("wB")).unwrap();
    assert_eq!(at(&out, ROUTINE_LINE).0, Verdict::CorrectedThroughFrame);
    assert_eq!(at(&out, 9).0, Verdict::LeftAsIs);
}

#[test]
fn a_run_time_value_of_a_passed_work_object_is_not_corrected_through_its_frame() {
    let text = PROGRAM.replace("    work wB;\n", "    work wB; wA.uframe.trans.x := 410;\n");
    let p = parse(&text);
    let out = correct(&p, Mode::Frame, Scope::WorkObject, Some("wA")).unwrap();
    let (v, why) = at(&out, ROUTINE_LINE);
    assert_eq!(v, Verdict::NotCorrected, "{why}");
    assert!(why.contains("assigned at run time"), "{why}");
}

#[test]
fn the_checked_path_takes_the_motion_in_the_frame_of_its_first_call() {
    let p = parse(PROGRAM);
    let (path, notes) = base_path(&p, &HashMap::new(), None).unwrap();
    let i = p
        .motions
        .iter()
        .position(|m| m.line == ROUTINE_LINE)
        .unwrap();
    let m = path.iter().find(|m| m.motion == i).unwrap();
    let Target::Cartesian(t) = &p.motions[i].target else {
        panic!("p2 is a Cartesian target")
    };
    let want = frame(&p, "wA") * t.pose;
    let got = m.pose.unwrap();
    assert!((got.translation.vector - want.translation.vector).norm() < 1e-12);
    let note = notes.iter().find(|n| n.line == ROUTINE_LINE).unwrap();
    assert!(
        note.message.contains("first call (wA at pc.mod:11)"),
        "{}",
        note.message
    );
    assert!(
        note.message.contains("wB at pc.mod:12 are not checked"),
        "{}",
        note.message
    );
}

/// `go` takes its target as a parameter: `go p1` twice, then `move2` with two targets.
const TARGET_PARAMS: &str = "MODULE TP
  PERS tooldata tGun:=[TRUE,[[0,0,100],[1,0,0,0]],[1,[0,0,1],[1,0,0,0],0,0,0]];
  PERS wobjdata wA:=[FALSE,TRUE,\"\",[[400,-100,300],[1,0,0,0]],[[0,0,0],[1,0,0,0]]];
  CONST robtarget p1:=[[10,20,30],[0,0,1,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p2:=[[50,20,30],[0,0,1,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p3:=[[90,20,30],[0,0,1,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  PROC main()
    go p1;
    go p1;
    move2 p2;
    move2 p3;
  ENDPROC
  PROC go(robtarget p)
    MoveL p,v100,fine,tGun\\WObj:=wA;
  ENDPROC
  PROC move2(robtarget q)
    MoveL q,v100,fine,tGun\\WObj:=wA;
  ENDPROC
ENDMODULE
";

#[test]
fn a_target_parameter_every_call_sets_alike_is_that_target() {
    let p = parse(TARGET_PARAMS);
    // `move2` is a routine of the program, called, though it is named like an instruction.
    let lines: Vec<(usize, Option<usize>)> =
        p.motions.iter().map(|m| (m.line, m.execution)).collect();
    assert_eq!(lines, [(14, Some(0)), (17, Some(1))]);
    let go = p.motions.iter().find(|m| m.line == 14).unwrap();
    assert_eq!(go.target_name(), "p1");
    assert!(go.issues.is_empty(), "{:?}", go.issues);
    let out = correct(&p, Mode::Targets, Scope::WorkObject, None).unwrap();
    let (v, why) = at(&out, 14);
    assert_eq!(v, Verdict::Corrected, "{why}");
    // p1 (line 4) is moved as seen in wA: uframe^-1 C uframe p1.
    let q = reparse(&out);
    let Target::Cartesian(before) = &go.target else {
        panic!("p1 is Cartesian")
    };
    let after = q.motions.iter().find(|m| m.line == 14).unwrap();
    let Target::Cartesian(after) = &after.target else {
        panic!("p1 is Cartesian")
    };
    let wa = frame(&p, "wA");
    assert!(close(
        &after.pose,
        &(wa.inverse() * c_rot() * wa * before.pose)
    ));
    // The routine called with two targets is not corrected and names both calls; p2 and p3
    // stay as declared.
    let (v, why) = at(&out, 17);
    assert_eq!(v, Verdict::NotCorrected);
    assert!(
        why.contains("the calls pass different targets (p2 at tp.mod:10, p3 at tp.mod:11)"),
        "{why}"
    );
    for n in [5, 6] {
        assert_eq!(
            line(&out.files[0].bytes, n),
            TARGET_PARAMS.lines().nth(n - 1).unwrap()
        );
    }
}
