//! End-to-end tests of `robocal check`, `robocal regenerate`, `robocal calibrate` and
//! `robocal tune`. The test paths are made from `robocal fk` of joint vectors far from the
//! Indy 7's singularities, so that a feasible verdict is known in advance.
#![allow(clippy::unwrap_used)]

use crate::common;
use common::{TempDir, entries, robocal, s};

use std::path::{Path, PathBuf};

/// Joint vectors (deg) well inside the limits, elbow bent, wrist not straight.
const Q: [[f64; 6]; 3] = [
    [10.0, -20.0, -60.0, 10.0, -50.0, 20.0],
    [15.0, -25.0, -55.0, 12.0, -45.0, 25.0],
    [20.0, -15.0, -65.0, 5.0, -55.0, 30.0],
];
const START: &str = "10,-20,-60,10,-50,20";

/// `x,y,z,u,v,w` (mm, deg) of the flange at `q_deg`, via `robocal fk`.
fn pose_of(q_deg: &[f64]) -> [f64; 6] {
    let q: Vec<String> = q_deg.iter().map(|v| format!("{v}")).collect();
    let (code, out, err) = robocal(&["fk", "--robot", "indy7", "--joints", &q.join(","), "--json"]);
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

fn row(p: &[f64; 6], rest: &str) -> String {
    let v: Vec<String> = p.iter().map(|x| format!("{x}")).collect();
    format!("{},{rest}\n", v.join(","))
}

/// The feasible path: a joint move to the start pose, then two linear moves, the first one
/// tagged as an approach segment.
fn feasible_path(offset_mm: [f64; 3]) -> String {
    let mut text = String::from("x,y,z,u,v,w,move,tag\n");
    for (q, rest) in Q.iter().zip(["J,", "L,approach", "L,process"]) {
        let mut p = pose_of(q);
        for k in 0..3 {
            p[k] -= offset_mm[k];
        }
        text.push_str(&row(&p, rest));
    }
    text
}

/// The feasible path's first two waypoints and a joint move to a point 1.4 m out.
fn unreachable_path() -> String {
    let mut text = String::from("x,y,z,u,v,w,move,tag\n");
    text.push_str(&row(&pose_of(&Q[0]), "J,"));
    text.push_str(&row(&pose_of(&Q[1]), "L,"));
    text.push_str("1400,40,600,137,40,150,J,\n");
    text
}

fn f64_of(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap()
}

/// The keys `report.json` promises, with their types.
fn assert_report_shape(doc: &serde_json::Value, waypoints: usize) {
    assert!(doc["feasible"].is_boolean());
    assert!(doc["samples"].as_u64().unwrap() > 0);
    for key in [
        "max_position_deviation_m",
        "max_rotation_deviation_rad",
        "max_joint_step_rad",
    ] {
        assert!(doc[key].as_f64().unwrap() >= 0.0, "{key}");
    }
    let segments = doc["segments"].as_array().unwrap();
    assert_eq!(segments.len(), waypoints - 1);
    for (i, seg) in segments.iter().enumerate() {
        assert_eq!(seg["from"], i);
        assert_eq!(seg["to"], i + 1);
        assert!(["L", "J"].contains(&seg["move"].as_str().unwrap()));
        assert!(seg["feasible"].is_boolean());
        for r in seg["reasons"].as_array().unwrap() {
            assert!(
                [
                    "singular",
                    "unreachable",
                    "joint-limit",
                    "joint-jump",
                    "deviation"
                ]
                .contains(&r.as_str().unwrap()),
                "{r}"
            );
        }
    }
    let wps = doc["waypoints"].as_array().unwrap();
    assert_eq!(wps.len(), waypoints);
    for (i, w) in wps.iter().enumerate() {
        assert_eq!(w["index"], i);
        assert!(f64_of(&w["position_deviation_m"]) >= 0.0);
        assert!(f64_of(&w["rotation_deviation_rad"]) >= 0.0);
        assert!(w["feasible"].is_boolean());
    }
    for r in doc["singular_regions"].as_array().unwrap() {
        let (a, b) = (f64_of(&r["start_m"]), f64_of(&r["end_m"]));
        assert!(0.0 <= a && a <= b, "{r}");
        assert!(f64_of(&r["min_manipulability"]) >= 0.0);
    }
    for a in doc["approach_segments"].as_array().unwrap() {
        assert!(a["from"].is_u64() && a["to"].is_u64());
        assert!(f64_of(&a["length_error_m"]) >= 0.0);
        assert!(f64_of(&a["angle_error_rad"]) >= 0.0);
        assert!(a["preserved"].is_boolean());
    }
}

#[test]
fn check_reports_a_short_path_far_from_singularities_feasible() {
    let dir = TempDir::new("feasible");
    let path = dir.file("path.csv", &feasible_path([0.0; 3]));
    let (code, out, err) = robocal(&[
        "check",
        "--robot",
        "indy7",
        "--path",
        s(&path),
        "--start-joints",
        START,
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_report_shape(&doc, 3);
    assert_eq!(doc["feasible"], true);
    // Every sample within epsilon (default 0.01 mm).
    assert!(f64_of(&doc["max_position_deviation_m"]) < 1e-5);
    for seg in doc["segments"].as_array().unwrap() {
        assert_eq!(seg["feasible"], true);
        assert!(seg["reasons"].as_array().unwrap().is_empty());
    }
    assert_eq!(doc["segments"][0]["move"], "L");
    assert!(doc["singular_regions"].as_array().unwrap().is_empty());
    let approach = doc["approach_segments"].as_array().unwrap();
    assert_eq!(approach.len(), 1);
    assert_eq!(approach[0]["from"], 0);
    assert_eq!(approach[0]["to"], 1);
    assert_eq!(approach[0]["preserved"], true);
    // The path starts at FK(start): waypoint 0 is met exactly.
    assert!(f64_of(&doc["waypoints"][0]["position_deviation_m"]) < 1e-9);

    // The human summary says the same, with the same exit code.
    let (code, out, _) = robocal(&[
        "check",
        "--robot",
        "indy7",
        "--path",
        s(&path),
        "--start-joints",
        START,
    ]);
    assert_eq!(code, 0);
    assert!(out.starts_with("FEASIBLE"), "{out}");
}

#[test]
fn check_reports_an_unreachable_point_infeasible_with_exit_code_1() {
    let dir = TempDir::new("unreachable");
    let path = dir.file("path.csv", &unreachable_path());
    let (code, out, err) = robocal(&[
        "check",
        "--robot",
        "indy7",
        "--path",
        s(&path),
        "--start-joints",
        START,
        "--json",
    ]);
    assert_eq!(code, 1, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_report_shape(&doc, 3);
    assert_eq!(doc["feasible"], false);
    assert_eq!(doc["segments"][0]["feasible"], true);
    assert_eq!(doc["segments"][1]["feasible"], false);
    assert_eq!(doc["segments"][1]["move"], "J");
    let reasons = doc["segments"][1]["reasons"].as_array().unwrap();
    assert!(reasons.contains(&"unreachable".into()), "{reasons:?}");
    assert_eq!(doc["waypoints"][2]["feasible"], false);
    // 1.4 m from the base: at least 0.4 m beyond the Indy 7's reach.
    assert!(f64_of(&doc["waypoints"][2]["position_deviation_m"]) > 0.3);

    let (code, out, _) = robocal(&[
        "check",
        "--robot",
        "indy7",
        "--path",
        s(&path),
        "--start-joints",
        START,
    ]);
    assert_eq!(code, 1);
    assert!(out.starts_with("NOT FEASIBLE"), "{out}");
    assert!(out.contains("unreachable"), "{out}");
}

/// Runs a command that must fail with exit code 2 and name every needle on stderr.
fn fails(args: &[&str], needles: &[&str]) {
    let (code, out, err) = robocal(args);
    assert_eq!(code, 2, "stdout {out}, stderr {err}");
    for n in needles {
        assert!(err.contains(n), "'{n}' not in: {err}");
    }
}

/// Bad path files: (file name, body after a good first waypoint, expected `file:line:column`
/// suffix and message).
fn bad_paths() -> Vec<(&'static str, String, String)> {
    let first = row(&pose_of(&Q[0]), "J,");
    let head = format!("x,y,z,u,v,w,move,tag\n{first}");
    vec![
        (
            "tag.csv",
            format!("{head}400,0,600,0,0,0,L,foo\n"),
            "tag.csv:3:8: unknown tag 'foo'".into(),
        ),
        (
            "move.csv",
            format!("{head}400,0,600,0,0,0,X,\n"),
            "move.csv:3:7: unknown move type 'X'".into(),
        ),
        (
            "nan.csv",
            format!("{head}400,0,600,0,NaN,0,L,\n"),
            "nan.csv:3:5: v is not a finite number".into(),
        ),
        (
            "text.csv",
            format!("{head}400,0,abc,0,0,0,L,\n"),
            "text.csv:3:3: z = 'abc' is not a number".into(),
        ),
        (
            "short.csv",
            format!("{head}400,0,600,0,0\n"),
            "short.csv:3:6: missing field w".into(),
        ),
        (
            "long.csv",
            format!("{head}400,0,600,0,0,0,L,,1,2\n"),
            "long.csv:3:9: too many fields".into(),
        ),
    ]
}

#[test]
fn check_rejects_bad_path_files_naming_file_line_and_column() {
    let dir = TempDir::new("badcheck");
    for (name, text, needle) in bad_paths() {
        let f = dir.file(name, &text);
        fails(
            &[
                "check",
                "--robot",
                "indy7",
                "--path",
                s(&f),
                "--start-joints",
                START,
            ],
            &[&needle],
        );
    }
    fails(
        &[
            "check",
            "--robot",
            "indy7",
            "--path",
            s(&dir.path("missing.csv")),
        ],
        &["cannot read", "missing.csv"],
    );
    let good = dir.file("good.csv", &feasible_path([0.0; 3]));
    fails(
        &[
            "check",
            "--robot",
            "indy7",
            "--path",
            s(&good),
            "--start-joints",
            "1,2,3",
        ],
        &["6 joints, got 3"],
    );
}

const OUTPUT_FILES: [&str; 15] = [
    ".robocal-output",
    "figure-deviation.png",
    "figure-deviation.svg",
    "figure-joints.png",
    "figure-joints.svg",
    "figure-manipulability.png",
    "figure-manipulability.svg",
    "figure-path.png",
    "figure-path.svg",
    "joints.csv",
    "poses.csv",
    "regenerated_path.csv",
    "report.html",
    "report.json",
    "report.md",
];

/// Checks every documented output in `dir` and that it parses; returns report.json.
fn assert_outputs(dir: &Path, waypoints: usize) -> serde_json::Value {
    // `calibrate` also writes corrected_path.csv (checked by its own test) and the error-bar
    // figure (checked in `calibrate_runs_the_pipeline_and_writes_every_documented_file`).
    let mut found = entries(dir);
    found.retain(|n| n != "corrected_path.csv" && !n.starts_with("figure-uncertainty."));
    assert_eq!(found, OUTPUT_FILES, "no other (temp) files either");
    let read = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap();
    let report: serde_json::Value = serde_json::from_str(&read("report.json")).unwrap();
    assert_report_shape(&report, waypoints);
    let samples = report["samples"].as_u64().unwrap() as usize;
    for (name, first_columns) in [
        ("joints.csv", "sample,segment,waypoint,path_length_m,"),
        (
            "poses.csv",
            "sample,segment,waypoint,path_length_m,desired_x_mm,",
        ),
    ] {
        let text = read(name);
        let (comment, body) = text.split_once('\n').unwrap();
        assert!(
            comment.starts_with("# frame: base") || comment.starts_with("# joints:"),
            "{name} states its frame or convention first: {comment}"
        );
        let mut lines = body.lines();
        let header = lines.next().unwrap();
        assert!(header.starts_with(first_columns), "{name}: {header}");
        let width = header.split(',').count();
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), samples, "{name}: one row per sample");
        for (k, r) in rows.iter().enumerate() {
            let fields: Vec<&str> = r.split(',').collect();
            assert_eq!(fields.len(), width, "{name} row {k}");
            assert_eq!(fields[0].parse::<usize>().unwrap(), k);
        }
    }
    // joints.csv: sample, segment, waypoint, path length, one column per joint, feasible, reason.
    assert_eq!(
        read("joints.csv")
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .count(),
        4 + 6 + 2
    );
    // The regenerated path has the input's waypoints and is a path file again.
    let regen = read("regenerated_path.csv");
    assert!(regen.starts_with("# frame: base"), "{regen}");
    assert_eq!(
        regen.lines().filter(|l| !l.starts_with('#')).count(),
        1 + waypoints
    );
    for name in OUTPUT_FILES.iter().filter(|n| n.ends_with(".svg")) {
        let svg = read(name);
        assert!(
            svg.contains("<svg") && svg.trim_end().ends_with("</svg>"),
            "{name}"
        );
        assert!(
            svg.contains("<polyline") || svg.contains("<path"),
            "{name}: no curve"
        );
    }
    for name in OUTPUT_FILES.iter().filter(|n| n.ends_with(".png")) {
        let png = std::fs::read(dir.join(name)).unwrap();
        assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "{name} is not a PNG");
    }
    // report.html: self-contained, every figure inlined, nothing loaded from elsewhere.
    let html = read("report.html");
    for stem in [
        "figure-path",
        "figure-deviation",
        "figure-joints",
        "figure-manipulability",
    ] {
        assert!(
            html.contains(&format!("<figure id=\"{stem}\">\n<svg")),
            "{stem} not inlined"
        );
    }
    // namespace names of the inlined SVG are identifiers, not references
    let lower = html
        .to_ascii_lowercase()
        .replace("xmlns=\"http://www.w3.org/2000/svg\"", "")
        .replace("xmlns:xlink=\"http://www.w3.org/1999/xlink\"", "");
    for external in [
        "http:", "https:", "src=", "<link", "<script", "@import", "url(",
    ] {
        assert!(
            !lower.contains(external),
            "report.html refers outside: {external}"
        );
    }
    let md = read("report.md");
    assert!(
        md.starts_with("# "),
        "report.md: {}",
        &md[..md.len().min(80)]
    );
    report
}

#[test]
fn regenerate_writes_every_documented_file_and_they_parse() {
    let dir = TempDir::new("regen");
    let path = dir.file("path.csv", &feasible_path([0.0; 3]));
    let out = dir.path("out");
    let (code, stdout, err) = robocal(&[
        "regenerate",
        "--robot",
        "indy7",
        "--path",
        s(&path),
        "--start-joints",
        START,
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("outputs written to"), "{stdout}");
    let report = assert_outputs(&out, 3);
    assert_eq!(report["feasible"], true);
    // The regenerated path file is readable by `check` and is feasible from the same start.
    let (code, _, err) = robocal(&[
        "check",
        "--robot",
        "indy7",
        "--path",
        s(&out.join("regenerated_path.csv")),
        "--start-joints",
        START,
    ]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn regenerate_of_an_infeasible_path_exits_1_and_still_writes_everything() {
    let dir = TempDir::new("regen-infeasible");
    let path = dir.file("path.csv", &unreachable_path());
    let out = dir.path("out");
    let (code, _, err) = robocal(&[
        "regenerate",
        "--robot",
        "indy7",
        "--path",
        s(&path),
        "--start-joints",
        START,
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 1, "{err}");
    let report = assert_outputs(&out, 3);
    assert_eq!(report["feasible"], false);
}

#[test]
fn regenerate_with_bad_input_creates_no_output_directory() {
    let dir = TempDir::new("regen-bad");
    let out = dir.path("out");
    for (name, text, needle) in bad_paths() {
        let f = dir.file(name, &text);
        fails(
            &[
                "regenerate",
                "--robot",
                "indy7",
                "--path",
                s(&f),
                "--start-joints",
                START,
                "--out",
                s(&out),
            ],
            &[&needle],
        );
        assert!(!out.exists(), "{name}: output directory created on failure");
    }
}

/// The base-frame offset of the real work object in the calibrate tests (mm).
const OFFSET_MM: [f64; 3] = [30.0, -20.0, 10.0];

/// A cell with the virtual work object at the robot base, the pairs of a real work object
/// shifted by `OFFSET_MM` (`xb,yb,zb,xo,yo,zo`), and the path in work-object coordinates such
/// that the calibrated path is the feasible base-frame path.
fn calibrate_inputs(dir: &TempDir) -> (PathBuf, PathBuf, PathBuf) {
    let cell = dir.file(
        "cell.toml",
        "robot = \"indy7\"\nbase_from_object = [0, 0, 0, 0, 0, 0]\n\
         start_joints = [10, -20, -60, 10, -50, 20]\n\n[registration]\nmethod = \"rigid\"\n",
    );
    let mut pairs = String::from("xb,yb,zb,xo,yo,zo\n");
    for o in [
        [0.0, 0.0, 0.0],
        [200.0, 0.0, 0.0],
        [0.0, 150.0, 0.0],
        [200.0, 150.0, 60.0],
    ] {
        pairs.push_str(&format!(
            "{},{},{},{},{},{}\n",
            o[0] + OFFSET_MM[0],
            o[1] + OFFSET_MM[1],
            o[2] + OFFSET_MM[2],
            o[0],
            o[1],
            o[2]
        ));
    }
    let pairs = dir.file("pairs.csv", &pairs);
    let path = dir.file("virtual_path.csv", &feasible_path(OFFSET_MM));
    (cell, pairs, path)
}

#[test]
fn calibrate_takes_the_pairs_file_register_takes() {
    let dir = TempDir::new("calibrate_named");
    let (cell, pairs, path) = calibrate_inputs(&dir);
    // The same pairs with `robocal register`'s named columns, in another order.
    let text = std::fs::read_to_string(&pairs).unwrap();
    let mut named = String::from("object_x,object_y,object_z,base_x_mm,base_y_mm,base_z_mm\n");
    for line in text.lines().skip(1) {
        let v: Vec<&str> = line.split(',').collect();
        named.push_str(&format!(
            "{},{},{},{},{},{}\n",
            v[3], v[4], v[5], v[0], v[1], v[2]
        ));
    }
    let named = dir.file("named_pairs.csv", &named);
    let out = dir.path("out");
    let (code, stdout, err) = robocal(&[
        "calibrate",
        "--cell",
        s(&cell),
        "--pairs",
        s(&named),
        "--path",
        s(&path),
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}\n{stdout}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let m = &report["calibration"]["base_from_real"];
    for r in 0..3 {
        assert!((f64_of(&m[r][3]) - OFFSET_MM[r] * 1e-3).abs() < 1e-9);
    }
}

#[test]
fn calibrate_runs_the_pipeline_and_writes_every_documented_file() {
    let dir = TempDir::new("calibrate");
    let (cell, pairs, path) = calibrate_inputs(&dir);
    let out = dir.path("out");
    let (code, stdout, err) = robocal(&[
        "calibrate",
        "--cell",
        s(&cell),
        "--pairs",
        s(&pairs),
        "--path",
        s(&path),
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}\n{stdout}");
    assert!(out.join("corrected_path.csv").is_file());
    for name in ["figure-uncertainty.svg", "figure-uncertainty.png"] {
        assert!(out.join(name).is_file(), "calibrate writes {name}");
    }
    let report = assert_outputs(&out, 3);
    assert_eq!(report["feasible"], true);
    // The calibration section is a top-level key of report.json.
    let cal = &report["calibration"];
    assert_eq!(cal["method"], "rigid");
    assert_eq!(cal["pairs"], 4);
    assert!(f64_of(&cal["residual_max_m"]) < 1e-9);
    // base_from_real is the pure translation by the offset.
    let m = &cal["base_from_real"];
    for r in 0..3 {
        for c in 0..3 {
            let want = if r == c { 1.0 } else { 0.0 };
            assert!((f64_of(&m[r][c]) - want).abs() < 1e-9);
        }
        assert!((f64_of(&m[r][3]) - OFFSET_MM[r] * 1e-3).abs() < 1e-9);
    }
    // Every waypoint moves by the offset's length.
    let len = OFFSET_MM.iter().map(|v| v * v).sum::<f64>().sqrt() * 1e-3;
    let corr = cal["waypoint_correction_m"].as_array().unwrap();
    assert_eq!(corr.len(), 3);
    for c in corr {
        assert!((f64_of(c) - len).abs() < 1e-9, "{c}");
    }
    assert!(
        stdout.contains("Calibration moved the program by up to 37.42 mm"),
        "{stdout}"
    );
    // The human report has the registration and the corrected frame in controller notation.
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    for text in [&md, &html] {
        assert!(text.contains("KUKA"), "no controller notation");
        assert!(text.contains("RMS"), "no residual RMS");
    }
}

#[test]
fn calibrate_json_prints_report_json_and_quiet_prints_nothing() {
    let dir = TempDir::new("calibrate_json");
    let (cell, pairs, path) = calibrate_inputs(&dir);
    let out = dir.path("out");
    let args = |extra: &'static str, out: &Path| {
        vec![
            "calibrate".to_string(),
            "--cell".into(),
            s(&cell).into(),
            "--pairs".into(),
            s(&pairs).into(),
            "--path".into(),
            s(&path).into(),
            "--out".into(),
            s(out).into(),
            extra.into(),
        ]
    };
    let json_args = args("--json", &out);
    let (code, stdout, err) = robocal(&json_args.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(code, 0, "{err}");
    let printed: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(printed, written);
    assert!(err.is_empty(), "--json writes nothing else: {err}");
    let quiet_out = dir.path("quiet");
    let quiet_args = args("--quiet", &quiet_out);
    let (code, stdout, err) = robocal(&quiet_args.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(code, 0, "{err}");
    assert!(stdout.is_empty() && err.is_empty(), "{stdout}{err}");
    assert!(quiet_out.join("report.html").is_file());
}

#[test]
fn calibrate_with_bad_input_writes_nothing() {
    let dir = TempDir::new("calibrate-bad");
    let (cell, pairs, path) = calibrate_inputs(&dir);
    let out = dir.path("out");
    let bad_pairs = dir.file(
        "bad_pairs.csv",
        "xb,yb,zb,xo,yo,zo\n1,2,3,4,5,6\n1,2,x,4,5,6\n",
    );
    let short_pairs = dir.file("short_pairs.csv", "1,2,3,4,5,6\n1,2,3,4,5\n");
    let nan_pairs = dir.file("nan_pairs.csv", "1,2,3,4,5,6\n1,2,3,4,NaN,6\n");
    let bad_cell = dir.file("bad_cell.toml", "robot = \"indy7\"\nbogus = 1\n");
    let (_, bad_path_text, needle) = bad_paths().remove(0);
    let bad_path = dir.file("tag.csv", &bad_path_text);
    // A typo in a first field must not make the row pass for a header.
    let typo_pairs = dir.file("typo_pairs.csv", "xb,yb,zb,xo,yo,zo\n1O,2,3,4,5,6\n");
    let cases: [(&Path, &Path, &Path, &str); 7] = [
        (
            &cell,
            &typo_pairs,
            &path,
            "typo_pairs.csv:2:1: '1O' is not a number",
        ),
        (
            &cell,
            &bad_pairs,
            &path,
            "bad_pairs.csv:3:3: 'x' is not a number",
        ),
        (
            &cell,
            &short_pairs,
            &path,
            "short_pairs.csv:2:6: expected 6 fields",
        ),
        (
            &cell,
            &nan_pairs,
            &path,
            "nan_pairs.csv:2:5: yo is not a finite number",
        ),
        (&bad_cell, &pairs, &path, "bad_cell.toml"),
        (&cell, &pairs, &bad_path, &needle),
        (&cell, &dir.path("missing.csv"), &path, "missing.csv"),
    ];
    for (c, p, v, needle) in cases {
        fails(
            &[
                "calibrate",
                "--cell",
                s(c),
                "--pairs",
                s(p),
                "--path",
                s(v),
                "--out",
                s(&out),
            ],
            &[needle],
        );
        assert!(
            !out.exists(),
            "{needle}: output directory created on failure"
        );
    }
}

#[test]
fn tune_json_reports_w0_as_the_requested_quantile_and_a_tradeoff() {
    let (code, out, err) = robocal(&[
        "tune",
        "--robot",
        "indy7",
        "--samples",
        "300",
        "--percentile",
        "0.05",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    let w0 = f64_of(&doc["w0"]);
    assert!(w0 > 0.0);
    let q: Vec<(f64, f64)> = doc["w_quantiles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (f64_of(&p[0]), f64_of(&p[1])))
        .collect();
    assert!(
        q.windows(2).all(|w| w[0].0 < w[1].0 && w[0].1 <= w[1].1),
        "{q:?}"
    );
    let five = q.iter().find(|(p, _)| (*p - 0.05).abs() < 1e-12).unwrap();
    assert_eq!(five.1, w0);
    assert!(f64_of(&doc["mu0"]) > 0.0);
    let tradeoff = doc["tradeoff"].as_array().unwrap();
    assert!(!tradeoff.is_empty());
    assert!(doc["mu0_meets_joint_step"].is_boolean());
    // --path without --start-joints is a usage error.
    let dir = TempDir::new("tune");
    let path = dir.file("path.csv", &feasible_path([0.0; 3]));
    fails(
        &[
            "tune",
            "--robot",
            "indy7",
            "--samples",
            "10",
            "--path",
            s(&path),
        ],
        &["--path needs --start-joints"],
    );
}

/// The exit code the report promises: 0 feasible, 3 regenerated within the allowed deviation,
/// 1 infeasible.
fn expected_code(doc: &serde_json::Value) -> i32 {
    match (
        doc["feasible"].as_bool(),
        doc["within_max_deviation"].as_bool(),
    ) {
        (Some(true), _) => 0,
        (Some(false), Some(true)) => 3,
        _ => 1,
    }
}

#[test]
fn regenerate_keeps_the_given_start_joints_on_their_branch() {
    let dir = TempDir::new("keep-start");
    let path = dir.file(
        "path.csv",
        "x,y,z,u,v,w,move\n681.435,-69.222,411.979,-180,50,-170,L\n757.237,-55.856,623.456,-10,90,0,L\n",
    );
    let given: [f64; 6] = [10.0, -10.0, -100.0, 0.0, -20.0, 0.0];
    for extra in [&[][..], &["--allow-branch-change"][..]] {
        let out = dir.path(&format!("out{}", extra.len()));
        let mut args = vec![
            "regenerate",
            "--robot",
            "indy7",
            "--tool",
            "0,0,101,0,0,0",
            "--path",
            s(&path),
            "--start-joints",
            "10,-10,-100,0,-20,0",
            "--out",
            s(&out),
        ];
        args.extend_from_slice(extra);
        let (code, stdout, err) = robocal(&args);
        let doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap())
                .unwrap();
        assert_eq!(code, expected_code(&doc), "{stdout}{err}");
        let given_rad = doc["start_joints_given"].as_array().unwrap();
        for i in 0..6 {
            assert!((f64_of(&given_rad[i]) - given[i].to_radians()).abs() < 1e-12);
        }
        if !extra.is_empty() {
            // Allowed: the given joints pass the wrist singularity only within the allowed
            // deviation, a feasible branch exists, and the change is printed joint by joint.
            assert_eq!(code, 0, "{stdout}");
            assert_eq!(doc["branch_changed"], true, "{stdout}");
            assert!(stdout.contains("START BRANCH CHANGED"), "{stdout}");
            assert!(stdout.contains("joint 1: 10.000 -> "), "{stdout}");
            assert!(stdout.contains("joint 6: 0.000 -> "), "{stdout}");
            continue;
        }
        // Not allowed: the given joints are kept; within the allowed deviation: exit 3.
        assert_eq!(code, 3, "{stdout}{err}");
        assert_eq!(doc["branch_changed"], false, "{stdout}");
        assert!(
            stdout.contains("from the given start joints (IK branch kept)"),
            "{stdout}"
        );
        let used = doc["start_joints_used"].as_array().unwrap();
        for i in 0..6 {
            // The first waypoint is the pose of the given joints: the solve onto it moves no
            // joint by more than a hundredth of a degree.
            assert!(
                (f64_of(&used[i]) - given[i].to_radians()).abs() < 0.01_f64.to_radians(),
                "joint {}: {} rad used, {} deg given",
                i + 1,
                f64_of(&used[i]),
                given[i]
            );
        }
        let joints = std::fs::read_to_string(out.join("joints.csv")).unwrap();
        let first: Vec<f64> = joints
            .lines()
            .nth(2)
            .unwrap()
            .split(',')
            .skip(4)
            .take(6)
            .map(|v| v.parse().unwrap())
            .collect();
        for i in 0..6 {
            assert!((first[i] - given[i]).abs() < 0.01, "{first:?}");
        }
    }
}

#[test]
fn without_start_joints_the_summary_says_a_branch_was_chosen() {
    let dir = TempDir::new("no-start");
    let path = dir.file("path.csv", &feasible_path([0.0; 3]));
    let (code, out, err) = robocal(&["check", "--robot", "indy7", "--path", s(&path)]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("no start joints given; the IK branch of the first waypoint was chosen"),
        "{out}"
    );
    let (_, out, _) = robocal(&["check", "--robot", "indy7", "--path", s(&path), "--json"]);
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(doc["start_joints_given"].is_null());
    assert_eq!(doc["branch_changed"], false);
}

#[test]
fn an_unreachable_stretch_is_marked_and_the_next_waypoint_is_reached() {
    let dir = TempDir::new("stretch");
    let a = pose_of(&Q[0]);
    let b = pose_of(&Q[1]);
    let mut far = a;
    far[0] = 1500.0;
    let mut text = String::from("x,y,z,u,v,w,move\n");
    text.push_str(&row(&a, "L"));
    text.push_str(&row(&far, "L"));
    text.push_str(&row(&b, "L"));
    let path = dir.file("path.csv", &text);
    let out = dir.path("out");
    let (code, stdout, err) = robocal(&[
        "regenerate",
        "--robot",
        "indy7",
        "--path",
        s(&path),
        "--start-joints",
        START,
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 1, "{stdout}{err}");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    // The reachable waypoint after the stretch is reached.
    assert!(
        f64_of(&doc["waypoints"][2]["position_deviation_m"]) < 1e-4,
        "{stdout}"
    );
    assert_eq!(doc["waypoints"][0]["feasible"], true);
    // regenerated_path.csv marks the unreachable waypoint, and only it.
    let regen = std::fs::read_to_string(out.join("regenerated_path.csv")).unwrap();
    let lines: Vec<&str> = regen.lines().filter(|l| !l.starts_with('#')).collect();
    assert!(lines[0].ends_with(",feasible,reason"), "{}", lines[0]);
    assert!(
        lines[2].contains(",false,") && lines[2].contains("unreachable"),
        "{regen}"
    );
    assert!(lines[1].ends_with(",true,"), "{regen}");
    assert!(
        lines[3].contains(",true,") || lines[3].contains(",false,joint-jump"),
        "{regen}"
    );
    // joints.csv: the rows at the far waypoint are infeasible, unreachable.
    let joints = std::fs::read_to_string(out.join("joints.csv")).unwrap();
    let header: Vec<&str> = joints.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(&header[header.len() - 2..], ["feasible", "reason"]);
    let wp_row = joints
        .lines()
        .skip(2)
        .find(|l| l.split(',').nth(2) == Some("1"))
        .unwrap();
    assert!(
        wp_row.contains(",false,") && wp_row.contains("unreachable"),
        "{wp_row}"
    );
    let unreachable = joints.lines().filter(|l| l.contains("unreachable")).count();
    assert!(unreachable > 0);
    // A marked row is not taken for a target when the file is read back.
    let (code, _, err) = robocal(&[
        "check",
        "--robot",
        "indy7",
        "--path",
        s(&out.join("regenerated_path.csv")),
        "--start-joints",
        START,
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("feasible = false") && err.contains("regenerated_path.csv:4:"),
        "{err}"
    );
}

#[test]
fn an_unreachable_first_waypoint_is_infeasible_with_or_without_start_joints() {
    let dir = TempDir::new("first-unreachable");
    let mut text = String::from("x,y,z,u,v,w,move\n1500,40,600,137,40,150,L\n");
    text.push_str(&row(&pose_of(&Q[0]), "L"));
    let path = dir.file("path.csv", &text);
    let (code, out, err) = robocal(&["check", "--robot", "indy7", "--path", s(&path)]);
    assert_eq!(code, 1, "{out}{err}");
    let (code, out, err) = robocal(&[
        "check",
        "--robot",
        "indy7",
        "--path",
        s(&path),
        "--start-joints",
        START,
    ]);
    assert_eq!(code, 1, "{out}{err}");
}

#[test]
fn help_documents_the_exit_codes() {
    for cmd in ["check", "regenerate", "calibrate"] {
        let (code, out, _) = robocal(&[cmd, "--help"]);
        assert_eq!(code, 0);
        assert!(
            out.contains("Exit codes: 0 feasible as programmed; 3 not feasible"),
            "{cmd}: {out}"
        );
        assert!(out.contains("--allow-branch-change"), "{cmd}");
    }
}

#[test]
fn start_joints_outside_the_limits_are_named_from_1_in_the_users_units() {
    let dir = TempDir::new("start-limits");
    let path = dir.file("path.csv", &feasible_path([0.0; 3]));
    // --start-joints, degrees: joint 6 of the Indy 7 turns within +-215 deg.
    fails(
        &[
            "check",
            "--robot",
            "indy7",
            "--path",
            s(&path),
            "--start-joints",
            "10,-20,-60,10,-50,300",
        ],
        &[
            "start joint 6 (",
            "(300 deg) is outside its limits",
            "([-215, 215] deg)",
        ],
    );
    // --start-joints with --angle-unit rad: the value as typed, in rad.
    fails(
        &[
            "check",
            "--robot",
            "indy7",
            "--path",
            s(&path),
            "--angle-unit",
            "rad",
            "--start-joints",
            "0.1,-0.3,-1,0.2,-4,0.3",
        ],
        &["start joint 5 (", "= -4 rad ("],
    );
    // The cell file's start_joints (degrees).
    let (_, pairs, object_path) = calibrate_inputs(&dir);
    let cell = dir.file(
        "cell_bad_start.toml",
        "robot = \"indy7\"\nbase_from_object = [0, 0, 0, 0, 0, 0]\n\
         start_joints = [10, -20, -60, 10, -50, 300]\n\n[registration]\nmethod = \"rigid\"\n",
    );
    let out = dir.path("out");
    fails(
        &[
            "calibrate",
            "--cell",
            s(&cell),
            "--pairs",
            s(&pairs),
            "--path",
            s(&object_path),
            "--out",
            s(&out),
        ],
        &["start joint 6 (", "(300 deg) is outside its limits"],
    );
    assert!(!out.exists());
}

#[test]
fn a_path_far_beyond_the_reach_is_warned_about_before_the_run() {
    let dir = TempDir::new("far-path");
    let near = dir.file("near.csv", &feasible_path([0.0; 3]));
    let (_, _, err) = robocal(&[
        "check",
        "--robot",
        "indy7",
        "--path",
        s(&near),
        "--start-joints",
        START,
    ]);
    assert!(!err.contains("warning"), "{err}");
    // Millimetre numbers read as metres: about 600 m from the base.
    let far = dir.file(
        "far.csv",
        &format!("x,y,z,u,v,w,move\n{}", row(&pose_of(&Q[0]), "J")),
    );
    let (code, _, err) = robocal(&[
        "check",
        "--robot",
        "indy7",
        "--path",
        s(&far),
        "--length-unit",
        "m",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("warning: ")
            && err.contains("far.csv: 1 waypoint(s) lie more than 2 times the reach of indy7")
            && err.contains("the farthest, waypoint 1, is")
            && err.contains("no start configuration reaches the first waypoint")
            && err.contains("--length-unit"),
        "{err}"
    );
}

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name)
}

/// `check --cell` takes the robot, tool, start joints and what to check from the cell (its
/// `program` when it names one, else its `path`): the same report as the same set-up typed
/// as flags.
#[test]
fn check_with_a_cell_is_the_check_with_the_cells_flags() {
    let cell = example("ur5e-glue-bead/cell.toml");
    let path = example("ur5e-glue-bead/path.csv");
    let program = example("ur5e-glue-bead/glue.script");
    let cell_flags = [
        "--robot",
        "ur5e",
        "--tool",
        "0,0,150,0,0,0",
        "--start-joints",
        "0,-70,100,-120,-90,77",
        // The cell declares the glue nozzle symmetric (`tool_axis_free = true`).
        "--tool-axis-free",
        "--json",
        "-q",
    ];
    for (what, file, flag) in [
        ("program", &program, "--program"),
        ("path", &path, "--path"),
    ] {
        // The cell's program is checked; `--path` instead checks the cell's path CSV.
        let mut with_cell = vec!["check", "--cell", s(&cell), "--json", "-q"];
        if what == "path" {
            with_cell.extend(["--path", s(&path)]);
        }
        let (code_a, out_a, err_a) = robocal(&with_cell);
        assert_eq!(code_a, 0, "{what}: {err_a}");
        let mut typed = vec!["check", flag, s(file)];
        typed.extend(cell_flags);
        let (code_b, out_b, err_b) = robocal(&typed);
        assert_eq!(code_b, 0, "{what}: {err_b}");
        let a: serde_json::Value = serde_json::from_str(&out_a).unwrap();
        let b: serde_json::Value = serde_json::from_str(&out_b).unwrap();
        assert_eq!(a, b, "{what}");
        assert_eq!(a["feasible"], true, "{what}");
        assert_eq!(a["program_lines"].is_array(), what == "program", "{what}");
    }
    // Without the cell and without --tool the summary says the flange follows the path.
    let (_, out, _) = robocal(&["check", "--robot", "ur5e", "--path", s(&path), "-q"]);
    assert!(out.is_empty(), "--quiet prints nothing: {out}");
    let (_, out, _) = robocal(&["check", "--robot", "ur5e", "--path", s(&path)]);
    assert!(
        out.contains("no tool (the flange follows the path)"),
        "{out}"
    );
    let (_, out, _) = robocal(&["check", "--cell", s(&cell)]);
    assert!(!out.contains("no tool"), "{out}");
}

/// An object-frame path is placed by the cell's CAD work object; without a cell the frame
/// cannot be resolved and the flag is refused.
#[test]
fn path_frame_object_needs_the_cell_and_uses_its_work_object() {
    let path = example("ur5e-glue-bead/path.csv");
    let (code, _, err) = robocal(&[
        "check",
        "--robot",
        "ur5e",
        "--path",
        s(&path),
        "--path-frame",
        "object",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--path-frame object needs --cell"), "{err}");
    // The KUKA example's cell declares an object-frame path: regenerate from the cell alone
    // writes the same path, in the base frame, as the base-frame export of the same motions
    // (the CAD work object applied by hand).
    let dir = TempDir::new("cell-object-frame");
    let out = dir.path("out");
    let cell = example("kuka-unreachable/cell.toml");
    let (code, _, err) = robocal(&["regenerate", "--cell", s(&cell), "--out", s(&out), "-q"]);
    assert!(code == 1 || code == 0 || code == 3, "{err}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    // base_from_object = [450, -380, 180, 0, 0, 75] (mm, deg): the first desired pose in the
    // report is that frame applied to the path's first row.
    let text = std::fs::read_to_string(example("kuka-unreachable/path.csv")).unwrap();
    let first: Vec<f64> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .nth(1)
        .unwrap()
        .split(',')
        .take(3)
        .map(|v| v.trim().parse().unwrap())
        .collect();
    let (c, s75) = (75f64.to_radians().cos(), 75f64.to_radians().sin());
    let want = [
        450.0 + c * first[0] - s75 * first[1],
        -380.0 + s75 * first[0] + c * first[1],
        180.0 + first[2],
    ];
    let poses = std::fs::read_to_string(out.join("poses.csv")).unwrap();
    assert!(
        poses.starts_with("# frame: base (robot base frame)"),
        "{poses}"
    );
    let mut lines = poses.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    for (axis, w) in ["x", "y", "z"].iter().zip(want) {
        let col = header
            .iter()
            .position(|h| *h == format!("desired_{axis}_mm"))
            .unwrap();
        let got: f64 = row[col].parse().unwrap();
        assert!((got - w).abs() < 1e-6, "desired {axis}: {got} vs {w}");
    }
    assert_eq!(
        report["samples"].as_u64().unwrap() as usize,
        poses.lines().count() - 2
    );
}

/// `--frame` names a frame of a robot program: given to a run that checks or calibrates a
/// path, it is refused (exit 2, naming the flag) instead of being read and changing nothing.
#[test]
fn frame_is_refused_for_a_path_in_check_and_calibrate() {
    let dir = TempDir::new("frame-without-program");
    let (cell, pairs, path) = calibrate_inputs(&dir);
    let frame = dir.file(
        "wobj.json",
        "{\"matrix\": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}",
    );
    let spec = format!("wobj1={}", frame.display());
    let needles = ["--frame wobj1=", "this run checks a path"];
    fails(
        &[
            "check",
            "--robot",
            "indy7",
            "--path",
            s(&path),
            "--frame",
            &spec,
        ],
        &needles,
    );
    fails(
        &[
            "check",
            "--cell",
            s(&cell),
            "--path",
            s(&path),
            "--frame",
            &spec,
        ],
        &needles,
    );
    let out = dir.path("out");
    fails(
        &[
            "calibrate",
            "--cell",
            s(&cell),
            "--pairs",
            s(&pairs),
            "--path",
            s(&path),
            "--frame",
            &spec,
            "--out",
            s(&out),
        ],
        &["--frame"],
    );
    assert!(!out.exists(), "calibrate wrote {}", out.display());
}
