//! End-to-end tests of the free tool axis: `check --tool-axis-free`, `regenerate
//! --tool-axis-free` and `calibrate` with `tool_axis_free = true` in the cell, on a line
//! through the Indy 7's wrist singularity with a torch bent 30 deg from the flange axis.
#![allow(clippy::unwrap_used)]

use crate::common;
use common::{TempDir, robocal, s};

const TOOL: &str = "0,0,100,0,30,0";
/// Near the wrist singularity q5 = 0 (deg).
const START: &str = "17.19,-11.46,-80.21,22.92,3,11.46";

/// The TCP pose (mm, deg) of the singular configuration with the torch, via `robocal fk`.
fn singular_pose() -> [f64; 6] {
    let (code, out, err) = robocal(&[
        "fk",
        "--robot",
        "indy7",
        "--tool",
        TOOL,
        "--joints",
        "17.188734,-11.459156,-80.214091,22.918312,0,11.459156",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    [
        f(&doc["position_m"][0]) * 1e3,
        f(&doc["position_m"][1]) * 1e3,
        f(&doc["position_m"][2]) * 1e3,
        f(&doc["rpy_deg"][0]),
        f(&doc["rpy_deg"][1]),
        f(&doc["rpy_deg"][2]),
    ]
}

/// 80 mm along base z at constant orientation through the singular pose.
fn singular_line() -> String {
    let p = singular_pose();
    let mut text = String::from("x,y,z,u,v,w\n");
    for dz in [-40.0, 40.0] {
        text.push_str(&format!(
            "{},{},{},{},{},{}\n",
            p[0],
            p[1],
            p[2] + dz,
            p[3],
            p[4],
            p[5]
        ));
    }
    text
}

fn check(path: &str, extra: &[&str]) -> (i32, String, String) {
    let mut args = vec![
        "check",
        "--robot",
        "indy7",
        "--tool",
        TOOL,
        "--path",
        path,
        "--start-joints",
        START,
    ];
    args.extend_from_slice(extra);
    robocal(&args)
}

#[test]
fn check_turns_a_free_tool_axis_out_of_the_wrist_singularity() {
    let dir = TempDir::new("tool-axis-check");
    let path = dir.file("line.csv", &singular_line());
    // Not free (the default): followed as programmed, beyond the deviation, exit 1.
    let (code, out, err) = check(s(&path), &["--json"]);
    assert_eq!(code, 1, "{out}{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(doc["tool_axis"]["free"], false);
    assert_eq!(doc["tool_axis"]["searched"], false);
    assert_eq!(doc["tool_axis"]["outcome"], "not-free");
    // Free: turned about the tool axis, feasible, exit 3 (usable, not as programmed).
    let (code, out, err) = check(s(&path), &["--tool-axis-free", "--json"]);
    assert_eq!(code, 3, "{out}{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(doc["feasible"], true);
    let t = &doc["tool_axis"];
    assert_eq!(t["free"], true);
    assert_eq!(t["searched"], true);
    assert_eq!(t["outcome"], "rotated");
    assert_eq!(t["programmed_feasible"], false);
    let seg = &t["segments"][0];
    assert_eq!(seg["from"], 0);
    assert_eq!(seg["to"], 1);
    let rate = seg["max_rate_rad_per_m"].as_f64().unwrap();
    assert!(rate <= 0.5_f64.to_radians() * 1e3 * (1.0 + 1e-12));
    assert!(seg["start_rad"].as_f64().unwrap().abs() > 0.0);
    // The summary says the tool was turned, per segment, in degrees.
    let (code, out, _) = check(s(&path), &["--tool-axis-free"]);
    assert_eq!(code, 3);
    assert!(out.contains("TOOL TURNED about its z axis"), "{out}");
    assert!(out.contains("segment 1 -> 2: "), "{out}");
    assert!(out.contains(" deg (range "), "{out}");
}

#[test]
fn a_feasible_path_with_a_free_axis_is_not_searched() {
    let dir = TempDir::new("tool-axis-feasible");
    let p = singular_pose();
    // 20 mm along x, far from the singular stretch of the line.
    let text = format!(
        "x,y,z,u,v,w\n{},{},{},{},{},{}\n{},{},{},{},{},{}\n",
        p[0],
        p[1],
        p[2] - 40.0,
        p[3],
        p[4],
        p[5],
        p[0],
        p[1],
        p[2] - 39.0,
        p[3],
        p[4],
        p[5]
    );
    let path = dir.file("short.csv", &text);
    let (code, out, err) = check(s(&path), &["--tool-axis-free", "--json"]);
    assert_eq!(code, 0, "{out}{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(doc["tool_axis"]["outcome"], "feasible-as-programmed");
    assert_eq!(doc["tool_axis"]["searched"], false);
    assert_eq!(doc["tool_axis"]["segments"][0]["start_rad"], 0.0);
    assert_eq!(doc["tool_axis"]["segments"][0]["end_rad"], 0.0);
    let (_, out, _) = check(s(&path), &["--tool-axis-free"]);
    assert!(
        out.contains("tool axis free: feasible as programmed"),
        "{out}"
    );
}

#[test]
fn bad_tool_axis_flags_are_errors_naming_the_flag() {
    let dir = TempDir::new("tool-axis-flags");
    let path = dir.file("line.csv", &singular_line());
    for (flag, value) in [
        ("--tool-axis-rate-deg-per-mm", "-0.5"),
        ("--tool-axis-max-deg", "270"),
        ("--tool-axis-grid-deg", "0"),
        ("--tool-axis-knot-mm", "-1"),
    ] {
        let (code, out, err) = check(s(&path), &["--tool-axis-free", flag, value]);
        assert_eq!(code, 2, "{flag}: {out}{err}");
        assert!(err.contains(flag), "{flag}: {err}");
    }
}

#[test]
fn regenerate_and_calibrate_record_the_rotation() {
    let dir = TempDir::new("tool-axis-regen");
    let path = dir.file("line.csv", &singular_line());
    let out_dir = dir.0.join("out");
    let (code, out, err) = robocal(&[
        "regenerate",
        "--robot",
        "indy7",
        "--tool",
        TOOL,
        "--path",
        s(&path),
        "--start-joints",
        START,
        "--tool-axis-free",
        "--out",
        s(&out_dir),
    ]);
    assert_eq!(code, 3, "{out}{err}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("report.json")).unwrap())
            .unwrap();
    assert_eq!(report["tool_axis"]["outcome"], "rotated");
    let md = std::fs::read_to_string(out_dir.join("report.md")).unwrap();
    assert!(md.contains("TOOL TURNED"), "{md}");

    // calibrate: the cell says the tool axis is free; the real object is where the CAD one
    // is (identity correction), so the path is the line as given.
    let pairs = dir.file(
        "pairs.csv",
        "base_x_mm,base_y_mm,base_z_mm,object_x_mm,object_y_mm,object_z_mm\n\
         0,0,0,0,0,0\n100,0,0,100,0,0\n0,100,0,0,100,0\n0,0,100,0,0,100\n",
    );
    for (free, expected_code, outcome) in [("true", 3, "rotated"), ("false", 1, "not-free")] {
        let cell = dir.file(
            &format!("cell-{free}.toml"),
            &format!(
                "robot = \"indy7\"\ntool = [{TOOL}]\nbase_from_object = [0, 0, 0, 0, 0, 0]\n\
                 start_joints = [{START}]\npairs = \"{}\"\npath = \"{}\"\ntool_axis_free = {free}\n",
                s(&pairs),
                s(&path)
            ),
        );
        let out_dir = dir.0.join(format!("cal-{free}"));
        let (code, out, err) = robocal(&[
            "calibrate",
            "--cell",
            s(&cell),
            "--out",
            s(&out_dir),
            "--json",
        ]);
        assert_eq!(code, expected_code, "{out}{err}");
        let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(doc["tool_axis"]["outcome"], outcome, "{free}");
        assert_eq!(doc["tool_axis"]["free"], free == "true");
        // `check --cell` reads the same field.
        let (code, out, err) = robocal(&["check", "--cell", s(&cell), "--json"]);
        assert_eq!(code, expected_code, "{out}{err}");
        let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(doc["tool_axis"]["outcome"], outcome, "check --cell, {free}");
    }
}

/// The same line as a URScript program (`movel(p[...])`, metres and rotation vectors).
fn singular_line_program() -> String {
    let p = singular_pose();
    let r = nalgebra::Rotation3::from_euler_angles(
        p[3].to_radians(),
        p[4].to_radians(),
        p[5].to_radians(),
    )
    .scaled_axis();
    let mut text = String::from("def seam():\n  set_tcp(p[0, 0, 0.1, 0, 0.523598775598, 0])\n");
    for dz in [-40.0, 40.0] {
        text.push_str(&format!(
            "  movel(p[{:.6}, {:.6}, {:.6}, {:.6}, {:.6}, {:.6}], a=0.5, v=0.05)\n",
            p[0] * 1e-3,
            p[1] * 1e-3,
            (p[2] + dz) * 1e-3,
            r.x,
            r.y,
            r.z
        ));
    }
    text.push_str("end\n");
    text
}

/// `calibrate` of a cell whose program is only feasible with the torch turned: the turn is
/// written into the program's targets, the written program is read back and checked again
/// in the same run, and `robocal check` of the file written passes as programmed.
#[test]
fn calibrate_writes_the_tool_axis_turn_into_the_program_it_checked() {
    let dir = TempDir::new("tool-axis-program");
    let program = dir.file("seam.script", &singular_line_program());
    let pairs = dir.file(
        "pairs.csv",
        "base_x_mm,base_y_mm,base_z_mm,object_x_mm,object_y_mm,object_z_mm\n\
         0,0,0,0,0,0\n100,0,0,100,0,0\n0,100,0,0,100,0\n0,0,100,0,0,100\n",
    );
    let cell = dir.file(
        "cell.toml",
        &format!(
            "robot = \"indy7\"\ntool = [{TOOL}]\nbase_from_object = [0, 0, 0, 0, 0, 0]\n\
             start_joints = [{START}]\npairs = \"{}\"\nprogram = \"{}\"\ntool_axis_free = true\n",
            s(&pairs),
            s(&program)
        ),
    );
    // As programmed the line is not feasible (the cell without the free axis).
    let (code, out, err) = robocal(&[
        "check",
        "--robot",
        "indy7",
        "--tool",
        TOOL,
        "--start-joints",
        START,
        "--program",
        s(&program),
    ]);
    assert_eq!(code, 1, "{out}{err}");
    let out_dir = dir.0.join("out");
    let (code, out, err) = robocal(&["calibrate", "--cell", s(&cell), "--out", s(&out_dir)]);
    assert_eq!(code, 3, "{out}{err}");
    assert!(
        out.contains("read back and checked again as written: FEASIBLE"),
        "{out}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("report.json")).unwrap())
            .unwrap();
    assert_eq!(report["tool_axis"]["outcome"], "rotated");
    let written = &report["written_program"];
    assert_eq!(written["tool_axis_turn_written"], true, "{written}");
    assert_eq!(written["verdict"], "feasible", "{written}");
    assert_eq!(written["agrees"], true, "{written}");
    // The written program differs from the input (the turn), and passes `check` by itself.
    let corrected = out_dir.join("seam.script");
    assert_ne!(
        std::fs::read_to_string(&corrected).unwrap(),
        std::fs::read_to_string(&program).unwrap()
    );
    let (code, out, err) = robocal(&[
        "check",
        "--robot",
        "indy7",
        "--tool",
        TOOL,
        "--start-joints",
        START,
        "--program",
        s(&corrected),
    ]);
    assert_eq!(code, 0, "{out}{err}");
}
