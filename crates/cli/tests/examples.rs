//! Every cell under `examples/` run through `robocal calibrate --cell <cell> --out <dir>` as
//! its README says: the verdict is the one its README states, the corrected path lands on
//! the known real work object (`truth_path.csv`) within what the measurement noise allows, and
//! so does the corrected program written into `--out`, read back two ways: by the programs
//! crate's reader and by an independent parse of its numbers in this file.
#![allow(clippy::unwrap_used)]

use crate::common;

use common::{TempDir, robocal, s};
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// Position tolerance: four times the largest stated noise (0.05 mm) of the examples.
const POSITION_TOL_MM: f64 = 0.2;
/// Rotation tolerance between corrected and true poses, degrees.
const ROTATION_TOL_DEG: f64 = 0.05;

fn example_dir(name: &str) -> String {
    format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[derive(Debug, PartialEq)]
enum Verdict {
    Feasible,
    Regenerated,
    Infeasible,
}

/// The verdict the example's README promises (`**Expected verdict: ...`).
fn expected_verdict(name: &str) -> Verdict {
    let readme = std::fs::read_to_string(format!("{}/README.md", example_dir(name))).unwrap();
    let line = readme
        .lines()
        .find(|l| l.starts_with("**Expected verdict:"))
        .unwrap_or_else(|| panic!("{name}: README states no expected verdict"));
    let text = line.trim_start_matches("**Expected verdict:").trim();
    if text.starts_with("FEASIBLE") {
        Verdict::Feasible
    } else if text.starts_with("NOT FEASIBLE as programmed, regenerated") {
        Verdict::Regenerated
    } else if text.starts_with("INFEASIBLE") {
        Verdict::Infeasible
    } else {
        panic!("{name}: unknown verdict '{text}'")
    }
}

/// Data rows of a path CSV: the six pose numbers (mm, deg) and the remaining cells.
fn read_rows(file: &str) -> Vec<([f64; 6], Vec<String>)> {
    let text = std::fs::read_to_string(file).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .skip(1)
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            let mut p = [0.0; 6];
            for (i, v) in p.iter_mut().enumerate() {
                *v = cells[i].trim().parse().unwrap();
            }
            (p, cells[6..].iter().map(|c| c.trim().to_string()).collect())
        })
        .collect()
}

/// R = Rz(w) Ry(v) Rx(u), built axis by axis (independent of the code under test).
fn rotation(p: &[f64; 6]) -> Rotation3<f64> {
    let (u, v, w) = (p[3].to_radians(), p[4].to_radians(), p[5].to_radians());
    Rotation3::from_axis_angle(&Vector3::z_axis(), w)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), v)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), u)
}

/// Largest position (mm) and rotation (deg) difference between corresponding rows.
fn worst_difference(a: &[([f64; 6], Vec<String>)], b: &[([f64; 6], Vec<String>)]) -> (f64, f64) {
    assert_eq!(a.len(), b.len(), "row counts differ");
    let mut worst = (0.0_f64, 0.0_f64);
    for ((p, _), (q, _)) in a.iter().zip(b) {
        let d = Vector3::new(p[0] - q[0], p[1] - q[1], p[2] - q[2]).norm();
        let r = (rotation(p).inverse() * rotation(q)).angle().to_degrees();
        worst = (worst.0.max(d), worst.1.max(r));
    }
    worst
}

/// The example's program file (the cell's `program`) and its KRL `.dat`, if any.
fn program_name(name: &str) -> String {
    let cell = std::fs::read_to_string(format!("{}/cell.toml", example_dir(name))).unwrap();
    let line = cell
        .lines()
        .find(|l| l.starts_with("program"))
        .unwrap_or_else(|| panic!("{name}: the cell names no program"));
    line.split('"').nth(1).unwrap().to_string()
}

/// A pose row (mm, deg, R = Rz(w) Ry(v) Rx(u)) of an isometry (m).
fn row_of(p: &Isometry3<f64>) -> [f64; 6] {
    let (u, v, w) = p.rotation.euler_angles();
    let t = p.translation.vector * 1e3;
    [
        t.x,
        t.y,
        t.z,
        u.to_degrees(),
        v.to_degrees(),
        w.to_degrees(),
    ]
}

/// The numbers between `open` and the matching `close` after `from` in `text`.
fn numbers_in(text: &str, open: char, close: char) -> Vec<f64> {
    let start = text.find(open).unwrap() + 1;
    let end = start + text[start..].find(close).unwrap();
    text[start..end]
        .split(',')
        .map(|c| {
            let c = c
                .trim()
                .trim_start_matches(|ch: char| ch.is_ascii_alphabetic())
                .trim();
            c.parse::<f64>().unwrap()
        })
        .collect()
}

/// KUKA `{X, Y, Z, A, B, C}` (mm, deg; R = Rz(A) Ry(B) Rx(C)) as an isometry, m.
fn kuka_pose(v: &[f64]) -> Isometry3<f64> {
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), v[3].to_radians())
        * Rotation3::from_axis_angle(&Vector3::y_axis(), v[4].to_radians())
        * Rotation3::from_axis_angle(&Vector3::x_axis(), v[5].to_radians());
    Isometry3::from_parts(
        Translation3::new(v[0] * 1e-3, v[1] * 1e-3, v[2] * 1e-3),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// The Cartesian targets of a written program, robot base frame, parsed here from the text
/// alone: URScript `p[x, y, z, rx, ry, rz]` (m, rotation vector) of every `movej`/`movel`;
/// KRL `PTP`/`LIN` names looked up in the `.dat`, placed by the `$BASE` of the `.src`.
fn independent_targets(dir: &std::path::Path, file: &str) -> Vec<[f64; 6]> {
    let text = std::fs::read_to_string(dir.join(file)).unwrap();
    if file.ends_with(".script") {
        return text
            .lines()
            .map(str::trim_start)
            .filter(|l| l.starts_with("movej(p[") || l.starts_with("movel(p["))
            .map(|l| {
                let v = numbers_in(l, '[', ']');
                let r = Rotation3::new(Vector3::new(v[3], v[4], v[5]));
                row_of(&Isometry3::from_parts(
                    Translation3::new(v[0], v[1], v[2]),
                    UnitQuaternion::from_rotation_matrix(&r),
                ))
            })
            .collect();
    }
    let dat = std::fs::read_to_string(dir.join(file.replace(".src", ".dat"))).unwrap();
    let base_line = text.lines().find(|l| l.starts_with("$BASE")).unwrap();
    let base = if base_line.contains("$NULLFRAME") {
        Isometry3::identity()
    } else {
        kuka_pose(&numbers_in(base_line, '{', '}'))
    };
    text.lines()
        .filter(|l| l.starts_with("PTP ") || l.starts_with("LIN "))
        .map(|l| {
            let target = l.split_whitespace().nth(1).unwrap();
            let decl = dat
                .lines()
                .find(|d| d.contains(&format!(" {target}={{")))
                .unwrap_or_else(|| panic!("{target} not declared"));
            row_of(&(base * kuka_pose(&numbers_in(decl, '{', '}'))))
        })
        .collect()
}

/// The Cartesian targets of a written program read by the programs crate, robot base frame.
fn crate_targets(dir: &std::path::Path, file: &str) -> Vec<[f64; 6]> {
    let program = robocal_programs::load_program(&dir.join(file), None).unwrap();
    let (motions, _) =
        robocal_programs::base_path(&program, &std::collections::HashMap::new(), None).unwrap();
    motions
        .iter()
        .filter(|m| m.joints.is_none())
        .map(|m| row_of(&m.pose.unwrap()))
        .collect()
}

/// The corrected program in `out/` lands on the real object: its Cartesian targets, in
/// order, are the rows of `truth_path.csv` (both readers), within `tol_mm` / `tol_deg`.
fn check_written_program(name: &str, dir: &TempDir, tol_mm: f64, tol_deg: f64) {
    let file = program_name(name);
    let out = dir.path("out");
    assert!(
        out.join(&file).is_file(),
        "{name}: no corrected {file} in --out"
    );
    let truth = read_rows(&format!("{}/truth_path.csv", example_dir(name)));
    for (reader, rows) in [
        ("programs crate", crate_targets(&out, &file)),
        ("independent parse", independent_targets(&out, &file)),
    ] {
        let rows: Vec<([f64; 6], Vec<String>)> =
            rows.into_iter().map(|r| (r, Vec::new())).collect();
        let (dp, dr) = worst_difference(&rows, &truth);
        assert!(
            dp < tol_mm && dr < tol_deg,
            "{name}: written {file} ({reader}) is {dp:.3} mm / {dr:.4} deg from the real object"
        );
    }
    let report = report(dir);
    let written = &report["written_program"];
    assert_eq!(written["checked_again"], true, "{written}");
    assert_eq!(written["agrees"], true, "{written}");
}

fn report(dir: &TempDir) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.path("out/report.json")).unwrap()).unwrap()
}

fn verdict_of(report: &serde_json::Value) -> Verdict {
    if report["feasible"].as_bool().unwrap() {
        Verdict::Feasible
    } else if report["within_max_deviation"].as_bool().unwrap() {
        Verdict::Regenerated
    } else {
        Verdict::Infeasible
    }
}

/// Runs one example as its README does and checks verdict, frame and placement.
fn run_example(name: &str, pairs_override: Option<&str>) -> (TempDir, String) {
    let out = TempDir::new(name);
    let cell = format!("{}/cell.toml", example_dir(name));
    let dir = out.path("out");
    // The cells' start joints are where the robot is: keep them (the READMEs' verdicts are
    // for the robot's actual configuration, not for another IK branch).
    let mut args = vec!["calibrate", "--cell", &cell, "--out", s(&dir)];
    if let Some(p) = pairs_override {
        args.extend(["--pairs", p]);
    }
    let (code, stdout, stderr) = robocal(&args);
    assert!(
        code == 0 || code == 1 || code == 3,
        "{name}: exit {code}\n{stdout}\n{stderr}"
    );
    (out, stdout)
}

fn check_example(name: &str) {
    let (dir, stdout) = run_example(name, None);
    let report = report(&dir);
    assert_eq!(
        verdict_of(&report),
        expected_verdict(name),
        "{name}:\n{stdout}"
    );
    assert_eq!(report["frame"], "base");
    assert!(
        stdout.contains("registered the real work object"),
        "{stdout}"
    );
    let corrected = read_rows(s(&dir.path("out/corrected_path.csv")));
    let truth = read_rows(&format!("{}/truth_path.csv", example_dir(name)));
    let input = read_rows(&format!("{}/path.csv", example_dir(name)));
    // Every column beyond the pose (move, tag, speed) is carried through.
    for (c, i) in corrected.iter().zip(&input) {
        assert_eq!(c.1, i.1, "{name}: columns after the pose changed");
    }
    let (dp, dr) = worst_difference(&corrected, &truth);
    assert!(
        dp < POSITION_TOL_MM && dr < ROTATION_TOL_DEG,
        "{name}: corrected path {dp:.3} mm / {dr:.4} deg from the real object"
    );
    let head = std::fs::read_to_string(dir.path("out/corrected_path.csv")).unwrap();
    assert!(head.starts_with("# frame: base"), "{head}");
    check_written_program(name, &dir, POSITION_TOL_MM, ROTATION_TOL_DEG);
}

#[test]
fn ur5e_glue_bead_is_feasible_on_the_real_plate() {
    check_example("ur5e-glue-bead");
}

#[test]
fn indy7_wrist_singularity_is_regenerated_on_the_real_object() {
    check_example("indy7-wrist-singularity");
}

#[test]
fn kuka_unreachable_is_infeasible_and_flags_its_outlier() {
    let name = "kuka-unreachable";
    let (dir, stdout) = run_example(name, None);
    let biased_report = report(&dir);
    assert_eq!(
        verdict_of(&biased_report),
        expected_verdict(name),
        "{stdout}"
    );
    let outliers = biased_report["calibration"]["outliers"].to_string();
    assert_ne!(outliers, "[]", "pair 5 is not flagged: {outliers}");
    // With the planted outlier the fit is biased (the README says up to 0.9 mm) ...
    let truth = read_rows(&format!("{}/truth_path.csv", example_dir(name)));
    let biased = read_rows(s(&dir.path("out/corrected_path.csv")));
    let (dp_biased, _) = worst_difference(&biased, &truth);
    assert!(dp_biased > POSITION_TOL_MM, "{dp_biased}");
    // ... and without it (the README's advice) the corrected path is on the real rail.
    let scratch = TempDir::new("kuka-pairs");
    let pairs = std::fs::read_to_string(format!("{}/pairs.csv", example_dir(name))).unwrap();
    let mut data = 0;
    let kept: Vec<&str> = pairs
        .lines()
        .filter(|l| {
            let is_data =
                !l.starts_with('#') && l.starts_with(|c: char| c == '-' || c.is_ascii_digit());
            if is_data {
                data += 1;
            }
            !(is_data && data == 5)
        })
        .collect();
    let file = scratch.file("pairs.csv", &(kept.join("\n") + "\n"));
    let (dir, _) = run_example(name, Some(s(&file)));
    assert_eq!(verdict_of(&report(&dir)), Verdict::Infeasible);
    let corrected = read_rows(s(&dir.path("out/corrected_path.csv")));
    let (dp, dr) = worst_difference(&corrected, &truth);
    assert!(
        dp < POSITION_TOL_MM && dr < ROTATION_TOL_DEG,
        "{dp:.3} mm / {dr:.4} deg"
    );
    // The corrected deburr.src/.dat lands on the real rail too; the far end stays out of
    // reach, and the written program's own check says so.
    check_written_program(name, &dir, POSITION_TOL_MM, ROTATION_TOL_DEG);
    assert_eq!(report(&dir)["written_program"]["verdict"], "infeasible");
}

/// The manual chain `register` -> `compose` -> `transform` gives the corrected path of
/// `calibrate` on the same inputs (a base-frame path).
#[test]
fn manual_chain_matches_calibrate() {
    let name = "ur5e-glue-bead";
    let dir = example_dir(name);
    let scratch = TempDir::new("chain");
    let real = scratch.path("base_from_real.json");
    let pairs = format!("{dir}/pairs.csv");
    let (code, _, err) = robocal(&["register", "--pairs", &pairs, "--out", s(&real)]);
    assert_eq!(code, 0, "{err}");
    // The cell's base_from_object = (-620, -180, 15) mm, Rz(12 deg), built independently.
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), 12.0_f64.to_radians());
    let m = r.matrix();
    let virt = scratch.file(
        "base_from_virtual.json",
        &format!(
            "{{\"matrix\": [[{},{},{},-0.62],[{},{},{},-0.18],[{},{},{},0.015],[0,0,0,1]]}}",
            m[(0, 0)],
            m[(0, 1)],
            m[(0, 2)],
            m[(1, 0)],
            m[(1, 1)],
            m[(1, 2)],
            m[(2, 0)],
            m[(2, 1)],
            m[(2, 2)]
        ),
    );
    let correction = scratch.path("correction.json");
    let (code, _, err) = robocal(&[
        "compose",
        "--base-from-real",
        s(&real),
        "--base-from-virtual",
        s(&virt),
        "--out",
        s(&correction),
    ]);
    assert_eq!(code, 0, "{err}");
    let moved = scratch.path("real_path.csv");
    let path = format!("{dir}/path.csv");
    let (code, _, err) = robocal(&[
        "transform",
        "--path",
        &path,
        "--transform",
        s(&correction),
        "--out",
        s(&moved),
    ]);
    assert_eq!(code, 0, "{err}");
    let (out, _) = run_example(name, None);
    let calibrated = read_rows(s(&out.path("out/corrected_path.csv")));
    let manual = read_rows(s(&moved));
    for (c, m) in calibrated.iter().zip(&manual) {
        assert_eq!(c.1, m.1, "columns after the pose differ");
    }
    let (dp, dr) = worst_difference(&calibrated, &manual);
    // 1e-9 m = 1e-6 mm.
    assert!(dp < 1e-6 && dr < 1e-6, "{dp:e} mm / {dr:e} deg");
}

/// Every corrected motion of a calibrated program carries the error bar of its corrected end
/// point in report.json `program.motions[i]` (SI), the same as its waypoint's, and the line
/// table shows it per line.
#[test]
fn corrected_program_motions_carry_their_error_bars() {
    let name = "ur5e-glue-bead";
    let (dir, stdout) = run_example(name, None);
    let report = report(&dir);
    let motions = report["program"]["motions"].as_array().unwrap();
    let lines = report["program_lines"].as_array().unwrap();
    let waypoints = report["waypoints"].as_array().unwrap();
    let mut corrected = 0;
    for m in motions {
        let verdict = m["verdict"].as_str().unwrap();
        if verdict != "corrected" && verdict != "corrected_through_frame" {
            assert!(m.get("uncertainty_95_m").is_none(), "{m}");
            continue;
        }
        corrected += 1;
        let bound_m = m["uncertainty_95_m"].as_f64().unwrap();
        let bound_rad = m["uncertainty_95_rad"].as_f64().unwrap();
        assert!(bound_m > 0.0 && bound_m < 1e-3, "{m}");
        assert!(bound_rad > 0.0 && bound_rad < 0.01, "{m}");
        // The bound of the waypoint at the motion's end, found through the per-line verdicts.
        let line = lines
            .iter()
            .find(|l| l["motion"] == m["motion"])
            .unwrap_or_else(|| panic!("no line verdict for {m}"));
        let w = &waypoints[line["waypoint"].as_u64().unwrap() as usize];
        assert_eq!(w["uncertainty_95_m"].as_f64().unwrap(), bound_m);
        assert_eq!(w["uncertainty_95_rad"].as_f64().unwrap(), bound_rad);
        assert_eq!(w["extrapolated"], m["extrapolated"]);
        assert!(
            (line["uncertainty_95_mm"].as_f64().unwrap() - bound_m * 1e3).abs() < 1e-12,
            "{line}"
        );
    }
    assert!(corrected >= 4, "{corrected} corrected motions");
    // One line of the table per corrected motion names its bound.
    let with_bound = stdout
        .lines()
        .filter(|l| l.contains(" max deviation ") && l.contains("  95 % bound "))
        .count();
    assert!(
        with_bound >= corrected,
        "{with_bound} of {corrected}:\n{stdout}"
    );
}
