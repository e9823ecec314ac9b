//! End-to-end tests of `robocal program show/transform/convert` and `check --program`.
#![allow(clippy::unwrap_used)]

use crate::common;

use common::{TempDir, fixture, robocal, s};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde_json::Value;

const FIXTURES: [(&str, &str); 7] = [
    ("glue_bead.script", "urscript"),
    ("pick_place.src", "krl"),
    ("weld_seam.src", "krl"),
    ("pick_place.mod", "rapid"),
    ("robodk_deburr.mod", "rapid"),
    ("pick_taught.ls", "fanuc-ls"),
    ("robodk_path.ls", "fanuc-ls"),
];

fn visible(dir: &std::path::Path) -> Vec<String> {
    common::entries(dir)
        .into_iter()
        .filter(|n| !n.starts_with('.'))
        .collect()
}

fn show_json(program: &str) -> Value {
    let (code, out, err) = robocal(&["program", "show", "--program", program, "--json"]);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&out).unwrap()
}

fn pose_of(v: &Value) -> Isometry3<f64> {
    let p: Vec<f64> = v["position_m"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let q: Vec<f64> = v["quaternion_wxyz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3])),
    )
}

/// How far a rewritten pose may be from the corrected one: each number keeps the decimals the
/// program printed it with unless that is more than 0.001 mm / 0.001 deg off, so the rotation
/// (three angles) is within 3 * 0.001 deg.
const WRITTEN_ROTATION_TOL_RAD: f64 = 3.0 * 0.001 * std::f64::consts::PI / 180.0;

fn close(a: &Isometry3<f64>, b: &Isometry3<f64>, pos: f64, rot: f64) -> bool {
    (a.translation.vector - b.translation.vector).norm() < pos
        && a.rotation.angle_to(&b.rotation) < rot
}

/// A small rigid correction: a few mm and about a degree.
fn correction() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.004, -0.0025, 0.0015),
        UnitQuaternion::from_scaled_axis(Vector3::new(0.004, -0.01, 0.015)),
    )
}

fn write_transform(dir: &TempDir, name: &str, t: &Isometry3<f64>) -> String {
    let m = t.to_homogeneous();
    let rows: Vec<Vec<f64>> = (0..4)
        .map(|r| (0..4).map(|c| m[(r, c)]).collect())
        .collect();
    let p = dir.file(name, &serde_json::json!({ "matrix": rows }).to_string());
    s(&p).to_string()
}

#[test]
fn show_json_has_the_documented_shape_on_every_fixture() {
    for (name, dialect) in FIXTURES {
        let doc = show_json(&fixture(&format!("programs/{name}")));
        let keys: Vec<&str> = doc
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect();
        let mut sorted = keys.clone();
        sorted.sort_unstable();
        assert_eq!(
            sorted,
            [
                "dialect",
                "files",
                "frames",
                "motions",
                "not_understood",
                "tools"
            ],
            "{name}"
        );
        assert_eq!(doc["dialect"], dialect, "{name}");
        assert!(doc["files"][0].as_str().unwrap().ends_with(name), "{name}");
        let motions = doc["motions"].as_array().unwrap();
        assert!(!motions.is_empty(), "{name}");
        for m in motions {
            let mut k: Vec<&str> = m.as_object().unwrap().keys().map(String::as_str).collect();
            k.sort_unstable();
            assert_eq!(
                k,
                ["file", "frame", "line", "move", "target", "tool", "via"],
                "{name}"
            );
            assert!(m["line"].as_u64().unwrap() >= 1);
            let mv = m["move"].as_str().unwrap();
            assert!(
                ["joint", "linear", "circular"].contains(&mv),
                "{name}: {mv}"
            );
            assert_eq!(m["via"].is_null(), mv != "circular", "{name}: {m}");
            assert!(m["frame"].is_null() || m["frame"].is_string());
            assert!(m["tool"].is_null() || m["tool"].is_string());
            for t in [&m["target"], &m["via"]] {
                if t.is_null() {
                    continue;
                }
                if let Some(j) = t.get("joints_rad") {
                    assert!(!j.as_array().unwrap().is_empty());
                    assert_eq!(t.as_object().unwrap().len(), 1);
                } else {
                    assert_eq!(t["position_m"].as_array().unwrap().len(), 3, "{name}");
                    let q = t["quaternion_wxyz"].as_array().unwrap();
                    let q: Vec<f64> = q.iter().map(|x| x.as_f64().unwrap()).collect();
                    assert_eq!(q.len(), 4);
                    assert!(q[0] >= 0.0);
                    let n: f64 = q.iter().map(|x| x * x).sum();
                    assert!((n - 1.0).abs() < 1e-9, "{name}: |q| = {n}");
                }
            }
        }
        for d in doc["frames"]
            .as_array()
            .unwrap()
            .iter()
            .chain(doc["tools"].as_array().unwrap())
        {
            let mut k: Vec<&str> = d.as_object().unwrap().keys().map(String::as_str).collect();
            k.sort_unstable();
            assert_eq!(
                k,
                ["file", "line", "name", "position_m", "quaternion_wxyz"],
                "{name}"
            );
        }
        for n in doc["not_understood"].as_array().unwrap() {
            let mut k: Vec<&str> = n.as_object().unwrap().keys().map(String::as_str).collect();
            k.sort_unstable();
            assert_eq!(k, ["file", "line", "text"], "{name}");
        }
        // The table names every motion by file:line.
        let (code, table, err) = robocal(&[
            "program",
            "show",
            "--program",
            &fixture(&format!("programs/{name}")),
        ]);
        assert_eq!(code, 0, "{err}");
        for m in motions {
            let loc = format!("{}:{} ", m["file"].as_str().unwrap(), m["line"]);
            assert!(table.contains(&loc), "{name}: {loc} missing in\n{table}");
        }
    }
    // A KRL .src reads its .dat beside it.
    let doc = show_json(&fixture("programs/pick_place.src"));
    let files: Vec<&str> = doc["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    assert_eq!(files.len(), 2);
    assert!(files[0].ends_with("pick_place.src") && files[1].ends_with("pick_place.dat"));
    // A value from the .dat (XP1: X 512.340 mm).
    let first_cart = doc["motions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["target"].get("position_m").is_some())
        .unwrap();
    assert!((first_cart["target"]["position_m"][0].as_f64().unwrap() - 0.51234).abs() < 1e-12);
}

#[test]
fn transform_targets_mode_matches_an_independent_computation() {
    let dir = TempDir::new("prog-targets");
    let c = correction();
    let t = write_transform(&dir, "c.json", &c);
    let program = fixture("programs/glue_bead.script");
    let before = show_json(&program);
    let out = dir.path("out");
    let (code, stdout, err) = robocal(&[
        "program",
        "transform",
        "--scope",
        "all",
        "--program",
        &program,
        "--transform",
        &t,
        "--robot",
        "ur5e",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("p["), "UR notation printed: {stdout}");
    assert_eq!(visible(&out), ["glue_bead.script"]);
    let after = show_json(s(&out.join("glue_bead.script")));
    let frames = before["frames"].as_array().unwrap();
    let frame = |name: &str| pose_of(frames.iter().find(|f| f["name"] == name).unwrap());
    let (mb, ma) = (
        before["motions"].as_array().unwrap(),
        after["motions"].as_array().unwrap(),
    );
    assert_eq!(mb.len(), ma.len());
    let mut checked = 0;
    for (b, a) in mb.iter().zip(ma) {
        assert_eq!(b["line"], a["line"]);
        for key in ["target", "via"] {
            if b[key].get("position_m").is_none() {
                continue;
            }
            let f = match b["frame"].as_str() {
                Some(n) => frame(n),
                None => Isometry3::identity(),
            };
            let want = f.inverse() * c * f * pose_of(&b[key]);
            assert!(
                close(&want, &pose_of(&a[key]), 2e-6, WRITTEN_ROTATION_TOL_RAD),
                "line {}: {key}",
                b["line"]
            );
            checked += 1;
        }
        if b["target"].get("joints_rad").is_some() {
            assert!(a["target"].get("joints_rad").is_some());
            assert_ne!(
                a["target"], b["target"],
                "line {}: joints re-solved",
                b["line"]
            );
        }
    }
    assert!(checked >= 8, "{checked}");
    // Without --robot the joint targets are a clear error and nothing is written.
    let out2 = dir.path("out2");
    let (code, _, err) = robocal(&[
        "program",
        "transform",
        "--scope",
        "all",
        "--program",
        &program,
        "--transform",
        &t,
        "--out",
        s(&out2),
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("glue_bead.script:12: the program has joint targets; give --robot"),
        "{err}"
    );
    assert!(!out2.exists());
}

#[test]
fn transform_frame_mode_moves_only_the_declared_base() {
    let dir = TempDir::new("prog-frame");
    let c = correction();
    let t = write_transform(&dir, "c.json", &c);
    let program = fixture("programs/weld_seam.src");
    let before = show_json(&program);
    let out = dir.path("out");
    let (code, stdout, err) = robocal(&[
        "program",
        "transform",
        "--program",
        &program,
        "--transform",
        &t,
        "--mode",
        "frame",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("{X "), "KUKA notation printed: {stdout}");
    let after = show_json(s(&out.join("weld_seam.src")));
    let strip = |doc: &Value| {
        let mut m = doc["motions"].clone();
        for x in m.as_array_mut().unwrap() {
            x.as_object_mut().unwrap().remove("file");
        }
        m
    };
    assert_eq!(strip(&before), strip(&after));
    let f = pose_of(&before["frames"][0]);
    assert!(close(&(c * f), &pose_of(&after["frames"][0]), 2e-6, 2e-6));
    let old = std::fs::read_to_string(&program).unwrap();
    let new = std::fs::read_to_string(out.join("weld_seam.src")).unwrap();
    let line = before["frames"][0]["line"].as_u64().unwrap() as usize;
    for (i, (a, b)) in old.lines().zip(new.lines()).enumerate() {
        if i + 1 != line {
            assert_eq!(a, b, "line {}", i + 1);
        }
    }
    // A program that does not declare its frame is refused, with the frame for the pendant.
    let out2 = dir.path("out2");
    let (code, _, err) = robocal(&[
        "program",
        "transform",
        "--program",
        &fixture("programs/pick_place.src"),
        "--transform",
        &t,
        "--mode",
        "frame",
        "--out",
        s(&out2),
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("declares no frame") && err.contains("{X "),
        "{err}"
    );
    assert!(!out2.exists());
}

#[test]
fn transform_is_all_or_nothing_and_writes_the_src_dat_pair() {
    let dir = TempDir::new("prog-pair");
    let c = correction();
    let t = write_transform(&dir, "c.json", &c);
    let program = fixture("programs/pick_place.src");
    let out = dir.path("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "x").unwrap();
    // A directory of the user's files is refused before any work.
    let (code, _, err) = robocal(&[
        "program",
        "transform",
        "--program",
        &program,
        "--transform",
        &t,
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("not a robocal output set"), "{err}");
    // An earlier output set (its manifest lists what robocal wrote: nothing here) that the user
    // added a file to.
    std::fs::write(out.join(".robocal-output"), "# robocal output set\n").unwrap();
    // The frame BASE_DATA[2] is not declared: an error naming it and the line; nothing written.
    let (code, _, err) = robocal(&[
        "program",
        "transform",
        "--scope",
        "all",
        "--program",
        &program,
        "--transform",
        &t,
        "--robot",
        "ur5e",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("pick_place.src:29:1: the target is in frame 'BASE_DATA[2]'"),
        "{err}"
    );
    assert_eq!(common::entries(&out), [".robocal-output", "keep.txt"]);
    // A malformed transform writes nothing either.
    let bad = dir.file("bad.json", r#"{"matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0]]}"#);
    let (code, _, err) = robocal(&[
        "program",
        "transform",
        "--program",
        &program,
        "--transform",
        s(&bad),
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("bad.json"), "{err}");
    assert_eq!(common::entries(&out), [".robocal-output", "keep.txt"]);
    // With the frame given, both files are written under their names.
    let base2 = Isometry3::from_parts(
        Translation3::new(0.8, -0.3, 0.1),
        UnitQuaternion::from_euler_angles(0.0, 0.0, 0.4),
    );
    let b = write_transform(&dir, "base2.json", &base2);
    let frame = format!("BASE_DATA[2]={b}");
    let (code, _, err) = robocal(&[
        "program",
        "transform",
        "--scope",
        "all",
        "--program",
        &program,
        "--transform",
        &t,
        "--robot",
        "ur5e",
        "--frame",
        &frame,
        "--out",
        s(&dir.path("ok")),
    ]);
    // Written, and partly corrected: the LIN_REL increment and the XHOME the .dat does not
    // state are not corrected (exit 4); every stated target is checked below.
    assert_eq!(code, 4, "{err}");
    assert!(!err.contains("--frame"), "{err}");
    let out = dir.path("ok");
    assert_eq!(visible(&out), ["pick_place.dat", "pick_place.src"]);
    // A --frame name the program never uses changes nothing, and says so with the names used.
    let typo = format!("BASE_DATA[7]={b}");
    let (code, _, err) = robocal(&[
        "program",
        "transform",
        "--program",
        &program,
        "--transform",
        &t,
        "--robot",
        "ur5e",
        "--frame",
        &frame,
        "--frame",
        &typo,
        "--out",
        s(&dir.path("typo")),
    ]);
    assert_eq!(code, 4, "{err}");
    assert!(
        err.contains(
            "warning: --frame BASE_DATA[7]: no motion of the program uses a frame of that name"
        ) && err.contains("BASE_DATA[2]")
            && err.contains("Fix:"),
        "{err}"
    );
    let before = show_json(&program);
    let after = show_json(s(&out.join("pick_place.src")));
    for (b, a) in before["motions"]
        .as_array()
        .unwrap()
        .iter()
        .zip(after["motions"].as_array().unwrap())
    {
        if b["target"].get("position_m").is_some() {
            assert_eq!(b["frame"], "BASE_DATA[2]");
            let want = base2.inverse() * c * base2 * pose_of(&b["target"]);
            assert!(
                close(
                    &want,
                    &pose_of(&a["target"]),
                    2e-6,
                    WRITTEN_ROTATION_TOL_RAD
                ),
                "line {}",
                b["line"]
            );
        }
    }
}

#[test]
fn bad_programs_are_errors_with_file_line_column() {
    let dir = TempDir::new("prog-bad");
    // A .src without its .dat.
    let src = std::fs::read(fixture("programs/pick_place.src")).unwrap();
    let lone = dir.0.join("lone");
    std::fs::create_dir_all(&lone).unwrap();
    std::fs::write(lone.join("pick_place.src"), &src).unwrap();
    let (code, _, err) = robocal(&[
        "program",
        "show",
        "--program",
        s(&lone.join("pick_place.src")),
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("pick_place.src:17:10: 'FHOME' is not declared in the .src and its data list")
            && err.contains("pick_place.dat is missing"),
        "{err}"
    );
    // An undeclared target.
    let undeclared = dir.0.join("undeclared");
    std::fs::create_dir_all(&undeclared).unwrap();
    let text = String::from_utf8_lossy(&src).replace("PTP XP1 ", "PTP XP9 ");
    std::fs::write(undeclared.join("pick_place.src"), text.as_bytes()).unwrap();
    std::fs::copy(
        fixture("programs/pick_place.dat"),
        undeclared.join("pick_place.dat"),
    )
    .unwrap();
    let (code, _, err) = robocal(&[
        "program",
        "show",
        "--program",
        s(&undeclared.join("pick_place.src")),
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("pick_place.src:29:") && err.contains("'XP9' is used but not declared"),
        "{err}"
    );
    // A malformed number.
    let weld = std::fs::read_to_string(fixture("programs/weld_seam.src")).unwrap();
    let bad = dir.file(
        "weld_seam.src",
        &weld.replace("LIN {X 50.0, Y 20.0, Z 5.0", "LIN {X 50.0, Y 2-0.0, Z 5.0"),
    );
    let (code, _, err) = robocal(&["program", "show", "--program", s(&bad)]);
    assert_eq!(code, 2);
    // Column 17 is the '-' that ends the number 2 where ',' or '}' must follow.
    assert!(
        err.contains("weld_seam.src:11:17: expected ',' or '}'"),
        "{err}"
    );
}

#[test]
fn convert_to_csv_exports_base_frame_motions() {
    let dir = TempDir::new("prog-csv");
    let out = dir.path("path.csv");
    let (code, _, err) = robocal(&[
        "program",
        "convert",
        "--program",
        &fixture("programs/glue_bead.script"),
        "--to",
        "csv",
        "--robot",
        "ur5e",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("not carried over"), "{err}");
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert!(lines.next().unwrap().contains("frame: robot base"));
    assert_eq!(
        lines.next().unwrap(),
        "x_mm,y_mm,z_mm,u_deg,v_deg,w_deg,move,tag,speed_mm_s"
    );
    // movel(p[0.300000, -0.200000, 0.250000, ...]) in the base frame.
    assert!(
        text.lines()
            .any(|l| l.starts_with("300.0000,-200.0000,250.0000,")),
        "{text}"
    );
    // Without --robot the joint targets are an error naming the line; nothing is written.
    let out2 = dir.path("p2.csv");
    let (code, _, err) = robocal(&[
        "program",
        "convert",
        "--program",
        &fixture("programs/glue_bead.script"),
        "--to",
        "csv",
        "--out",
        s(&out2),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("glue_bead.script:12:"), "{err}");
    assert!(!out2.exists());
}

#[test]
fn check_program_reports_per_program_line() {
    let program = fixture("programs/glue_bead.script");
    let doc = show_json(&program);
    let (code, out, err) = robocal(&["check", "--robot", "ur5e", "--program", &program]);
    // Exit 3: line 21's move turns the tool so fast for its 250 mm/s that joint 6 would need
    // about 200 deg/s against its 180 deg/s limit (`joint-speed`); the path itself is followed.
    assert!(matches!(code, 0 | 1 | 3), "{code}: {err}");
    assert!(out.contains("joint-speed: joint 6 needs"), "{out}");
    assert!(out.contains("per program line"), "{out}");
    for m in doc["motions"].as_array().unwrap() {
        if m["target"].is_null() {
            continue;
        }
        let loc = format!("glue_bead.script:{} ", m["line"]);
        assert!(out.contains(&loc), "{loc} missing in\n{out}");
    }
    // The JSON report carries the same per-line verdicts.
    let (code2, json, err) =
        robocal(&["check", "--robot", "ur5e", "--program", &program, "--json"]);
    assert_eq!(code, code2, "{err}");
    let report: Value = serde_json::from_str(&json).unwrap();
    let lines = report["program_lines"].as_array().unwrap();
    let stated = doc["motions"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|m| !m["target"].is_null())
        .count();
    assert_eq!(lines.len(), stated);
    assert_eq!(
        report["feasible"].as_bool().unwrap(),
        lines.iter().all(|l| l["feasible"].as_bool().unwrap())
    );
}

#[test]
fn compose_prints_the_frame_in_the_chosen_notation() {
    let dir = TempDir::new("prog-notation");
    let a = write_transform(&dir, "a.json", &Isometry3::translation(0.1, 0.2, 0.3));
    let b = write_transform(&dir, "b.json", &Isometry3::identity());
    let (code, _, err) = robocal(&[
        "compose",
        "--base-from-real",
        &a,
        "--base-from-virtual",
        &b,
        "--notation",
        "kuka",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("kuka: {X "), "{err}");
    let (code, _, err) = robocal(&[
        "compose",
        "--base-from-real",
        &a,
        "--base-from-virtual",
        &b,
        "--notation",
        "nope",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--notation"), "{err}");
}

#[test]
fn calibrate_program_writes_the_corrected_program_with_the_outputs() {
    let dir = TempDir::new("prog-calibrate");
    let offset = [30.0, -20.0, 10.0];
    let cell = dir.file(
        "cell.toml",
        // The CAD work object is the program's own frame Plane_1 (a different one is refused).
        "robot = \"ur5e\"\nangle_unit = \"rad\"\n\
         base_from_object = [412.35, -105.62, 22.5, 0, 0, 1.5708]\n\n\
         [registration]\nmethod = \"rigid\"\n",
    );
    // The program writes the frame's angle as 1.5708 rad, not pi / 2.
    let plane_rz: f64 = "1.5708".parse().unwrap();
    let (c, sn) = (plane_rz.cos(), plane_rz.sin());
    let mut pairs = String::from("xb,yb,zb,xo,yo,zo\n");
    for o in [
        [0.0, 0.0, 0.0],
        [200.0, 0.0, 0.0],
        [0.0, 150.0, 0.0],
        [200.0, 150.0, 60.0],
    ] {
        pairs.push_str(&format!(
            "{},{},{},{},{},{}\n",
            c * o[0] - sn * o[1] + 412.35 + offset[0],
            sn * o[0] + c * o[1] - 105.62 + offset[1],
            o[2] + 22.5 + offset[2],
            o[0],
            o[1],
            o[2]
        ));
    }
    let pairs = dir.file("pairs.csv", &pairs);
    let program = fixture("programs/glue_bead.script");
    let out = dir.path("out");
    let (code, stdout, err) = robocal(&[
        "calibrate",
        "--cell",
        s(&cell),
        "--pairs",
        s(&pairs),
        "--program",
        &program,
        "--out",
        s(&out),
    ]);
    // 3 with the joint-speed note of line 21 (see check_program_reports_per_program_line).
    assert!(matches!(code, 0 | 1 | 3), "{code}: {err}");
    assert!(stdout.contains("glue_bead.script:21 "), "{stdout}");
    let names = visible(&out);
    assert!(
        names.contains(&"glue_bead.script".to_string())
            && names.contains(&"report.json".to_string()),
        "{names:?}"
    );
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert!(!report["program_lines"].as_array().unwrap().is_empty());
    // A Plane_1 target (line 15) moved by the real work object's offset, in the base frame;
    // the base-frame target of line 21 is in another frame than the work object's: left as is.
    let before = show_json(&program);
    let after = show_json(s(&out.join("glue_bead.script")));
    let pick = |doc: &Value, line: u64| {
        pose_of(
            &doc["motions"]
                .as_array()
                .unwrap()
                .iter()
                .find(|m| m["line"] == line)
                .unwrap()["target"],
        )
    };
    let plane = Isometry3::from_parts(
        nalgebra::Translation3::new(0.41235, -0.10562, 0.0225),
        nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, plane_rz),
    );
    let shift = Isometry3::translation(offset[0] * 1e-3, offset[1] * 1e-3, offset[2] * 1e-3);
    let want = plane.inverse() * shift * plane * pick(&before, 15);
    assert!(close(&want, &pick(&after, 15), 2e-6, 2e-6));
    assert!(close(&pick(&before, 21), &pick(&after, 21), 1e-12, 1e-12));
    let verdict = |line: u64| {
        report["program"]["motions"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["line"] == line)
            .unwrap()["verdict"]
            .clone()
    };
    assert_eq!(verdict(15), "corrected");
    assert_eq!(verdict(21), "left_as_is");
    assert_eq!(verdict(12), "left_as_is", "the home stays");
    // A cell whose work object differs from the program's frame is refused, naming both.
    let wrong = dir.file(
        "wrong.toml",
        "robot = \"ur5e\"\nbase_from_object = [412.35, -95.62, 22.5, 0, 0, 90.0002]\n",
    );
    let (code, _, err) = robocal(&[
        "calibrate",
        "--cell",
        s(&wrong),
        "--pairs",
        s(&pairs),
        "--program",
        &program,
        "--out",
        s(&dir.path("out2")),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("Plane_1")
            && err.contains("base_from_object")
            && err.contains("glue_bead.script:8"),
        "{err}"
    );
}

#[test]
fn transform_moves_the_work_object_only_and_lists_a_verdict_per_motion() {
    let dir = TempDir::new("prog-scope");
    let c = correction();
    let t = write_transform(&dir, "c.json", &c);
    let program = fixture("programs/glue_bead.script");
    let out = dir.path("out");
    let (code, stdout, err) = robocal(&[
        "program",
        "transform",
        "--program",
        &program,
        "--transform",
        &t,
        "--json",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    let doc: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(doc["work_object"], "Plane_1");
    let motions = doc["motions"].as_array().unwrap();
    let verdict = |line: u64| {
        motions
            .iter()
            .find(|m| m["line"] == line)
            .map(|m| m["verdict"].as_str().unwrap().to_string())
            .unwrap()
    };
    for key in ["line", "file", "name", "frame", "kind", "verdict", "reason"] {
        assert!(motions[0].get(key).is_some(), "{key}");
    }
    assert_eq!(verdict(12), "left_as_is"); // the home
    assert_eq!(verdict(15), "corrected");
    assert_eq!(verdict(21), "left_as_is"); // in the base frame
    assert_eq!(verdict(26), "left_as_is");
    assert_eq!(doc["verdict_counts"]["not_corrected"], 0);
    // Lines out of scope are byte-identical.
    let old = std::fs::read_to_string(&program).unwrap();
    let new = std::fs::read_to_string(out.join("glue_bead.script")).unwrap();
    for l in [9, 12, 21, 22, 23, 24, 26] {
        assert_eq!(old.lines().nth(l - 1), new.lines().nth(l - 1), "line {l}");
    }
    assert_ne!(old.lines().nth(14), new.lines().nth(14));
}

#[test]
fn transform_exits_4_when_a_motion_in_scope_is_not_corrected_exactly() {
    let dir = TempDir::new("prog-partly");
    let c = correction();
    let t = write_transform(&dir, "c.json", &c);
    let text = "MODULE M
  PERS tooldata t1:=[TRUE,[[0,0,150],[1,0,0,0]],[2,[0,0,50],[1,0,0,0],0,0,0]];
  PERS wobjdata w1:=[FALSE,TRUE,\"\",[[400,0,0],[1,0,0,0]],[[0,0,0],[1,0,0,0]]];
  CONST robtarget p10:=[[100,50,20],[0,0,1,0],[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  PROC main()
    MoveL p10,v100,fine,t1\\WObj:=w1;
    MoveL Offs(p10,0,0,100),v100,fine,t1\\WObj:=w1;
  ENDPROC
ENDMODULE
";
    let program = dir.file("m.mod", text);
    let out = dir.path("out");
    let (code, stdout, err) = robocal(&[
        "program",
        "transform",
        "--program",
        s(&program),
        "--transform",
        &t,
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 4, "{stdout}{err}");
    let first = stdout.lines().next().unwrap();
    assert!(
        first.starts_with("PROGRAM PARTLY CORRECTED: 1 motion"),
        "{stdout}"
    );
    assert!(stdout.contains("m.mod:7 p10 (offset):"), "{stdout}");
    assert!(
        stdout.contains("1 corrected, 0 corrected_through_frame, 0 left_as_is, 1 not_corrected"),
        "{stdout}"
    );
    // The program is written; the line not corrected is unchanged.
    let new = std::fs::read_to_string(out.join("m.mod")).unwrap();
    assert_eq!(new.lines().nth(6), text.lines().nth(6));
    // A --frame that contradicts the program's own work object is an error naming both.
    let w1 = Isometry3::translation(0.41, 0.0, 0.0);
    let f = write_transform(&dir, "w1.json", &w1);
    let given = format!("w1={f}");
    let (code, _, err) = robocal(&[
        "program",
        "transform",
        "--program",
        s(&program),
        "--transform",
        &t,
        "--frame",
        &given,
        "--out",
        s(&dir.path("out2")),
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("frame 'w1'") && err.contains("m.mod:3") && err.contains("--frame w1"),
        "{err}"
    );
    assert!(!dir.path("out2").exists());
}
