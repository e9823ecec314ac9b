//! Constructs of real programs the readers understand: statements over several lines,
//! error handlers, compact `IF`, procedure calls, increments and untaught positions. Each
//! corrected pose is checked against an nalgebra computation from the printed numbers, and
//! an identity correction leaves every file byte-identical.
#![allow(clippy::unwrap_used)]

use std::collections::HashMap;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use robocal_programs::{
    Corrected, CorrectionInput, CorrectionOptions, Mode, Program, ProgramError, Scope, SourceFile,
    Target, Verdict, correct_motions, parse_program,
};

fn correction() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.0042, -0.0031, 0.0017),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1f64.to_radians())
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.5f64.to_radians()),
    )
}

fn parse_files(dialect: &str, files: &[(&str, &str)]) -> Result<Program, ProgramError> {
    parse_program(
        dialect,
        files
            .iter()
            .map(|(n, t)| SourceFile::new(*n, t.as_bytes().to_vec()))
            .collect(),
    )
}

fn parse(dialect: &str, name: &str, text: &str) -> Program {
    parse_files(dialect, &[(name, text)]).unwrap()
}

fn run_with(p: &Program, c: &Isometry3<f64>, options: &CorrectionOptions) -> Corrected {
    let frames = HashMap::new();
    let input = CorrectionInput {
        correction: c,
        frames: &frames,
        robot: None,
    };
    correct_motions(p, Mode::Targets, input, options, &[]).unwrap()
}

fn run(p: &Program, c: &Isometry3<f64>) -> Corrected {
    run_with(p, c, &CorrectionOptions::default())
}

/// An identity correction of every motion writes every file back byte for byte.
fn assert_identity(p: &Program) {
    let all = CorrectionOptions {
        scope: Scope::All,
        ..CorrectionOptions::default()
    };
    let out = run_with(p, &Isometry3::identity(), &all);
    for (f, o) in p.files.iter().zip(&out.files) {
        assert_eq!(
            f.bytes, o.bytes,
            "{} changed by an identity correction",
            f.name
        );
    }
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

fn printed(t: &Target) -> Vec<f64> {
    match t {
        Target::Cartesian(c) => c.fields.iter().map(|f| f.value).collect(),
        Target::Joints(j) => j.fields.iter().map(|f| f.value).collect(),
        Target::Unknown(_) => Vec::new(),
    }
}

fn close(a: &Isometry3<f64>, b: &Isometry3<f64>) -> bool {
    (a.translation.vector - b.translation.vector).norm() < 1e-6
        && a.rotation.angle_to(&b.rotation) < 3.0 * 0.001f64.to_radians()
}

fn ur(v: &[f64]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(v[0], v[1], v[2]),
        UnitQuaternion::from_scaled_axis(Vector3::new(v[3], v[4], v[5])),
    )
}

fn abb(v: &[f64]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(v[0] / 1000.0, v[1] / 1000.0, v[2] / 1000.0),
        UnitQuaternion::from_quaternion(Quaternion::new(v[3], v[4], v[5], v[6])),
    )
}

/// The verdict and reason of the motion on `line`.
fn verdict_at(out: &Corrected, line: usize) -> (Verdict, String) {
    let m = out
        .motions
        .iter()
        .find(|m| m.line == line)
        .unwrap_or_else(|| panic!("no motion on line {line}: {:#?}", out.motions));
    (m.verdict, m.reason.clone())
}

// ---------------------------------------------------------------------------
// URScript: statements over several lines
// ---------------------------------------------------------------------------

const UR_MULTILINE: &str = "\
def prog():
  p1 = p[
    0.4, # x
    -0.1,
    0.3, 0.0,
    3.0, 0.0
  ]
  movel(p1,
        a=1.2,
        v=0.25)
  movej(p[0.5, 0.0, 0.35,
          0.0, 3.0, 0.0], a=1.0,
        v=0.5)
  textmsg(str_cat(
    \"done \", \"(twice)\"))
end
";

#[test]
fn urscript_poses_and_calls_over_several_lines_are_read_and_corrected() {
    let p = parse("urscript", "multi.script", UR_MULTILINE);
    assert_eq!(p.motions.len(), 2, "{:#?}", p.motions);
    assert_eq!((p.motions[0].line, p.motions[1].line), (8, 11));
    assert_eq!(p.motions[0].speed_m_s, Some(0.25));
    assert_eq!(
        printed(&p.motions[0].target),
        vec![0.4, -0.1, 0.3, 0.0, 3.0, 0.0]
    );
    // Each number keeps its own line: the y of p1 is on line 4.
    let Target::Cartesian(t) = &p.motions[0].target else {
        panic!("p1 is Cartesian")
    };
    assert_eq!(t.fields[1].span.line(), 4);
    assert_identity(&p);
    let c = correction();
    let out = run(&p, &c);
    for line in [8, 11] {
        assert_eq!(verdict_at(&out, line).0, Verdict::Corrected);
    }
    let again = reparse(&p, &out);
    for (before, after) in p.motions.iter().zip(&again.motions) {
        let want = c * ur(&printed(&before.target));
        assert!(close(&ur(&printed(&after.target)), &want));
    }
    // Only numbers changed: the comment and the line breaks are where they were.
    let text = String::from_utf8(out.files[0].bytes.clone()).unwrap();
    assert_eq!(text.lines().count(), UR_MULTILINE.lines().count());
    assert!(text.lines().nth(2).unwrap().ends_with(", # x"));
}

#[test]
fn an_unclosed_urscript_bracket_names_where_it_opens() {
    let text =
        "def prog():\n  movel(p[0.4, 0.0, 0.3, 0, 3.0, 0],\n  a=1.2\n  textmsg(\"x\")\nend\n";
    let e = parse_files("urscript", &[("open.script", text)])
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("open.script:2:"), "{e}");
    assert!(e.contains("'(' is never closed"), "{e}");
    let text = "def prog():\n  x = [1, 2)\nend\n";
    let e = parse_files("urscript", &[("bad.script", text)])
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("bad.script:2:12:"), "{e}");
    assert!(
        e.contains("closes the '[' opened at line 2, column 7"),
        "{e}"
    );
}

// ---------------------------------------------------------------------------
// RAPID: error handlers and compact IF
// ---------------------------------------------------------------------------

const RAPID_HANDLERS: &str = "\
MODULE M
  CONST robtarget p10 := [[500,0,400],[0,0,1,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p20 := [[600,0,400],[0,0,1,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p30 := [[600,100,400],[0,0,1,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  PROC main()
    MoveL p10, v100, z10, tool0;
    IF (di1 = 1) AND NOT flag MoveL p20, v100, fine, tool0;
    IF DOutput(do1) = 1 THEN
      MoveL p30, v100, z10, tool0;
    ENDIF
  ERROR (ERR_SOCK_TIMEOUT, ERR_SOCK_CLOSED)
    IF (ERRNO = ERR_SOCK_TIMEOUT) THEN
      MoveL p10, v100, fine, tool0;
      RETRY;
    ENDIF
  UNDO
    IF (x <> 0) SocketClose sock;
  ENDPROC
ENDMODULE
";

#[test]
fn rapid_error_handlers_and_compact_if_are_read_with_their_condition() {
    let p = parse("rapid", "handlers.mod", RAPID_HANDLERS);
    let lines: Vec<usize> = p.motions.iter().map(|m| m.line).collect();
    assert_eq!(lines, vec![6, 7, 9, 13]);
    assert!(p.motions[0].condition.is_none());
    let cond = |i: usize| p.motions[i].condition.clone().unwrap_or_default();
    assert!(
        cond(1).contains("IF (di1 = 1) AND NOT flag (line 7)"),
        "{}",
        cond(1)
    );
    assert!(
        cond(2).contains("IF DOutput(do1) = 1 (line 8)"),
        "{}",
        cond(2)
    );
    assert!(
        cond(3).contains("ERROR handler of routine main (line 11)"),
        "{}",
        cond(3)
    );
    assert!(
        cond(3).contains("IF (ERRNO = ERR_SOCK_TIMEOUT) (line 12)"),
        "{}",
        cond(3)
    );
    assert_identity(&p);
    let c = correction();
    let out = run(&p, &c);
    assert_eq!(verdict_at(&out, 6), (Verdict::Corrected, String::new()));
    for line in [7, 9, 13] {
        let (v, reason) = verdict_at(&out, line);
        assert_eq!(v, Verdict::Corrected, "line {line}");
        assert!(
            reason.starts_with("conditional: runs only under "),
            "{reason}"
        );
    }
    let again = reparse(&p, &out);
    for (before, after) in p.motions.iter().zip(&again.motions) {
        let want = c * abb(&printed(&before.target)[..7]);
        assert!(close(&abb(&printed(&after.target)[..7]), &want));
    }
}

#[test]
fn a_compact_if_whose_instruction_cannot_be_found_is_listed() {
    let text = "MODULE M\n  PROC main()\n    IF flag;\n  ENDPROC\nENDMODULE\n";
    let p = parse("rapid", "if.mod", text);
    assert!(p.motions.is_empty());
    assert_eq!(p.not_understood.len(), 1);
    assert_eq!(p.not_understood[0].line, 3);
}

// ---------------------------------------------------------------------------
// RAPID: execution order and work objects passed as parameters
// ---------------------------------------------------------------------------

const RAPID_CALLS: &str = "\
MODULE M
  PERS wobjdata wobjA := [FALSE,TRUE,\"\",[[1000,0,0],[1,0,0,0]],[[0,0,0],[1,0,0,0]]];
  PERS wobjdata wobjB := [FALSE,TRUE,\"\",[[0,1000,0],[1,0,0,0]],[[0,0,0],[1,0,0,0]]];
  CONST robtarget p10 := [[10,0,0],[0,0,1,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p20 := [[20,0,0],[0,0,1,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST robtarget p30 := [[30,0,0],[0,0,1,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST jointtarget home := [[0,0,0,0,30,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  PROC second()
    MoveL p20, v100, fine, tool0\\WObj:=wobjA;
  ENDPROC
  PROC first()
    MoveL p10, v100, fine, tool0\\WObj:=wobjA;
  ENDPROC
  PROC along(robtarget p, PERS wobjdata w)
    MoveL p30, v100, fine, tool0\\WObj:=w;
  ENDPROC
  PROC twice(PERS wobjdata w1)
    along p30, w1;
  ENDPROC
  PROC both(PERS wobjdata w2)
    MoveL p20, v100, fine, tool0\\WObj:=w2;
  ENDPROC
  PROC loop()
    loop;
  ENDPROC
  PROC main()
    first;
    MoveAbsJ home, v100, fine, tool0;
    second;
    twice wobjA;
    both wobjA;
    both wobjB;
    loop;
  ENDPROC
ENDMODULE
";

#[test]
fn rapid_motions_follow_the_calls_of_main_and_parameters_resolve_per_call() {
    let p = parse("rapid", "calls.mod", RAPID_CALLS);
    let by_line = |line: usize| p.motions.iter().find(|m| m.line == line).unwrap();
    // main runs first (line 12), the home (28), second (9), along through twice (15), both (21).
    let order: Vec<Option<usize>> = [12, 28, 9, 15, 21]
        .iter()
        .map(|&l| by_line(l).execution)
        .collect();
    assert_eq!(order, vec![Some(0), Some(1), Some(2), Some(3), Some(4)]);
    // `along` gets wobjA through `twice wobjA`: its frame is wobjA, declared.
    let along = by_line(15);
    assert_eq!(along.frame.as_ref().unwrap().name, "wobjA");
    assert!(along.frame.as_ref().unwrap().decl.is_some());
    assert!(along.issues.is_empty(), "{:?}", along.issues);
    // `both` is called with two frames: not corrected, both calls named.
    let both = by_line(21);
    let issue = both.issues.join("; ");
    assert!(issue.contains("wobjA at calls.mod:31"), "{issue}");
    assert!(issue.contains("wobjB at calls.mod:32"), "{issue}");
    // The recursive call is not followed and is listed.
    assert!(
        p.not_understood.iter().any(|n| n.line == 24),
        "{:?}",
        p.not_understood
    );
    assert_identity(&p);
    let c = correction();
    let options = CorrectionOptions {
        work_object: Some("wobjA".into()),
        ..CorrectionOptions::default()
    };
    let out = run_with(&p, &c, &options);
    for line in [12, 9, 15] {
        assert_eq!(verdict_at(&out, line).0, Verdict::Corrected, "line {line}");
    }
    let (v, reason) = verdict_at(&out, 21);
    assert_eq!(v, Verdict::NotCorrected, "{reason}");
    // In file order the home (line 28) comes after every wobjA motion, so it would be left
    // as is; in execution order it lies between `first` and `second`, in the work object's
    // part of the run: in scope (and, without a robot to re-solve it, not corrected).
    let (v, reason) = verdict_at(&out, 28);
    assert_eq!(v, Verdict::NotCorrected, "{reason}");
    assert_ne!(verdict_at(&out, 28).0, Verdict::LeftAsIs);
    // The corrected target of `along` is the correction seen in wobjA: uframe^-1 C uframe p.
    let again = reparse(&p, &out);
    let uframe = Isometry3::translation(1.0, 0.0, 0.0);
    let before = abb(&printed(&by_line(15).target)[..7]);
    let after = again.motions.iter().find(|m| m.line == 15).unwrap();
    let want = uframe.inverse() * c * uframe * before;
    assert!(close(&abb(&printed(&after.target)[..7]), &want));
}

// ---------------------------------------------------------------------------
// KRL: GLOBAL declarations in another module's data list
// ---------------------------------------------------------------------------

const KRL_MAIN_SRC: &str = "\
DEF cell()
  $BASE = {X 1000, Y 0, Z 0, A 0, B 0, C 0}
  LIN XOWN
  LIN XSHARED
  LIN XHIDDEN
END
";
const KRL_MAIN_DAT: &str = "\
DEFDAT cell
  DECL E6POS XOWN={X 10.0,Y 20.0,Z 30.0,A 0.0,B 90.0,C 0.0}
ENDDAT
";
const KRL_OTHER_DAT: &str = "\
DEFDAT positions PUBLIC
  DECL GLOBAL E6POS XSHARED={X 110.0,Y 20.0,Z 30.0,A 0.0,B 90.0,C 0.0}
  DECL E6POS XHIDDEN={X 210.0,Y 20.0,Z 30.0,A 0.0,B 90.0,C 0.0}
  DECL GLOBAL E6POS XOWN={X 999.0,Y 0.0,Z 0.0,A 0.0,B 0.0,C 0.0}
ENDDAT
";

#[test]
fn krl_global_declarations_of_another_data_list_are_read_there() {
    // Without the other data list, XSHARED is not declared anywhere.
    let e = parse_files(
        "krl",
        &[("cell.src", KRL_MAIN_SRC), ("cell.dat", KRL_MAIN_DAT)],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("XSHARED"), "{e}");
    // A declaration without GLOBAL is private to its module: XHIDDEN stays undeclared.
    let e = parse_files(
        "krl",
        &[
            ("cell.src", KRL_MAIN_SRC),
            ("positions.dat", KRL_OTHER_DAT),
            ("cell.dat", KRL_MAIN_DAT),
        ],
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("cell.src:5:") && e.contains("XHIDDEN"), "{e}");
    let src = KRL_MAIN_SRC.replace("  LIN XHIDDEN\n", "");
    let p = parse_files(
        "krl",
        &[
            ("cell.src", &src),
            ("positions.dat", KRL_OTHER_DAT),
            ("cell.dat", KRL_MAIN_DAT),
        ],
    )
    .unwrap();
    assert_eq!(p.motions.len(), 2);
    let decl = |i: usize| match &p.motions[i].target {
        Target::Cartesian(c) => (
            p.files[c.decl_file].name.clone(),
            c.decl_line,
            printed(&p.motions[i].target)[0],
        ),
        other => panic!("{other:?}"),
    };
    // The module's own XOWN wins over the global one of the same name.
    assert_eq!(decl(0), ("cell.dat".to_string(), 2, 10.0));
    assert_eq!(decl(1), ("positions.dat".to_string(), 2, 110.0));
    assert_identity(&p);
    let out = run(&p, &correction());
    assert_eq!(verdict_at(&out, 4).0, Verdict::Corrected);
    // The global target is rewritten in its own file; the other files' other lines stay.
    let other = String::from_utf8(out.files[1].bytes.clone()).unwrap();
    assert_ne!(other.lines().nth(1), KRL_OTHER_DAT.lines().nth(1));
    assert_eq!(other.lines().nth(2), KRL_OTHER_DAT.lines().nth(2));
    assert_eq!(other.lines().nth(3), KRL_OTHER_DAT.lines().nth(3));
}

// ---------------------------------------------------------------------------
// Fanuc: untaught positions
// ---------------------------------------------------------------------------

const FANUC_UNTAUGHT: &str = "\
/PROG  UNTAUGHT
/ATTR
DEFAULT_GROUP	= 1,*,*,*,*;
/MN
   1:  UFRAME_NUM=1 ;
   2:  UTOOL_NUM=1 ;
   3:L P[1] 100mm/sec FINE    ;
   4:L P[2] 100mm/sec FINE    ;
   5:J P[3] 50% FINE    ;
/POS
P[1]{
   GP1:
	UF : 1, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =   500.000  mm,	Y =     0.000  mm,	Z =   300.000  mm,
	W =   180.000 deg,	P =     0.000 deg,	R =     0.000 deg
};
P[2]{
   GP1:
	UF : 1, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =  ********  mm,	Y =  ********  mm,	Z =  ********  mm,
	W =  ********  deg,	P =  ********  deg,	R =  ********  deg
};
P[3]{
   GP1:
	UF : 1, UT : 1,
	J1=  ********  deg,	J2=     0.000 deg,	J3=     0.000 deg,
	J4=     0.000 deg,	J5=   -90.000 deg,	J6=     0.000 deg
};
/END
";

#[test]
fn a_fanuc_motion_to_an_untaught_position_is_not_corrected_with_its_reason() {
    let p = parse("fanuc-ls", "untaught.ls", FANUC_UNTAUGHT);
    assert_eq!(p.motions.len(), 3);
    assert_identity(&p);
    let frames: HashMap<String, Isometry3<f64>> =
        [("UF1".to_string(), Isometry3::translation(0.2, 0.1, 0.0))].into();
    let c = correction();
    let input = CorrectionInput {
        correction: &c,
        frames: &frames,
        robot: None,
    };
    let out =
        correct_motions(&p, Mode::Targets, input, &CorrectionOptions::default(), &[]).unwrap();
    assert_eq!(verdict_at(&out, 7).0, Verdict::Corrected);
    let (v, reason) = verdict_at(&out, 8);
    assert_eq!(v, Verdict::NotCorrected);
    assert!(
        reason.contains("P[2] is not taught (X, Y, Z, W, P, R printed as `*`)"),
        "{reason}"
    );
    let (v, reason) = verdict_at(&out, 9);
    assert_eq!(v, Verdict::NotCorrected);
    assert!(
        reason.contains("P[3] is not taught (J1 printed as `*`)"),
        "{reason}"
    );
    // The untaught lines are byte-identical.
    let text = String::from_utf8(out.files[0].bytes.clone()).unwrap();
    for (a, b) in text.lines().zip(FANUC_UNTAUGHT.lines()).skip(16) {
        assert_eq!(a, b);
    }
}

// ---------------------------------------------------------------------------
// Increments: KRL LIN_REL/PTP_REL, Fanuc INC
// ---------------------------------------------------------------------------

fn kuka(v: &[f64]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(v[0] / 1000.0, v[1] / 1000.0, v[2] / 1000.0),
        UnitQuaternion::from_euler_angles(v[5].to_radians(), v[4].to_radians(), v[3].to_radians()),
    )
}

const KRL_RELATIVE: &str = "\
DEF rel()
  $BASE = {X 1000, Y 200, Z 0, A 30, B 0, C 0}
  LIN {X 100, Y 0, Z 300, A 0, B 90, C 0}
  LIN_REL {X 50.0, Y 0.0, Z 0.0}
  LIN_REL {Z -20} #TOOL
  LIN_REL {X 10, Y 0, Z 0, A 5} C_DIS
  LIN_REL {X 10, Y 0, Z 0}
  LIN {X 120, Y 0, Z 300, A 0, B 90, C 0}
  LIN_REL {X 10}
  PTP_REL {A1 10}
END
";

#[test]
fn krl_increments_are_turned_in_the_frame_and_kept_in_the_tool() {
    let p = parse("krl", "rel.src", KRL_RELATIVE);
    assert_eq!(p.motions.len(), 8);
    assert_identity(&p);
    let c = correction();
    let out = run(&p, &c);
    let verdicts: Vec<Verdict> = (3..=10).map(|l| verdict_at(&out, l).0).collect();
    use Verdict::{Corrected, NotCorrected};
    assert_eq!(
        verdicts,
        vec![
            Corrected,
            Corrected,
            Corrected,
            NotCorrected,
            NotCorrected,
            Corrected,
            NotCorrected,
            NotCorrected
        ]
    );
    assert!(
        verdict_at(&out, 6).1.contains("also turns the tool"),
        "{}",
        verdict_at(&out, 6).1
    );
    assert!(
        verdict_at(&out, 7)
            .1
            .contains("starts where the motion before it (line 6) ends"),
        "{}",
        verdict_at(&out, 7).1
    );
    assert!(
        verdict_at(&out, 9).1.contains("needs a Y component"),
        "{}",
        verdict_at(&out, 9).1
    );
    assert!(
        verdict_at(&out, 10).1.contains("relative motion"),
        "{}",
        verdict_at(&out, 10).1
    );
    // Independent check: the robot starts at the corrected absolute target and moves by the
    // rewritten increment along the base's axes; the corrected cell wants the correction
    // (seen in the base frame) applied to where the original program went.
    let base = kuka(&[1000.0, 200.0, 0.0, 30.0, 0.0, 0.0]);
    let m = base.inverse() * c * base;
    let start = kuka(&[100.0, 0.0, 300.0, 0.0, 90.0, 0.0]);
    let goes = Translation3::new(0.05, 0.0, 0.0) * start;
    let text = String::from_utf8(out.files[0].bytes.clone()).unwrap();
    let again = parse("krl", "rel.src", &text);
    let new_start = match &again.motions[0].target {
        Target::Cartesian(t) => kuka(&t.fields.iter().map(|f| f.value).collect::<Vec<_>>()),
        other => panic!("{other:?}"),
    };
    let d = again.motions[1].increment.as_ref().unwrap().vector();
    let reached = Translation3::from(d) * new_start;
    assert!(
        close(&reached, &(m * goes)),
        "{reached:?} vs {:?}",
        m * goes
    );
    // Turned, not shifted: its length is kept, to the half micrometre it is written with.
    assert!((d.norm() - 0.05).abs() < 1e-6, "{}", d.norm());
    assert!((d - Vector3::new(0.05, 0.0, 0.0)).norm() > 1e-4);
    // The tool increment's line is unchanged; so are the flagged ones.
    for line in [5, 6, 7, 9, 10] {
        assert_eq!(
            text.lines().nth(line - 1),
            KRL_RELATIVE.lines().nth(line - 1),
            "line {line}"
        );
    }
}

const FANUC_INC: &str = "\
/PROG  INCS
/ATTR
DEFAULT_GROUP	= 1,*,*,*,*;
/MN
   1:  UFRAME_NUM=1 ;
   2:  UTOOL_NUM=1 ;
   3:L P[1] 100mm/sec FINE    ;
   4:L P[2] 100mm/sec FINE INC    ;
   5:L P[3] 100mm/sec FINE INC    ;
/POS
P[1]{
   GP1:
	UF : 1, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =   500.000  mm,	Y =     0.000  mm,	Z =   300.000  mm,
	W =   180.000 deg,	P =     0.000 deg,	R =     0.000 deg
};
P[2]{
   GP1:
	UF : 1, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =    40.000  mm,	Y =    30.000  mm,	Z =     0.000  mm,
	W =     0.000 deg,	P =     0.000 deg,	R =     0.000 deg
};
P[3]{
   GP1:
	UF : 1, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =    10.000  mm,	Y =     0.000  mm,	Z =     0.000  mm,
	W =     0.000 deg,	P =     0.000 deg,	R =    15.000 deg
};
/END
";

#[test]
fn a_fanuc_inc_motion_is_turned_by_the_correction_in_its_user_frame() {
    let p = parse("fanuc-ls", "incs.ls", FANUC_INC);
    assert_identity(&p);
    let uf1 = Isometry3::from_parts(
        Translation3::new(0.8, -0.2, 0.1),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 90f64.to_radians()),
    );
    let frames: HashMap<String, Isometry3<f64>> = [("UF1".to_string(), uf1)].into();
    let c = correction();
    let input = CorrectionInput {
        correction: &c,
        frames: &frames,
        robot: None,
    };
    let out =
        correct_motions(&p, Mode::Targets, input, &CorrectionOptions::default(), &[]).unwrap();
    assert_eq!(verdict_at(&out, 7).0, Verdict::Corrected);
    assert_eq!(verdict_at(&out, 8), (Verdict::Corrected, String::new()));
    let (v, reason) = verdict_at(&out, 9);
    assert_eq!(v, Verdict::NotCorrected);
    assert!(reason.contains("INC"), "{reason}");
    // The rewritten increment is the printed one turned by the rotation of F^-1 C F.
    let again = reparse(&p, &out);
    let m = uf1.inverse() * c * uf1;
    let want = m.rotation * Vector3::new(40.0, 30.0, 0.0);
    let got = printed(&again.motions[1].target);
    for k in 0..3 {
        assert!((got[k] - want[k]).abs() < 0.001, "{got:?} vs {want:?}");
    }
    assert_eq!(&got[3..], &[0.0, 0.0, 0.0]);
    // P[3] is untouched.
    assert_eq!(
        printed(&again.motions[2].target),
        printed(&p.motions[2].target)
    );
}

#[test]
fn in_frame_mode_krl_increments_move_with_the_corrected_base() {
    let p = parse("krl", "rel.src", KRL_RELATIVE);
    let frames = HashMap::new();
    let c = correction();
    let input = CorrectionInput {
        correction: &c,
        frames: &frames,
        robot: None,
    };
    let out = correct_motions(&p, Mode::Frame, input, &CorrectionOptions::default(), &[]).unwrap();
    for line in [3, 4, 5, 6, 7, 8, 9] {
        assert_eq!(
            verdict_at(&out, line).0,
            Verdict::CorrectedThroughFrame,
            "line {line}"
        );
    }
    assert_eq!(verdict_at(&out, 10).0, Verdict::NotCorrected);
    // Only the $BASE line changes.
    let text = String::from_utf8(out.files[0].bytes.clone()).unwrap();
    for (k, (a, b)) in text.lines().zip(KRL_RELATIVE.lines()).enumerate() {
        assert_eq!(a == b, k != 1, "line {}: {a}", k + 1);
    }
}
