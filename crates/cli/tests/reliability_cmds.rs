//! Regression tests of the front end's guards: joint targets checked as commanded, outputs that
//! never overwrite an input, a bad `--out` refused before the work, outputs that stay finite in
//! their own units, tools the program names but does not define.
#![allow(clippy::unwrap_used)]

use crate::common;

use common::{TempDir, fixture, robocal, s};
use serde_json::Value;

const IDENTITY: &str = r#"{"matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}"#;

/// `check --program` as JSON: (exit code, report, stderr).
fn check_program(robot: &str, program: &std::path::Path) -> (i32, Value, String) {
    let (code, out, err) = robocal(&["check", "--robot", robot, "--program", s(program), "--json"]);
    let report = serde_json::from_str(&out).unwrap_or(Value::Null);
    (code, report, err)
}

#[test]
fn joint_targets_outside_the_limits_are_infeasible_with_the_reason() {
    let dir = TempDir::new("rel-limits");
    let krl = dir.file(
        "p.src",
        "DEF p()\nPTP {A1 10, A2 -90, A3 90, A4 0, A5 30, A6 0}\nPTP {A1 200, A2 -90, A3 90, A4 0, A5 30, A6 0}\nEND\n",
    );
    let (code, report, err) = check_program("kr6_r900", &krl);
    assert_eq!(code, 1, "{err}");
    assert_eq!(report["feasible"], false);
    let lines = report["program_lines"].as_array().unwrap();
    assert_eq!(lines[0]["feasible"], true, "{lines:?}");
    assert_eq!(lines[1]["feasible"], false, "{lines:?}");
    assert!(
        lines[1]["reasons"]
            .as_array()
            .unwrap()
            .iter()
            .any(|r| r == "joint-limit")
    );
    assert!(
        err.contains("p.src:3: the joint target cannot be commanded: joint 1 (A1) = -200.000 deg"),
        "{err}"
    );
    // UR: q6 = 7.5 rad beyond +-2 pi, q5 = 1e300 rad.
    for (q, joint) in [
        ("0, -1.57, 1.57, -1.57, -1.57, 7.5", "joint 6"),
        ("0, -1.57, 1.57, -1.57, 1e300, 0", "joint 5"),
    ] {
        let ur = dir.file(
            "p.script",
            &format!("def p():\n  movej([0, -1.57, 1.57, -1.57, -1.57, 0], a=1, v=1)\n  movej([{q}], a=1, v=1)\nend\n"),
        );
        let (code, report, err) = check_program("ur5e", &ur);
        assert_eq!(code, 1, "{err}");
        assert_eq!(report["feasible"], false);
        let lines = report["program_lines"].as_array().unwrap();
        assert_eq!(lines[0]["feasible"], true, "{lines:?}");
        assert_eq!(lines[1]["feasible"], false, "{lines:?}");
        assert!(
            err.contains(&format!(
                "p.script:3: the joint target cannot be commanded: {joint}"
            )),
            "{err}"
        );
    }
}

#[test]
fn the_check_starts_at_the_first_joint_target_and_keeps_its_branch() {
    let dir = TempDir::new("rel-branch");
    // The shoulder turned the other way round from the ur5e's usual IK choice: the start is the
    // program's joints, so the report's start and first waypoint are exactly them.
    let q = [2.5, -2.0, -1.2, -1.5, 1.4, 0.3];
    let list = q.map(|v| v.to_string()).join(", ");
    let ur = dir.file(
        "p.script",
        &format!("def p():\n  movej([{list}], a=1, v=1)\nend\n"),
    );
    let (code, report, err) = check_program("ur5e", &ur);
    assert_eq!(code, 0, "{err}");
    let got: Vec<f64> = report["waypoints"][0]["joints_rad"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for (a, b) in got.iter().zip(q) {
        assert!((a - b).abs() < 1e-12, "{got:?} vs {q:?}");
    }
}

#[test]
fn program_transform_never_overwrites_its_input() {
    let dir = TempDir::new("rel-overwrite");
    let program = dir.file(
        "p.script",
        &std::fs::read_to_string(fixture("programs/glue_bead.script")).unwrap(),
    );
    let before = std::fs::read(&program).unwrap();
    let t = dir.file("c.json", IDENTITY);
    let (code, _, err) = robocal(&[
        "program",
        "transform",
        "--program",
        s(&program),
        "--transform",
        s(&t),
        "--robot",
        "ur5e",
        "--out",
        s(&dir.0),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("holds the input") && err.contains("p.script"),
        "{err}"
    );
    assert_eq!(std::fs::read(&program).unwrap(), before);
    // `convert --out` onto the program itself.
    let (code, _, err) = robocal(&[
        "program",
        "convert",
        "--program",
        s(&program),
        "--to",
        "urscript",
        "--robot",
        "ur5e",
        "--out",
        s(&program),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("would overwrite the input"), "{err}");
    assert_eq!(std::fs::read(&program).unwrap(), before);
    // `transform --out` onto its path.
    let path = dir.file("path.csv", "x,y,z,u,v,w\n500,0,400,180,0,0\n");
    let (code, _, err) = robocal(&[
        "transform",
        "--path",
        s(&path),
        "--transform",
        s(&t),
        "--out",
        s(&path),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("would overwrite the input"), "{err}");
}

#[test]
fn regenerate_refuses_a_file_as_out_before_the_work() {
    let dir = TempDir::new("rel-out-file");
    let path = dir.file(
        "path.csv",
        "x,y,z,u,v,w\n500,0,400,180,0,0\n510,0,400,180,0,0\n",
    );
    let blocker = dir.file("results", "not a directory");
    let (code, out, err) = robocal(&[
        "regenerate",
        "--robot",
        "indy7",
        "--path",
        s(&path),
        "--out",
        s(&blocker),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("exists and is not a directory"), "{err}");
    assert!(out.is_empty(), "no check ran: {out}");
    assert_eq!(
        std::fs::read_to_string(&blocker).unwrap(),
        "not a directory"
    );
}

#[test]
fn a_translation_that_overflows_in_mm_is_an_error_not_inf() {
    let dir = TempDir::new("rel-inf");
    let t = dir.file(
        "c.json",
        r#"{"matrix": [[1,0,0,1e308],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}"#,
    );
    let path = dir.file("path.csv", "x,y,z,u,v,w\n500,0,400,180,0,0\n");
    let out = dir.path("out.csv");
    let (code, _, err) = robocal(&[
        "transform",
        "--path",
        s(&path),
        "--transform",
        s(&t),
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("path.csv:2: the moved x is not a finite number"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn a_fanuc_tool_from_the_controllers_table_must_be_given() {
    let program = fixture("programs/pick_taught.ls");
    let (code, _, err) = robocal(&["check", "--robot", "lrmate200id", "--program", &program]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("uses tool 'UT2', whose value the program does not hold"),
        "{err}"
    );
    assert!(err.contains("--tool"), "{err}");
    // With the tool given (and the user frames the program uses), the check runs.
    let dir = TempDir::new("rel-fanuc");
    let uf = dir.file("uf.json", IDENTITY);
    let (uf1, uf3) = (format!("UF1={}", s(&uf)), format!("UF3={}", s(&uf)));
    let (code, out, err) = robocal(&[
        "check",
        "--robot",
        "lrmate200id",
        "--tool",
        "0,0,100,0,0,0",
        "--frame",
        &uf1,
        "--frame",
        &uf3,
        "--program",
        &program,
    ]);
    assert!(code == 0 || code == 1 || code == 3, "{code}: {err}");
    assert!(out.contains("per program line"), "{out}");
}
