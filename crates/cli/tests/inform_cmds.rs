//! End-to-end: `robocal program show` and `program transform` on a Yaskawa INFORM job.
#![allow(clippy::unwrap_used)]

use crate::common;

use common::{TempDir, fixture, robocal, s};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde_json::Value;

const JOB: &str = "programs/inform/RDKWELD.JBI";

/// The written-number contract: each rewritten angle within 0.001 deg of the corrected one.
const WRITTEN_ROTATION_TOL_RAD: f64 = 3.0 * 0.001 * std::f64::consts::PI / 180.0;

fn show_json(program: &str) -> Value {
    let (code, out, err) = robocal(&["program", "show", "--program", program, "--json"]);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&out).unwrap()
}

fn pose_of(v: &Value) -> Isometry3<f64> {
    let f = |k: &str| -> Vec<f64> {
        v[k].as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (p, q) = (f("position_m"), f("quaternion_wxyz"));
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3])),
    )
}

fn write_pose(dir: &TempDir, name: &str, t: &Isometry3<f64>) -> String {
    let m = t.to_homogeneous();
    let rows: Vec<Vec<f64>> = (0..4)
        .map(|r| (0..4).map(|c| m[(r, c)]).collect())
        .collect();
    let p = dir.file(name, &serde_json::json!({ "matrix": rows }).to_string());
    s(&p).to_string()
}

fn correction() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.004, -0.0025, 0.0015),
        UnitQuaternion::from_scaled_axis(Vector3::new(0.004, -0.01, 0.015)),
    )
}

fn user2() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.9, -0.35, 0.12),
        UnitQuaternion::from_euler_angles(0.0, 0.0, 0.6),
    )
}

#[test]
fn show_reads_the_job_with_its_frames_tools_and_pulse_position() {
    let doc = show_json(&fixture(JOB));
    assert_eq!(doc["dialect"], "inform");
    let motions = doc["motions"].as_array().unwrap();
    assert_eq!(motions.len(), 7);
    assert!(
        motions[0]["target"].is_null(),
        "the pulse position is not converted"
    );
    assert_eq!(motions[1]["frame"], "USER2");
    assert_eq!(motions[1]["tool"], "TOOL1");
    assert_eq!(motions[4]["move"], "circular");
    assert!(motions[6]["frame"].is_null());
    assert_eq!(doc["not_understood"][0]["line"], 31);
    let (code, out, err) = robocal(&["program", "show", "--program", &fixture(JOB)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("inform"), "{out}");
}

#[test]
fn transform_moves_every_cartesian_target_and_writes_the_job_under_its_name() {
    let dir = TempDir::new("inform");
    let c = correction();
    let t = write_pose(&dir, "c.json", &c);
    let u = write_pose(&dir, "user2.json", &user2());
    // Without the user frame's value no motion in it is corrected: the job is written with
    // those lines unchanged, each listed with the fix, and the run exits 4 (partly corrected).
    let refused = dir.path("refused");
    let (code, stdout, err) = robocal(&[
        "program",
        "transform",
        "--program",
        &fixture(JOB),
        "--transform",
        &t,
        "--out",
        s(&refused),
    ]);
    assert_eq!(code, 4, "{err}");
    assert!(stdout.contains("PROGRAM PARTLY CORRECTED"), "{stdout}");
    assert!(stdout.contains("RDKWELD.JBI:32 "), "{stdout}");
    assert!(stdout.contains("--frame USER2=frame.json"), "{stdout}");
    let written = std::fs::read(refused.join("RDKWELD.JBI")).unwrap();
    assert_eq!(
        written,
        std::fs::read(fixture(JOB)).unwrap(),
        "nothing corrected, nothing changed"
    );
    let out = dir.path("out");
    let frame = format!("USER2={u}");
    let (code, stdout, err) = robocal(&[
        "program",
        "transform",
        "--program",
        &fixture(JOB),
        "--transform",
        &t,
        "--frame",
        &frame,
        "--scope",
        "all",
        "--out",
        s(&out),
    ]);
    // The pulse position (line 31) is never converted, so the job is partly corrected.
    assert_eq!(code, 4, "{err}");
    assert!(stdout.contains("7 target(s)/frame(s) changed"), "{stdout}");
    assert!(stdout.contains(" Rx "), "INFORM notation printed: {stdout}");
    assert!(
        stdout.contains(":31: target 'C00000: a pulse position"),
        "{stdout}"
    );
    let written = out.join("RDKWELD.JBI");
    let before = show_json(&fixture(JOB));
    let after = show_json(s(&written));
    let (mb, ma) = (
        before["motions"].as_array().unwrap(),
        after["motions"].as_array().unwrap(),
    );
    assert_eq!(mb.len(), ma.len());
    let mut checked = 0;
    for (b, a) in mb.iter().zip(ma) {
        for key in ["target", "via"] {
            if b[key].get("position_m").is_none() {
                assert_eq!(b[key], a[key]);
                continue;
            }
            let f = if b["frame"] == "USER2" {
                user2()
            } else {
                Isometry3::identity()
            };
            let want = c * f * pose_of(&b[key]);
            let got = f * pose_of(&a[key]);
            assert!(
                (want.translation.vector - got.translation.vector).norm() < 2e-6
                    && want.rotation.angle_to(&got.rotation) < WRITTEN_ROTATION_TOL_RAD,
                "line {}",
                b["line"]
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 7);
    // Frame mode: the job does not carry user frame 2; the corrected frame is printed.
    let (code, _, err) = robocal(&[
        "program",
        "transform",
        "--program",
        &fixture(JOB),
        "--transform",
        &t,
        "--frame",
        &frame,
        "--mode",
        "frame",
        "--out",
        s(&dir.path("frame")),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("targets use USER2"), "{err}");
    assert!(err.contains(" Rz "), "{err}");
}
