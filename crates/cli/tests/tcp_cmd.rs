//! End-to-end tests of `robocal tcp`: the shipped pointer example against its truth, joint
//! readings through a controller convention (FANUC's J2/J3 coupling), the pendant lines, exit
//! codes and bad input named by file and line.
#![allow(clippy::unwrap_used)]

use crate::common;
use common::{TempDir, robocal, s};

use robocal_ik::{IkConfig, IterativeSolver, LevenbergMarquardt, builtin};
use robocal_kinematics::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use robocal_kinematics::pose::{pose_from_xyzrpy, xyzrpy_from_pose};

fn example(rel: &str) -> String {
    format!(
        "{}/../../examples/tcp-pointer/{rel}",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn truth() -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(example("truth.json")).unwrap()).unwrap()
}

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn tool_pose(mm_deg: &[f64]) -> Isometry3<f64> {
    pose_from_xyzrpy([
        mm_deg[0] * 1e-3,
        mm_deg[1] * 1e-3,
        mm_deg[2] * 1e-3,
        mm_deg[3].to_radians(),
        mm_deg[4].to_radians(),
        mm_deg[5].to_radians(),
    ])
}

#[test]
fn the_pointer_example_lands_on_its_truth_within_its_bound() {
    let (code, out, err) = robocal(&["tcp", "--poses", &example("poses.csv"), "--json"]);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    let truth = truth();
    assert_eq!(doc["method"], "6point");
    let tool = numbers(&doc["tool"]);
    let expected = numbers(&truth["tool"]);
    let (found, want) = (tool_pose(&tool), tool_pose(&expected));
    let position_error_mm = (found.translation.vector - want.translation.vector).norm() * 1e3;
    let bound_mm = doc["uncertainty_95_mm"].as_f64().unwrap();
    // Six poses tilted 35 deg at 0.02 mm noise: the TCP within 0.05 mm, and within its bound.
    assert!(position_error_mm < 0.05, "{position_error_mm} mm");
    assert!(bound_mm > 0.0 && bound_mm < 0.1, "{bound_mm}");
    let angle_deg = found.rotation.angle_to(&want.rotation).to_degrees();
    let bound_deg = doc["uncertainty_95_deg"].as_f64().unwrap();
    assert!(
        angle_deg < 0.05 && bound_deg < 0.1,
        "{angle_deg} deg, bound {bound_deg}"
    );
    let point = numbers(&doc["point_base_mm"]);
    let want_point = numbers(&truth["point_base_mm"]);
    for k in 0..3 {
        assert!((point[k] - want_point[k]).abs() < 0.05, "{point:?}");
    }
    let residuals = doc["residuals_mm"].as_array().unwrap();
    assert_eq!(residuals.len(), 8);
    assert!(residuals[..6].iter().all(|r| r.as_f64().unwrap() < 0.1));
    assert!(residuals[6].is_null() && residuals[7].is_null());
    assert_eq!(numbers(&doc["lines"])[0], 4.0);
    assert!(
        doc["warnings"].as_array().unwrap().is_empty(),
        "{}",
        doc["warnings"]
    );
    assert!(
        doc["cell_tool"]
            .as_str()
            .unwrap()
            .starts_with("tool = [12.498, -3.208, 187.384")
    );
    for key in ["abb", "kuka", "fanuc", "ur"] {
        assert!(doc["notation"][key].is_string(), "{key}");
    }
}

#[test]
fn the_summary_gives_the_line_for_every_pendant() {
    let (code, out, err) = robocal(&["tcp", "--poses", &example("poses.csv")]);
    assert_eq!(code, 0, "{err}");
    for needle in [
        "tool (flange to TCP, flange frame; 6point method, 6 point rows of",
        "95 % bound: position +- ",
        "fixed point (robot base frame): x 649.997",
        "abb    tooldata tframe := [[12.498,-3.208,187.384],",
        "kuka   TOOL_DATA[n]={X 12.498, Y -3.208, Z 187.384, A 0.0050, B 15.0013",
        "fanuc  UTOOL[n] direct entry: X = 12.498 mm",
        "ur     set_tcp(p[0.012498, -0.003208, 0.187384,",
        "cell file: tool = [12.498, -3.208, 187.384, 0.0068, 15.0013, 0.0050]",
    ] {
        assert!(out.contains(needle), "missing {needle:?} in\n{out}");
    }
    // One row per pose, named by its file line.
    assert!(out.contains("\n     4  point "), "{out}");
    assert!(out.contains("\n    10  z     "), "{out}");
}

/// Joint readings as the pendant of an LR Mate 200iD shows them (J3 relative to the horizon):
/// the tool comes out right only through the model's controller convention.
#[test]
fn fanuc_joint_readings_go_through_the_j2_j3_coupling() {
    let robot = builtin("lrmate200id").unwrap();
    let tool = pose_from_xyzrpy([0.004, -0.011, 0.152, 0.0, 0.2, 0.0]);
    let q0 = [0.3, 0.4, -0.3, 0.5, -1.0, 0.2];
    let point = robot.fk_flange(&q0).unwrap() * tool;
    let mut solver = IterativeSolver::new(
        robot.clone(),
        LevenbergMarquardt::default(),
        IkConfig {
            position_tolerance_m: 1e-10,
            rotation_tolerance_rad: 1e-10,
            max_iterations: 500,
            ..IkConfig::default()
        },
    )
    .unwrap();
    let mut csv = String::from("q1,q2,q3,q4,q5,q6\n");
    for k in 0..6 {
        let azimuth = k as f64 * 1.05;
        let axis = Vector3::new(azimuth.cos(), azimuth.sin(), 0.3).normalize();
        let turned = UnitQuaternion::from_scaled_axis(axis * 0.45);
        let tcp = Isometry3::from_parts(
            Translation3::from(point.translation.vector),
            point.rotation * turned,
        );
        let target = tcp * tool.inverse();
        let sol = solver.attempt_from(&target, &q0).unwrap();
        assert!(sol.converged, "pose {k}: {:?}", sol.termination);
        let shown = robot.controller_from_model(&sol.q).unwrap();
        let row: Vec<String> = shown
            .iter()
            .map(|q| format!("{:.7}", q.to_degrees()))
            .collect();
        csv.push_str(&(row.join(",") + "\n"));
    }
    let dir = TempDir::new("tcp-fanuc");
    let file = dir.file("joints.csv", &csv);
    let (code, out, err) = robocal(&[
        "tcp",
        "--robot",
        "lrmate200id",
        "--poses",
        s(&file),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    let found = numbers(&doc["tool"]);
    let want = xyzrpy_from_pose(&tool);
    for k in 0..3 {
        assert!((found[k] - want[k] * 1e3).abs() < 1e-3, "{found:?}");
    }
    // The 4-point method keeps the given (here: the flange's) orientation.
    assert!(found[3..].iter().all(|a| a.abs() < 1e-9), "{found:?}");
    assert!(doc["uncertainty_95_deg"].is_null());
    let point_mm = numbers(&doc["point_base_mm"]);
    assert!((point_mm[2] - point.translation.vector.z * 1e3).abs() < 1e-3);

    // Without --robot the joint readings cannot be used.
    let (code, _, err) = robocal(&["tcp", "--poses", s(&file)]);
    assert_eq!(code, 2);
    assert!(
        err.contains("joints.csv: the file gives joint readings (q1..q6); --robot is needed"),
        "{err}"
    );
    // A robot with another number of joints.
    let (code, _, err) = robocal(&["tcp", "--robot", "panda", "--poses", s(&file)]);
    assert_eq!(code, 2);
    assert!(
        err.contains("6 joint columns (q1..q6), but robot 'panda' has 7 joints"),
        "{err}"
    );
}

#[test]
fn a_given_orientation_is_the_tools_for_the_four_point_method() {
    let dir = TempDir::new("tcp-given");
    let text = std::fs::read_to_string(example("poses.csv")).unwrap();
    let points: String = text
        .lines()
        .filter(|l| !l.ends_with(",z") && !l.ends_with(",x"))
        .map(|l| format!("{l}\n"))
        .collect();
    let file = dir.file("points.csv", &points);
    let (code, out, err) = robocal(&[
        "tcp",
        "--poses",
        s(&file),
        "--orientation",
        "0,15,0",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(doc["method"], "4point");
    let tool = numbers(&doc["tool"]);
    assert!(
        (tool[4] - 15.0).abs() < 1e-9 && tool[3].abs() < 1e-9,
        "{tool:?}"
    );
    // --orientation with a method that measures it is refused.
    let (code, _, err) = robocal(&[
        "tcp",
        "--poses",
        &example("poses.csv"),
        "--orientation",
        "0,0,0",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--orientation is for the 4-point method"),
        "{err}"
    );
    // The 4-point method asked for on a file with z and x rows.
    let (code, _, err) = robocal(&[
        "tcp",
        "--poses",
        &example("poses.csv"),
        "--method",
        "4point",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("poses.csv: line 10 (z row): the 4point method does not use z rows"),
        "{err}"
    );
}

#[test]
fn poses_that_cannot_determine_the_tcp_exit_2_with_the_pose_to_add() {
    let dir = TempDir::new("tcp-similar");
    // Six poses turned about the flange's z only: the TCP's z is undetermined.
    let mut csv = String::from("x,y,z,u,v,w\n");
    for k in 0..6 {
        let w = -60.0 + 25.0 * k as f64;
        let flange = pose_from_xyzrpy([0.6, 0.1, 0.4, std::f64::consts::PI, 0.0, w.to_radians()]);
        let tip = flange * Translation3::new(0.01, 0.0, 0.15);
        let shift = Vector3::new(0.61, 0.1, 0.25) - tip.translation.vector;
        let f = Isometry3::from_parts(
            Translation3::from(flange.translation.vector + shift),
            flange.rotation,
        );
        let v = xyzrpy_from_pose(&f);
        csv.push_str(&format!(
            "{:.4},{:.4},{:.4},{:.5},{:.5},{:.5}\n",
            v[0] * 1e3,
            v[1] * 1e3,
            v[2] * 1e3,
            v[3].to_degrees(),
            v[4].to_degrees(),
            v[5].to_degrees()
        ));
    }
    let file = dir.file("similar.csv", &csv);
    let (code, out, err) = robocal(&["tcp", "--poses", s(&file)]);
    assert_eq!(code, 2, "{out}");
    assert!(err.contains("the poses cannot determine the TCP"), "{err}");
    assert!(
        err.contains("add a pose turned by 30 deg or more from the others about the flange's"),
        "{err}"
    );
}

#[test]
fn bad_files_are_named_with_line_and_column() {
    let dir = TempDir::new("tcp-bad");
    let cases: [(&str, &str); 5] = [
        (
            "x,y,z,u,v,w,role\n1,2,3,4,5,6,tip\n",
            "bad.csv:2:7: role: unknown role 'tip'",
        ),
        (
            "x,y,z,u,v,w\n1,2,3,4,5,nan\n",
            "bad.csv:2:6: w is not a finite number",
        ),
        ("q1,q2,q4\n1,2,3\n", "bad.csv:1:3: column 'q4'"),
        (
            "x,y,z,u,v,w,role\n1,2,3,4,5,6,z\n1,2,3,4,5,6,\n",
            "bad.csv: line 2 (z row): a z row needs a point row above it",
        ),
        (
            "x,y,z,u,v,w\n1,2,3,4,5,6\n",
            "bad.csv: 4point tool calibration needs at least 4 point rows, got 1",
        ),
    ];
    for (text, want) in cases {
        let file = dir.file("bad.csv", text);
        let (code, _, err) = robocal(&["tcp", "--poses", s(&file)]);
        assert_eq!(code, 2, "{text:?}");
        assert!(err.contains(want), "{text:?}: {err}");
    }
    let (code, _, err) = robocal(&[
        "tcp",
        "--poses",
        &example("poses.csv"),
        "--method",
        "3point",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--method: unknown method '3point' (expected 4point, 5point or 6point)"),
        "{err}"
    );
    let (code, _, err) = robocal(&["tcp", "--poses", s(&dir.0.join("missing.csv"))]);
    assert_eq!(code, 2);
    assert!(err.contains("missing.csv"), "{err}");
}

/// The rows of a CSV output (comment lines skipped): header and rows of cells.
fn csv_rows(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (header, rows)
}

fn column(header: &[String], name: &str) -> usize {
    header.iter().position(|h| h == name).unwrap()
}

/// `calibrate` of the example cell: the tool is calibrated from its `[tcp]` poses first,
/// lands within its bound of the truth, and is the tool the check used.
#[test]
fn calibrate_with_a_tcp_section_calibrates_the_tool_first_and_uses_it() {
    let dir = TempDir::new("tcp-cell");
    let out = dir.0.join("out");
    let (code, stdout, stderr) = robocal(&[
        "calibrate",
        "--cell",
        &example("cell.toml"),
        "--out",
        s(&out),
    ]);
    assert!(code == 0 || code == 3, "{code}\n{stdout}\n{stderr}");
    // The run says both tools and which it used, and warns about the drawing's.
    assert!(
        stdout.starts_with("tool calibrated from ") && stdout.contains("6point method, 8 poses"),
        "{stdout}"
    );
    assert!(
        stdout.contains(
            "  the cell's `tool` states [12.500, -3.200, 182.400, 0.0000, 15.0000, 0.0000]"
        ),
        "{stdout}"
    );
    assert!(
        stdout.contains("  used: the calibrated tool [12.498, -3.208, 187.384,"),
        "{stdout}"
    );
    assert!(
        stderr.contains(
            "warning: the cell's `tool` [12.500, -3.200, 182.400, 0.0000, 15.0000, 0.0000] (mm, \
             deg) differs from the tool calibrated from "
        ) && stderr.contains("poses.csv [12.498, -3.208, 187.384,"),
        "{stderr}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let tcp = &report["tcp"];
    assert_eq!(tcp["used"], "calibrated");
    assert_eq!(tcp["method"], "6point");
    assert_eq!(tcp["tool"], tcp["calibrated_tool"]);
    assert_eq!(numbers(&tcp["stated_tool_mm_deg"])[2], 182.4);
    // Within its 95 % bound of the truth (position and orientation).
    let tool = numbers(&tcp["tool"]);
    let found = pose_from_xyzrpy([tool[0], tool[1], tool[2], tool[3], tool[4], tool[5]]);
    let want = tool_pose(&numbers(&truth()["tool"]));
    let error_m = (found.translation.vector - want.translation.vector).norm();
    let bound_m = tcp["uncertainty_95_m"].as_f64().unwrap();
    assert!(error_m < bound_m, "{error_m} m, bound {bound_m} m");
    let angle = found.rotation.angle_to(&want.rotation);
    assert!(
        angle < tcp["uncertainty_95_rad"].as_f64().unwrap(),
        "{angle}"
    );
    assert_eq!(
        numbers(&tcp["lines"]),
        [4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0]
    );
    assert_eq!(tcp["residuals_m"].as_array().unwrap().len(), 8);
    let warnings = tcp["warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    // ... and in the calibration's warnings, beside the work object's registration.
    assert_eq!(report["calibration"]["warnings"][0], warnings[0]);
    // Downstream: the check's joints put the calibrated TCP on the desired poses (the drawing's
    // tool would be 5 mm off).
    let robot = builtin("ur5e").unwrap();
    let calibrated = robot.clone().with_tool(found).unwrap();
    let drawing = robot
        .with_tool(tool_pose(&[12.5, -3.2, 182.4, 0.0, 15.0, 0.0]))
        .unwrap();
    let (jh, joints) = csv_rows(&std::fs::read_to_string(out.join("joints.csv")).unwrap());
    let (ph, poses) = csv_rows(&std::fs::read_to_string(out.join("poses.csv")).unwrap());
    assert_eq!(joints.len(), poses.len());
    let q_cols: Vec<usize> = (0..jh.len()).filter(|&k| jh[k].ends_with("_deg")).collect();
    assert_eq!(q_cols.len(), 6);
    let d = ["desired_x_mm", "desired_y_mm", "desired_z_mm"].map(|c| column(&ph, c));
    for (j, p) in joints.iter().zip(&poses).step_by(10) {
        let q: Vec<f64> = q_cols
            .iter()
            .map(|&k| j[k].parse::<f64>().unwrap().to_radians())
            .collect();
        let desired = [0, 1, 2].map(|k| p[d[k]].parse::<f64>().unwrap() * 1e-3);
        let gap = |r: &robocal_kinematics::Robot| {
            let t = r.fk(&q).unwrap().translation.vector;
            ((t.x - desired[0]).powi(2) + (t.y - desired[1]).powi(2) + (t.z - desired[2]).powi(2))
                .sqrt()
        };
        assert!(gap(&calibrated) < 1e-5, "{} m", gap(&calibrated));
        assert!(gap(&drawing) > 4e-3, "{} m", gap(&drawing));
    }
    // The human report has the section, beside the work object's.
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let tool_at = md.find("Tool (TCP) calibration").unwrap();
    let object_at = md.find("How the work object moved").unwrap();
    assert!(tool_at < object_at);
    assert!(
        md[tool_at..object_at].contains("This run used the calibrated tool"),
        "{md}"
    );
    assert!(
        std::fs::read_to_string(out.join("report.html"))
            .unwrap()
            .contains("Tool (TCP) calibration")
    );
}

/// Poses that cannot determine the TCP stop `calibrate` with exit 2 and the reason, and
/// nothing is written.
#[test]
fn calibrate_stops_when_the_tcp_cannot_be_determined() {
    let dir = TempDir::new("tcp-cell-bad");
    let poses = std::fs::read_to_string(example("poses.csv")).unwrap();
    // Only the first point row, repeated: no orientation spread.
    let first = poses
        .lines()
        .find(|l| l.ends_with(",point"))
        .unwrap()
        .to_string();
    dir.file(
        "poses.csv",
        &format!("x,y,z,u,v,w,role\n{first}\n{first}\n{first}\n{first}\n"),
    );
    for name in ["pairs.csv", "path.csv"] {
        dir.file(name, &std::fs::read_to_string(example(name)).unwrap());
    }
    let cell = std::fs::read_to_string(example("cell.toml"))
        .unwrap()
        .replace("method = \"6point\"", "method = \"4point\"");
    let cell_file = dir.file("cell.toml", &cell);
    let out = dir.0.join("out");
    let (code, _, err) = robocal(&["calibrate", "--cell", s(&cell_file), "--out", s(&out)]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("poses.csv: the poses cannot determine the TCP"),
        "{err}"
    );
    assert!(!out.exists());
    // A poses file that is not there is named.
    let cell_file = dir.file("cell.toml", &cell.replace("poses.csv", "missing.csv"));
    let (code, _, err) = robocal(&["calibrate", "--cell", s(&cell_file), "--out", s(&out)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("missing.csv"), "{err}");
}
