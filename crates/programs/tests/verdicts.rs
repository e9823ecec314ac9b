//! One verdict per motion, the correction's scope, and the constructs that must never be
//! corrected silently. Corrected poses are checked against nalgebra computations from the
//! printed numbers.
#![allow(clippy::unwrap_used)]

use std::collections::HashMap;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use robocal_programs::{
    Corrected, CorrectionInput, CorrectionOptions, FrameSource, GivenPose, Mode, MotionForm,
    Program, ProgramError, Scope, SourceFile, Target, Verdict, check_given_poses, correct_motions,
    parse_program,
};

/// A correction with a rotation of 1 deg about z and 0.5 deg about x: a shift left unrotated
/// by it shows.
/// How far a rewritten pose may be from the corrected one: each angle is written with its
/// printed decimals unless that is more than 0.001 deg off, so three angles within 3 * 0.001 deg.
const WRITTEN_ROTATION_TOL_RAD: f64 = 3.0 * 0.001 * std::f64::consts::PI / 180.0;

fn c_rot() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.0042, -0.0031, 0.0017),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1f64.to_radians())
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.5f64.to_radians()),
    )
}

/// A pure translation.
fn c_shift() -> Isometry3<f64> {
    Isometry3::translation(0.0042, -0.0031, 0.0017)
}

fn parse(dialect: &str, name: &str, text: &str) -> Program {
    parse_program(
        dialect,
        vec![SourceFile::new(name, text.as_bytes().to_vec())],
    )
    .unwrap()
}

fn run_opts(
    p: &Program,
    mode: Mode,
    c: &Isometry3<f64>,
    options: &CorrectionOptions,
    robot: Option<&robocal_kinematics::Robot>,
) -> Result<Corrected, ProgramError> {
    let frames = HashMap::new();
    let input = CorrectionInput {
        correction: c,
        frames: &frames,
        robot,
    };
    correct_motions(p, mode, input, options, &[])
}

fn run(p: &Program, mode: Mode, c: &Isometry3<f64>) -> Corrected {
    run_opts(p, mode, c, &CorrectionOptions::default(), None).unwrap()
}

fn reparse(p: &Program, out: &Corrected) -> Program {
    let files = p
        .files
        .iter()
        .zip(&out.files)
        .map(|(f, o)| SourceFile::new(f.name.clone(), o.bytes.clone()))
        .collect();
    parse_program(p.dialect.name(), files).unwrap()
}

/// The verdict and reason of the motion on `line`.
fn at(out: &Corrected, line: usize) -> (Verdict, String) {
    let m = out
        .motions
        .iter()
        .find(|m| m.line == line)
        .unwrap_or_else(|| panic!("no motion on line {line}: {:#?}", out.motions));
    (m.verdict, m.reason.clone())
}

fn text_of(out: &Corrected) -> String {
    String::from_utf8(out.files[0].bytes.clone()).unwrap()
}

fn line_of(text: &str, line: usize) -> &str {
    text.lines().nth(line - 1).unwrap()
}

fn printed(t: &Target) -> Vec<f64> {
    match t {
        Target::Cartesian(c) => c.fields.iter().map(|f| f.value).collect(),
        Target::Joints(j) => j.fields.iter().map(|f| f.value).collect(),
        Target::Unknown(_) => Vec::new(),
    }
}

fn close(a: &Isometry3<f64>, b: &Isometry3<f64>, tol_m: f64, tol_rad: f64) -> bool {
    (a.translation.vector - b.translation.vector).norm() < tol_m
        && a.rotation.angle_to(&b.rotation) < tol_rad
}

/// UR numbers: metres and a rotation vector.
fn ur(v: &[f64]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(v[0], v[1], v[2]),
        UnitQuaternion::from_scaled_axis(Vector3::new(v[3], v[4], v[5])),
    )
}

/// RAPID numbers: mm and a w, x, y, z quaternion.
fn abb(v: &[f64]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(v[0] / 1000.0, v[1] / 1000.0, v[2] / 1000.0),
        UnitQuaternion::from_quaternion(Quaternion::new(v[3], v[4], v[5], v[6])),
    )
}

/// KUKA numbers: mm, Rz(A) Ry(B) Rx(C) in degrees.
fn kuka(v: &[f64]) -> Isometry3<f64> {
    let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), v[3].to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), v[4].to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), v[5].to_radians());
    Isometry3::from_parts(
        Translation3::new(v[0] / 1000.0, v[1] / 1000.0, v[2] / 1000.0),
        r,
    )
}

/// The corrected target of motion `i` equals `F^-1 C F p`, from the printed numbers.
fn check_moved(
    before: &Program,
    after: &Program,
    i: usize,
    f: &Isometry3<f64>,
    c: &Isometry3<f64>,
    pose: fn(&[f64]) -> Isometry3<f64>,
) {
    let want = f.inverse() * c * f * pose(&printed(&before.motions[i].target));
    let got = pose(&printed(&after.motions[i].target));
    assert!(
        close(&want, &got, 2e-6, WRITTEN_ROTATION_TOL_RAD),
        "motion {i} (line {})",
        before.motions[i].line
    );
}

const UR_TWO_FRAMES: &str = "def glue():
  set_tcp(p[0.0, 0.0, 0.1465, 0.0, 0.0, 0.0])
  global Plane_1=p[0.41235,-0.10562,0.02250,0.0,0.0,1.5708]
  global home_q=[0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]
  movej(home_q, a=1.4, v=1.05)
  movel(pose_trans(Plane_1, p[0.05, 0.05, 0.002, 3.141593, 0.0, 0.0]), a=1.2, v=0.25)
  movej([0.1, -1.4, 1.2, -1.37, -1.5708, 0.1], a=1.4, v=1.05)
  movel(pose_trans(Plane_1, p[0.25, 0.05, 0.002, 3.141593, 0.0, 0.0]), a=1.2, v=0.05)
  movel(p[0.300000, -0.200000, 0.250000, 2.221441, -2.221441, 0.000000], a=1.2, v=0.25)
  movej(home_q, a=1.4, v=1.05)
end
";

#[test]
fn the_default_scope_moves_only_the_work_object_and_leaves_homes_and_other_frames() {
    let p = parse("urscript", "glue.script", UR_TWO_FRAMES);
    let c = c_rot();
    let robot = robocal_kinematics::builtin("ur5e").unwrap();
    let out = run_opts(
        &p,
        Mode::Targets,
        &c,
        &CorrectionOptions::default(),
        Some(&robot),
    )
    .unwrap();
    assert_eq!(out.work_object.as_deref(), Some("Plane_1"));
    assert_eq!(out.motions.len(), p.motions.len());
    assert_eq!(at(&out, 5).0, Verdict::LeftAsIs);
    assert!(
        at(&out, 5).1.contains("joint target outside"),
        "{:?}",
        at(&out, 5)
    );
    assert_eq!(at(&out, 6).0, Verdict::Corrected);
    // A joint target between two motions of the work object is in scope: re-solved.
    assert_eq!(at(&out, 7).0, Verdict::Corrected);
    assert_eq!(at(&out, 8).0, Verdict::Corrected);
    assert_eq!(at(&out, 9).0, Verdict::LeftAsIs);
    assert!(
        at(&out, 9).1.contains("other frame (base"),
        "{:?}",
        at(&out, 9)
    );
    assert_eq!(at(&out, 10).0, Verdict::LeftAsIs);
    assert!(out.fully_corrected());
    let text = text_of(&out);
    // Out of scope: byte-identical (line 4 declares the home, line 9 the other-frame target).
    for l in [1, 2, 3, 4, 5, 9, 10, 11] {
        assert_eq!(line_of(&text, l), line_of(UR_TWO_FRAMES, l), "line {l}");
    }
    assert_ne!(line_of(&text, 7), line_of(UR_TWO_FRAMES, 7));
    let q = reparse(&p, &out);
    // Plane_1 from its printed numbers.
    let plane: Vec<f64> = p.frames[0].fields.iter().map(|f| f.value).collect();
    assert_eq!(plane[0], 0.41235);
    let f = ur(&plane);
    check_moved(&p, &q, 1, &f, &c, ur);
    check_moved(&p, &q, 3, &f, &c, ur);
    // The verdict list names line, file, target and frame.
    let m = &out.motions[1];
    assert_eq!(
        (m.file.as_str(), m.frame.as_str()),
        ("glue.script", "Plane_1")
    );
    assert_eq!(m.kind, "linear");
    assert_eq!(out.motions[0].name, "home_q");
    let json = serde_json::to_value(&out.motions).unwrap();
    assert_eq!(json[0]["verdict"], "left_as_is");
    assert_eq!(json[1]["verdict"], "corrected");
}

#[test]
fn scope_all_moves_every_motion_and_a_named_work_object_is_used() {
    let p = parse("urscript", "glue.script", UR_TWO_FRAMES);
    let c = c_rot();
    let all = CorrectionOptions {
        scope: Scope::All,
        work_object: None,
        prefer_given: false,
    };
    // No robot: the joint targets are not corrected, said per motion.
    let out = run_opts(&p, Mode::Targets, &c, &all, None).unwrap();
    assert_eq!(at(&out, 5).0, Verdict::NotCorrected);
    assert!(at(&out, 5).1.contains("needs the robot"));
    assert_eq!(at(&out, 9).0, Verdict::Corrected);
    assert!(!out.fully_corrected());
    let q = reparse(&p, &out);
    check_moved(&p, &q, 4, &Isometry3::identity(), &c, ur);
    // The robot base named as the work object: only line 9 moves.
    let base = CorrectionOptions {
        scope: Scope::WorkObject,
        work_object: Some("base".into()),
        prefer_given: false,
    };
    let out = run_opts(&p, Mode::Targets, &c, &base, None).unwrap();
    assert_eq!(at(&out, 9).0, Verdict::Corrected);
    assert_eq!(at(&out, 6).0, Verdict::LeftAsIs);
    let nothing = CorrectionOptions {
        scope: Scope::WorkObject,
        work_object: Some("Table".into()),
        prefer_given: false,
    };
    let e = run_opts(&p, Mode::Targets, &c, &nothing, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("'Table'") && e.contains("Plane_1, base"), "{e}");
    assert_eq!("all".parse::<Scope>().unwrap(), Scope::All);
    assert!("some".parse::<Scope>().is_err());
}

#[test]
fn several_frames_need_the_work_object_named() {
    let text = "def two():
  global A=p[0.4,0,0,0,0,0]
  global B=p[0,0.4,0,0,0,0]
  movel(pose_trans(A, p[0.1,0,0,3.14,0,0]), v=0.1)
  movel(pose_trans(B, p[0.1,0,0,3.14,0,0]), v=0.1)
end
";
    let p = parse("urscript", "two.script", text);
    let e = run_opts(
        &p,
        Mode::Targets,
        &c_rot(),
        &CorrectionOptions::default(),
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("several frames (A, B)") && e.contains("--work-object"),
        "{e}"
    );
    let b = CorrectionOptions {
        scope: Scope::WorkObject,
        work_object: Some("b".into()),
        prefer_given: false,
    };
    let out = run_opts(&p, Mode::Targets, &c_rot(), &b, None).unwrap();
    assert_eq!(at(&out, 4).0, Verdict::LeftAsIs);
    assert_eq!(at(&out, 5).0, Verdict::Corrected);
}

#[test]
fn a_joint_target_that_cannot_be_re_solved_is_a_verdict_not_a_refusal() {
    let text = "def far():
  movel(p[0.4, 0.1, 0.3, 3.14159, 0, 0], v=0.1)
  movej([0.0, -1.5708, 0.0, -1.5708, 0.0, 0.0], a=1.4, v=1.05)
  movel(p[0.4, 0.2, 0.3, 3.14159, 0, 0], v=0.1)
end
";
    let p = parse("urscript", "far.script", text);
    // Two metres up: the stretched-out joint target cannot be reached any more.
    let c = Isometry3::translation(0.0, 0.0, 2.0);
    let robot = robocal_kinematics::builtin("ur5e").unwrap();
    let out = run_opts(
        &p,
        Mode::Targets,
        &c,
        &CorrectionOptions::default(),
        Some(&robot),
    )
    .unwrap();
    let (v, why) = at(&out, 3);
    assert_eq!(v, Verdict::NotCorrected);
    assert!(why.contains("cannot be solved"), "{why}");
    assert_eq!(line_of(&text_of(&out), 3), line_of(text, 3));
    assert_eq!(at(&out, 2).0, Verdict::Corrected);
    assert_eq!(at(&out, 4).0, Verdict::Corrected);
}

const RAPID_HEAD: &str = "MODULE M
  PERS tooldata rdkTool:=[TRUE,[[0,0,150],[1,0,0,0]],[2,[0,0,50],[1,0,0,0],0,0,0]];
  PERS wobjdata rdkWObj:=[FALSE,TRUE,\"\",[[0,0,0],[1,0,0,0]],[[0,0,0],[1,0,0,0]]];
  CONST robtarget p10:=[[100,50,20],[0,0,1,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p20:=[[200,50,20],[0,0,1,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST jointtarget jHome:=[[0,0,0,0,30,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
";

fn rapid(body: &str) -> String {
    format!("{RAPID_HEAD}{body}ENDMODULE\n")
}

#[test]
fn rapid_uframe_assigned_at_the_start_of_main_is_the_frame() {
    // The body starts on line 7.
    let text = rapid(
        "  PROC main()
    rdkWObj.uframe:=[[500,-100,200],[0.9961947,0,0,0.0871557]];
    MoveAbsJ jHome,v1000,z50,rdkTool;
    MoveL p10,v100,fine,rdkTool\\WObj:=rdkWObj;
    MoveL p20,v100,fine,rdkTool\\WObj:=rdkWObj;
    MoveAbsJ jHome,v1000,z50,rdkTool;
  ENDPROC
",
    );
    let p = parse("rapid", "m.mod", &text);
    assert_eq!(p.motions[1].frame_source, FrameSource::Assigned);
    let c = c_rot();
    let out = run(&p, Mode::Targets, &c);
    assert_eq!(at(&out, 9).0, Verdict::LeftAsIs);
    assert_eq!(at(&out, 10).0, Verdict::Corrected);
    assert_eq!(at(&out, 11).0, Verdict::Corrected);
    assert_eq!(at(&out, 12).0, Verdict::LeftAsIs);
    let q = reparse(&p, &out);
    let f = abb(&[500.0, -100.0, 200.0, 0.9961947, 0.0, 0.0, 0.0871557]);
    check_moved(&p, &q, 1, &f, &c, abb);
    check_moved(&p, &q, 2, &f, &c, abb);
    assert_eq!(out.motions[1].frame_source, "assigned");
    // Frame mode rewrites the assignment, not the declaration the program overrides.
    let out = run(&p, Mode::Frame, &c);
    assert_eq!(at(&out, 10).0, Verdict::CorrectedThroughFrame);
    let new = text_of(&out);
    assert_eq!(line_of(&new, 3), line_of(&text, 3));
    assert_ne!(line_of(&new, 8), line_of(&text, 8));
    let q = reparse(&p, &out);
    let d = q.motions[1].frame.as_ref().unwrap().decl.unwrap();
    assert!(close(&(c * f), &q.frames[d].pose, 2e-6, 2e-6));
}

#[test]
fn rapid_uframe_assigned_in_a_branch_or_a_component_assignment_is_not_corrected() {
    let text = rapid(
        "  PROC main()
    IF diPart=1 THEN
      rdkWObj.uframe:=[[500,-100,200],[1,0,0,0]];
    ENDIF
    MoveL p10,v100,fine,rdkTool\\WObj:=rdkWObj;
    p20.trans.z:=p20.trans.z+5;
    MoveL p20,v100,fine,rdkTool\\WObj:=rdkWObj;
  ENDPROC
",
    );
    let p = parse("rapid", "m.mod", &text);
    let out = run(&p, Mode::Targets, &c_rot());
    let (v, why) = at(&out, 11);
    assert_eq!(v, Verdict::NotCorrected);
    assert!(why.contains("assigned at run time at m.mod:9"), "{why}");
    let (v, why) = at(&out, 13);
    assert_eq!(v, Verdict::NotCorrected);
    assert!(why.contains("p20") && why.contains("m.mod:12"), "{why}");
    // Nothing changed: both motions not corrected.
    assert_eq!(text_of(&out), text);
    assert_eq!(out.not_corrected().count(), 2);
}

#[test]
fn rapid_offs_is_exact_for_a_shift_and_flagged_for_a_rotation_reltool_is_exact() {
    let text = rapid(
        "  PROC main()
    MoveL Offs(p10,0,0,50),v100,z10,rdkTool\\WObj:=rdkWObj;
    MoveL RelTool(p20,0,0,-30\\Rz:=45),v100,z10,rdkTool\\WObj:=rdkWObj;
  ENDPROC
",
    );
    let p = parse("rapid", "m.mod", &text);
    assert_eq!(p.motions[0].form, MotionForm::Offset);
    // A rotating correction would leave the 50 mm offset unturned: not corrected, by how
    // much it would miss (50 mm * angle).
    let c = c_rot();
    let out = run(&p, Mode::Targets, &c);
    let (v, why) = at(&out, 8);
    assert_eq!(v, Verdict::NotCorrected);
    let rot = c.rotation * Vector3::new(0.0, 0.0, 0.05) - Vector3::new(0.0, 0.0, 0.05);
    assert!(
        why.contains(&format!("by {:.3} mm", rot.norm() * 1e3)),
        "{why}"
    );
    assert_eq!(line_of(&text_of(&out), 4), line_of(&text, 4));
    // RelTool's displacement is in the tool frame: exact.
    assert_eq!(at(&out, 9).0, Verdict::Corrected);
    let q = reparse(&p, &out);
    check_moved(&p, &q, 1, &Isometry3::identity(), &c, abb);
    // A pure shift keeps the offset right.
    let out = run(&p, Mode::Targets, &c_shift());
    assert_eq!(at(&out, 8).0, Verdict::Corrected);
    let q = reparse(&p, &out);
    check_moved(&p, &q, 0, &Isometry3::identity(), &c_shift(), abb);
    // Correcting the frame keeps an offset in the frame's axes right.
    let out = run(&p, Mode::Frame, &c);
    assert_eq!(at(&out, 8).0, Verdict::CorrectedThroughFrame);
    assert_eq!(at(&out, 9).0, Verdict::CorrectedThroughFrame);
}

#[test]
fn rapid_triggered_search_and_arc_motions_are_listed_and_corrected() {
    let text = rapid(
        "  VAR robtarget pFound;
  PROC main()
    TriggL p10,v100,trigg1,z10,rdkTool\\WObj:=rdkWObj;
    SearchL\\Stop,diSensor,pFound,p20,v50,rdkTool\\WObj:=rdkWObj;
    ArcLStart p10,v100,seam1,weld1,fine,rdkTool\\WObj:=rdkWObj;
    ArcLEnd p20,v100,seam1,weld1,fine,rdkTool\\WObj:=rdkWObj;
    MoveL Offs(pFound,0,0,10),v100,z10,rdkTool\\WObj:=rdkWObj;
  ENDPROC
",
    );
    let p = parse("rapid", "m.mod", &text);
    let kinds: Vec<&str> = p.motions.iter().map(|m| m.kind_label()).collect();
    assert_eq!(
        kinds,
        ["triggered", "search", "process", "process", "linear"]
    );
    let c = c_rot();
    let out = run(&p, Mode::Targets, &c);
    for l in [9, 10, 11, 12] {
        assert_eq!(at(&out, l).0, Verdict::Corrected, "line {l}");
    }
    // The point the search finds is written at run time: not stated.
    let (v, why) = at(&out, 13);
    assert_eq!(v, Verdict::NotCorrected);
    assert!(why.contains("not stated"), "{why}");
    let q = reparse(&p, &out);
    for i in 0..4 {
        check_moved(&p, &q, i, &Isometry3::identity(), &c, abb);
    }
    assert!(
        p.motions[2]
            .tool
            .as_ref()
            .is_some_and(|t| t.name == "rdkTool")
    );
}

#[test]
fn rapid_routine_parameters_and_displacement_are_verdicts_not_refusals() {
    let text = rapid(
        "  PROC main()
    path rdkWObj, p10; path wobj0, p20;
  ENDPROC
  PROC path(PERS wobjdata w, robtarget p)
    MoveL p,v100,fine,rdkTool\\WObj:=w;
    MoveL p20,v100,fine,rdkTool\\WObj:=w;
    PDispOn \\ExeP:=p10, p20, rdkTool\\WObj:=rdkWObj;
    MoveL p20,v100,fine,rdkTool\\WObj:=rdkWObj;
    PDispOff;
    MoveL p10,v100,fine,rdkTool\\WObj:=rdkWObj;
  ENDPROC
",
    );
    let p = parse("rapid", "m.mod", &text);
    let out = run(&p, Mode::Targets, &c_rot());
    let (v, why) = at(&out, 11);
    assert_eq!(v, Verdict::NotCorrected);
    assert!(why.contains("parameter"), "{why}");
    let (v, why) = at(&out, 12);
    assert_eq!(v, Verdict::NotCorrected);
    assert!(
        why.contains("'w' is a routine parameter and the calls pass different frames"),
        "{why}"
    );
    let (v, why) = at(&out, 14);
    assert_eq!(v, Verdict::NotCorrected);
    assert!(why.contains("PDispOn at line 13"), "{why}");
    assert_eq!(at(&out, 16).0, Verdict::Corrected);
    // Only p10 (line 16) is rewritten; p20 stays as declared.
    let new = text_of(&out);
    assert_eq!(line_of(&new, 5), line_of(&text, 5));
    assert_ne!(line_of(&new, 4), line_of(&text, 4));
}

#[test]
fn a_not_corrected_motion_sharing_a_named_target_says_it_moves() {
    let text = rapid(
        "  PROC main()
    MoveL p10,v100,fine,rdkTool\\WObj:=rdkWObj;
    MoveL p10,v100,fine,rdkTool;
  ENDPROC
",
    );
    let p = parse("rapid", "m.mod", &text);
    let o = CorrectionOptions {
        scope: Scope::WorkObject,
        work_object: Some("rdkWObj".into()),
        prefer_given: false,
    };
    let out = run_opts(&p, Mode::Targets, &c_rot(), &o, None).unwrap();
    assert_eq!(at(&out, 8).0, Verdict::Corrected);
    let (v, why) = at(&out, 9);
    assert_eq!(v, Verdict::NotCorrected);
    assert!(
        why.contains("other frame") && why.contains("moves with it"),
        "{why}"
    );
}

const KRL_HEAD: &str = "DEF cell()
DECL E6POS XP1={X 500,Y 100,Z 300,A 0,B 90,C 0}
DECL E6POS XP2={X 600,Y 100,Z 300,A 0,B 90,C 0}
DECL E6POS XP3
";

fn krl(body: &str) -> String {
    format!("{KRL_HEAD}{body}END\n")
}

fn krl_parse(text: &str) -> Program {
    // A .src with its declarations inside: no .dat needed.
    parse("krl", "cell.src", text)
}

#[test]
fn krl_base_data_assigned_in_the_src_is_the_frame() {
    let text = krl("BASE_DATA[1]={X 1000,Y -200,Z 50,A 30,B 0,C 0}
$BASE=BASE_DATA[1]
PTP XHOME
LIN XP1
LIN XP2
PTP XHOME
");
    let p = krl_parse(&text);
    assert_eq!(p.motions[1].frame_source, FrameSource::Assigned);
    let c = c_rot();
    let out = run(&p, Mode::Targets, &c);
    assert_eq!(at(&out, 7).0, Verdict::LeftAsIs);
    assert_eq!(at(&out, 8).0, Verdict::Corrected);
    assert_eq!(at(&out, 9).0, Verdict::Corrected);
    let q = reparse(&p, &out);
    let f = kuka(&[1000.0, -200.0, 50.0, 30.0, 0.0, 0.0]);
    check_moved(&p, &q, 1, &f, &c, kuka);
    check_moved(&p, &q, 2, &f, &c, kuka);
    let out = run(&p, Mode::Frame, &c);
    assert_eq!(at(&out, 8).0, Verdict::CorrectedThroughFrame);
    let new = text_of(&out);
    assert_ne!(line_of(&new, 5), line_of(&text, 5));
    assert_eq!(line_of(&new, 2), line_of(&text, 2));
    let q = reparse(&p, &out);
    assert!(close(
        &(c * f),
        &q.frames[0].pose,
        2e-6,
        WRITTEN_ROTATION_TOL_RAD
    ));
}

#[test]
fn krl_base_set_in_branches_and_component_assignments_are_not_corrected() {
    let text = krl("IF $IN[5] THEN
$BASE={X 1000,Y 0,Z 0,A 0,B 0,C 0}
LIN XP1
ELSE
$BASE={X 1030,Y 0,Z 0,A 0,B 0,C 0}
LIN XP1
ENDIF
LIN XP2
XP1.X=700
");
    let p = krl_parse(&text);
    let o = CorrectionOptions {
        scope: Scope::WorkObject,
        work_object: Some("$BASE".into()),
        prefer_given: false,
    };
    let out = run_opts(&p, Mode::Targets, &c_rot(), &o, None).unwrap();
    // XP1 is assigned on line 13: both motions to it are not corrected.
    let (v, why) = at(&out, 7);
    assert_eq!(v, Verdict::NotCorrected);
    assert!(why.contains("XP1") && why.contains("cell.src:13"), "{why}");
    assert_eq!(at(&out, 10).0, Verdict::NotCorrected);
    let (v, why) = at(&out, 12);
    assert_eq!(v, Verdict::NotCorrected);
    assert!(why.contains("branches") && why.contains("line 5"), "{why}");
    assert_eq!(text_of(&out), text);
}

#[test]
fn krl_splines_are_listed_and_corrected_like_lin() {
    let text = krl("$BASE={X 1000,Y 0,Z 0,A 0,B 0,C 0}
SPLINE
SPL XP1
SLIN XP2
SPL {X 550,Y 150,Z 300,A 0,B 90,C 0}
ENDSPLINE
SPTP XP1
");
    let p = krl_parse(&text);
    let kinds: Vec<&str> = p.motions.iter().map(|m| m.kind_label()).collect();
    assert_eq!(kinds, ["spline", "spline", "spline", "spline"]);
    let c = c_rot();
    let out = run(&p, Mode::Targets, &c);
    assert!(out.motions.iter().all(|m| m.verdict == Verdict::Corrected));
    let q = reparse(&p, &out);
    let f = kuka(&[1000.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    for i in 0..4 {
        check_moved(&p, &q, i, &f, &c, kuka);
    }
}

#[test]
fn krl_relative_operator_partial_and_unvalued_targets_are_not_corrected() {
    let text = krl("LIN XP1
LIN_REL {Z 50}
LIN XP1:{X 10,Y 0,Z 0,A 0,B 0,C 0}
LIN {Z 500}
LIN XP3
LIN XP2
");
    let p = krl_parse(&text);
    let out = run(&p, Mode::Targets, &c_rot());
    let expect = [
        (5, Verdict::Corrected, ""),
        // The increment, turned by the rotating correction, would need X and Y components.
        (
            6,
            Verdict::NotCorrected,
            "increment turned by the correction needs a X component",
        ),
        (7, Verdict::NotCorrected, "geometric operator ':'"),
        (8, Verdict::NotCorrected, "partial aggregate"),
        (9, Verdict::NotCorrected, "not stated"),
        (10, Verdict::Corrected, ""),
    ];
    for (l, v, why) in expect {
        let got = at(&out, l);
        assert_eq!(got.0, v, "line {l}");
        assert!(got.1.contains(why), "line {l}: {}", got.1);
    }
    assert_eq!(p.motions[1].form, MotionForm::Relative);
}

const LS: &str = "/PROG  CELL
/ATTR
OWNER = MNEDITOR;
/MN
   1:  UFRAME_NUM=0 ;
   2:  UTOOL_NUM=1 ;
   3:J P[1:HOME] 100% FINE ;
   4:L P[2:PURGE] 200mm/sec FINE ;
   5:  UFRAME_NUM=1 ;
   6:L P[3] 200mm/sec FINE ;
   7:L P[4] 200mm/sec FINE INC ;
   8:L P[3] 200mm/sec FINE Offset,PR[1] ;
   9:L P[5] 200mm/sec FINE Tool_Offset,PR[2] ;
  10:L P[5] 200mm/sec FINE ;
  11:J P[1:HOME] 100% FINE ;
/POS
P[1:\"HOME\"]{
   GP1:
  UF : 0, UT : 1,
  J1 = 0.000 deg, J2 = 0.000 deg, J3 = 0.000 deg,
  J4 = 0.000 deg, J5 = -90.000 deg, J6 = 0.000 deg
};
P[2:\"PURGE\"]{
   GP1:
  UF : 0, UT : 1, CONFIG : 'N U T, 0, 0, 0',
  X = 800.000 mm, Y = 0.000 mm, Z = 300.000 mm,
  W = 180.000 deg, P = 0.000 deg, R = 0.000 deg
};
P[3]{
   GP1:
  UF : 1, UT : 1, CONFIG : 'N U T, 0, 0, 0',
  X = 100.000 mm, Y = 50.000 mm, Z = 10.000 mm,
  W = 180.000 deg, P = 0.000 deg, R = 0.000 deg
};
P[4]{
   GP1:
  UF : 1, UT : 1, CONFIG : 'N U T, 0, 0, 0',
  X = 10.000 mm, Y = 0.000 mm, Z = 0.000 mm,
  W = 0.000 deg, P = 0.000 deg, R = 0.000 deg
};
P[5]{
   GP1:
  UF : 1, UT : 1, CONFIG : 'N U T, 0, 0, 0',
  X = 200.000 mm, Y = 50.000 mm, Z = 10.000 mm,
  W = 180.000 deg, P = 0.000 deg, R = 0.000 deg
};
/END
";

#[test]
fn fanuc_inc_offsets_homes_and_other_user_frames() {
    let p = parse("fanuc-ls", "cell.ls", LS);
    let uf1 = Isometry3::from_parts(
        Translation3::new(0.6, -0.2, 0.3),
        UnitQuaternion::from_euler_angles(0.0, 0.0, 0.5),
    );
    let frames: HashMap<String, Isometry3<f64>> = [("UF1".to_string(), uf1)].into();
    let c = c_rot();
    let input = CorrectionInput {
        correction: &c,
        frames: &frames,
        robot: None,
    };
    let out =
        correct_motions(&p, Mode::Targets, input, &CorrectionOptions::default(), &[]).unwrap();
    assert_eq!(out.work_object.as_deref(), Some("UF1"));
    let verdicts: Vec<(usize, Verdict)> = out.motions.iter().map(|m| (m.line, m.verdict)).collect();
    assert_eq!(
        verdicts,
        [
            (7, Verdict::LeftAsIs),
            (8, Verdict::LeftAsIs),
            (10, Verdict::Corrected),
            (11, Verdict::Corrected),
            (12, Verdict::NotCorrected),
            (13, Verdict::NotCorrected),
            (14, Verdict::Corrected),
            (15, Verdict::LeftAsIs),
        ]
    );
    assert!(at(&out, 12).1.contains("Offset") && at(&out, 12).1.contains("moves with it"));
    // P[5] is moved for line 14; the Tool_Offset motion to it says it moves with it.
    assert!(at(&out, 13).1.contains("Tool_Offset") && at(&out, 13).1.contains("moves with it"));
    let new = text_of(&out);
    // The purge station in UF 0 and the home stay byte-identical; of the increment only its
    // X, Y, Z change: turned by the rotation of UF1^-1 C UF1.
    for l in (16..=27).chain(34..=37).chain(39..=39) {
        assert_eq!(line_of(&new, l), line_of(LS, l), "line {l}");
    }
    let q = reparse(&p, &out);
    let turned = (uf1.inverse() * c * uf1).rotation * Vector3::new(10.0, 0.0, 0.0);
    let got = printed(&q.motions[3].target);
    assert!(
        (Vector3::new(got[0], got[1], got[2]) - turned).norm() < 1e-3,
        "{got:?}"
    );
    check_moved(&p, &q, 2, &uf1, &c, fanuc);
    assert_eq!(p.motions[3].form, MotionForm::Relative);
}

/// Fanuc numbers: mm, Rz(R) Ry(P) Rx(W) in degrees.
fn fanuc(v: &[f64]) -> Isometry3<f64> {
    kuka(&[v[0], v[1], v[2], v[5], v[4], v[3]])
}

#[test]
fn deep_nesting_is_an_error_with_its_line_not_a_stack_overflow() {
    let deep = format!(
        "MODULE M\n  CONST robtarget p:={}1{};\nENDMODULE\n",
        "[".repeat(80_000),
        "]".repeat(80_000)
    );
    let e = parse_program(
        "rapid",
        vec![SourceFile::new("deep.mod", deep.into_bytes())],
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("deep.mod:2:") && e.contains("nested deeper"),
        "{e}"
    );
    let ur = format!(
        "movel({}p[0,0,0,0,0,0]{}, v=0.1)\n",
        "pose_trans(F, ".repeat(20_000),
        ")".repeat(20_000)
    );
    let e = parse_program(
        "urscript",
        vec![SourceFile::new("deep.script", ur.into_bytes())],
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("deep.script:1:") && e.contains("nested deeper"),
        "{e}"
    );
}

#[test]
fn a_given_frame_or_tool_must_match_the_programs_own() {
    let text = rapid(
        "  PROC main()
    rdkWObj.uframe:=[[500,-100,200],[1,0,0,0]];
    MoveL p10,v100,fine,rdkTool\\WObj:=rdkWObj;
  ENDPROC
",
    );
    let p = parse("rapid", "m.mod", &text);
    let same = Isometry3::translation(0.5, -0.1, 0.2);
    let off = Isometry3::translation(0.51, -0.1, 0.2);
    let tool = Isometry3::translation(0.0, 0.0, 0.15);
    let ok = [
        GivenPose {
            name: Some("rdkwobj"),
            pose: &same,
            from: "the cell's base_from_object",
        },
        GivenPose {
            name: None,
            pose: &tool,
            from: "the cell's tool",
        },
    ];
    check_given_poses(&p, &ok).unwrap();
    let bad = [GivenPose {
        name: Some("rdkWObj"),
        pose: &off,
        from: "the cell's base_from_object",
    }];
    let e = check_given_poses(&p, &bad).unwrap_err();
    assert!(matches!(&e, ProgramError::Mismatch(m) if m.name == "rdkWObj"));
    let m = e.to_string();
    assert!(
        m.contains("m.mod:8")
            && m.contains("[[500.000,-100.000,200.000]")
            && m.contains("[[510.000,-100.000,200.000]")
            && m.contains("the cell's base_from_object")
            && m.contains("10.000 mm"),
        "{m}"
    );
    let other_tool = Isometry3::translation(0.0, 0.0, 0.16);
    let e = check_given_poses(
        &p,
        &[GivenPose {
            name: None,
            pose: &other_tool,
            from: "--tool",
        }],
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("tool 'rdkTool'") && e.contains("--tool"),
        "{e}"
    );
}

#[test]
fn urscript_constant_expressions_are_read_and_variables_are_a_verdict() {
    let text = "def expr():
  movel(p[0.4, 0.1, 0.3, pi, 0, 0], v=0.1)
  movel(p[0.1*4, -0.2 + 0.05, 0.3, d2r(180), 0, -pi/2], v=0.1)
  x = get_actual_tcp_pose()[0]
  movel(p[x, 0.1, 0.3, pi, 0, 0], v=0.1)
end
";
    let p = parse("urscript", "expr.script", text);
    assert_eq!(p.motions.len(), 3);
    let v = printed(&p.motions[1].target);
    assert!((v[0] - 0.4).abs() < 1e-15 && (v[1] + 0.15).abs() < 1e-15);
    assert!((v[3] - std::f64::consts::PI).abs() < 1e-15);
    assert!((v[5] + std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    // Identity: byte-identical.
    let out = run(&p, Mode::Targets, &Isometry3::identity());
    assert_eq!(text_of(&out), text);
    let c = c_rot();
    let out = run(&p, Mode::Targets, &c);
    assert_eq!(at(&out, 2).0, Verdict::Corrected);
    assert_eq!(at(&out, 3).0, Verdict::Corrected);
    let (verdict, why) = at(&out, 5);
    assert_eq!(verdict, Verdict::NotCorrected);
    assert!(why.contains("not stated"), "{why}");
    let q = reparse(&p, &out);
    check_moved(&p, &q, 0, &Isometry3::identity(), &c, ur);
    check_moved(&p, &q, 1, &Isometry3::identity(), &c, ur);
    assert_eq!(line_of(&text_of(&out), 5), line_of(text, 5));
}

#[test]
fn rapid_settings_before_the_uframe_assignment_do_not_hide_it_a_call_does() {
    let assigned = rapid(
        "  PROC main()
    ConfJ \\Off;
    ConfL \\Off;
    rdkWObj.uframe:=[[500,-100,200],[1,0,0,0]];
    MoveL p10,v100,fine,rdkTool\\WObj:=rdkWObj;
  ENDPROC
",
    );
    let p = parse("rapid", "m.mod", &assigned);
    assert_eq!(p.motions[0].frame_source, FrameSource::Assigned);
    let after_call = rapid(
        "  PROC main()
    approach;
    rdkWObj.uframe:=[[500,-100,200],[1,0,0,0]];
    MoveL p10,v100,fine,rdkTool\\WObj:=rdkWObj;
  ENDPROC
  PROC approach()
    MoveL p20,v100,fine,rdkTool\\WObj:=rdkWObj;
  ENDPROC
",
    );
    let p = parse("rapid", "m.mod", &after_call);
    let out = run(&p, Mode::Targets, &c_rot());
    // The motion in `approach` runs with the declared frame, the one in main with the
    // assigned one: neither is corrected.
    assert!(
        out.motions
            .iter()
            .all(|m| m.verdict == Verdict::NotCorrected)
    );
    assert_eq!(text_of(&out), after_call);
}
