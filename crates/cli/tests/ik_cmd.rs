//! End-to-end tests of `robocal ik`: single targets and CSV batches, with every solution
//! re-checked by `robocal fk` (an independent code path through the binary).
#![allow(clippy::unwrap_used)]

use crate::common;
use common::{TempDir, robocal, s};

use std::path::Path;

/// FK through the binary: (position m, 3x3 rotation, rpy deg).
fn fk(q_deg: &[f64]) -> ([f64; 3], [[f64; 3]; 3], [f64; 3]) {
    let q: Vec<String> = q_deg.iter().map(|v| format!("{v}")).collect();
    let (code, out, err) = robocal(&["fk", "--robot", "indy7", "--joints", &q.join(","), "--json"]);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    let mut r = [[0.0; 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = f(&doc["matrix"][i][j]);
        }
    }
    (
        [0, 1, 2].map(|k| f(&doc["position_m"][k])),
        r,
        [0, 1, 2].map(|k| f(&doc["rpy_deg"][k])),
    )
}

/// The target `x,y,z,u,v,w` (mm, deg) of the flange at `q_deg`.
fn target_of(q_deg: &[f64]) -> String {
    let (p, _, rpy) = fk(q_deg);
    format!(
        "{},{},{},{},{},{}",
        p[0] * 1e3,
        p[1] * 1e3,
        p[2] * 1e3,
        rpy[0],
        rpy[1],
        rpy[2]
    )
}

/// Position (m) and rotation (Frobenius of the matrix difference) distance between the FK of
/// two joint vectors.
fn fk_distance(a_deg: &[f64], b_deg: &[f64]) -> (f64, f64) {
    let (pa, ra, _) = fk(a_deg);
    let (pb, rb, _) = fk(b_deg);
    let dp = (0..3).map(|k| (pa[k] - pb[k]).powi(2)).sum::<f64>().sqrt();
    let dr = (0..3)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .map(|(i, j)| (ra[i][j] - rb[i][j]).powi(2))
        .sum::<f64>()
        .sqrt();
    (dp, dr)
}

const Q_A: [f64; 6] = [10.0, -20.0, -60.0, 10.0, -50.0, 20.0];
const Q_B: [f64; 6] = [-35.0, 15.0, -80.0, 30.0, 60.0, -40.0];
const UNREACHABLE: &str = "3000,0,600,146,40,154";

fn json_f64s(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn single_target_json_has_the_documented_keys_and_fk_of_the_answer_hits_the_target() {
    let target = target_of(&Q_A);
    let (code, out, err) = robocal(&["ik", "--robot", "indy7", "--target", &target, "--json"]);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in [
        "solver",
        "converged",
        "q_deg",
        "q_rad",
        "position_error_m",
        "rotation_error_rad",
        "iterations",
        "restarts",
        "time_ns",
    ] {
        assert!(doc.get(key).is_some(), "missing {key}: {out}");
    }
    assert_eq!(doc["solver"], "global");
    assert_eq!(doc["converged"], true);
    let q = json_f64s(&doc["q_deg"]);
    let q_rad = json_f64s(&doc["q_rad"]);
    assert_eq!(q.len(), 6);
    for (d, r) in q.iter().zip(&q_rad) {
        assert!((d.to_radians() - r).abs() < 1e-12);
    }
    assert!(doc["position_error_m"].as_f64().unwrap() <= 1e-6);
    assert!(doc["rotation_error_rad"].as_f64().unwrap() <= 1e-6);
    // Independent re-check: the FK of the answer is the FK of the joints the target came from
    // (a different IK branch is fine; the pose must agree).
    let (dp, dr) = fk_distance(&q, &Q_A);
    assert!(dp < 2e-6 && dr < 2e-6, "dp {dp}, dr {dr}");
}

#[test]
fn single_target_in_metres_and_radians_with_a_seed_and_a_local_solver() {
    let (p, _, rpy) = fk(&Q_B);
    let target = format!(
        "{},{},{},{},{},{}",
        p[0],
        p[1],
        p[2],
        rpy[0].to_radians(),
        rpy[1].to_radians(),
        rpy[2].to_radians()
    );
    // Seed a few degrees away from the answer, in radians.
    let seed: Vec<String> = Q_B
        .iter()
        .map(|v| format!("{}", (v + 3.0_f64).to_radians()))
        .collect();
    let (code, out, err) = robocal(&[
        "ik",
        "--robot",
        "indy7",
        "--target",
        &target,
        "--length-unit",
        "m",
        "--angle-unit",
        "rad",
        "--seed",
        &seed.join(","),
        "--solver",
        "dls",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(doc["solver"], "dls");
    assert_eq!(doc["restarts"], 0);
    let q = json_f64s(&doc["q_deg"]);
    // A local solver from a close seed stays on the seed's branch.
    for (a, b) in q.iter().zip(&Q_B) {
        assert!((a - b).abs() < 1e-3, "{q:?}");
    }
    let (dp, dr) = fk_distance(&q, &Q_B);
    assert!(dp < 2e-6 && dr < 2e-6, "dp {dp}, dr {dr}");
}

#[test]
fn unreachable_single_target_exits_1_and_still_reports_the_best_attempt() {
    let (code, out, err) = robocal(&["ik", "--robot", "indy7", "--target", UNREACHABLE, "--json"]);
    assert_eq!(code, 1, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(doc["converged"], false);
    // The target is 3 m out, the Indy 7 reaches about 0.9 m.
    assert!(doc["position_error_m"].as_f64().unwrap() > 1.0);
    assert_eq!(json_f64s(&doc["q_deg"]).len(), 6);
    // Human output says so too.
    let (code, out, _) = robocal(&["ik", "--robot", "indy7", "--target", UNREACHABLE]);
    assert_eq!(code, 1);
    assert!(out.contains("NOT converged"), "{out}");
}

const RESULTS_HEADER: &str =
    "q1,q2,q3,q4,q5,q6,converged,position_error_m,rotation_error_rad,iterations,restarts,time_ns";

/// Parses a results CSV into (header, rows of fields).
fn read_results(path: &Path) -> (String, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    let rows = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (header, rows)
}

#[test]
fn batch_writes_one_row_per_target_in_order_also_for_failures() {
    let dir = TempDir::new("batch");
    let targets = dir.file(
        "targets.csv",
        &format!(
            "x,y,z,u,v,w\n{}\n{UNREACHABLE}\n{}\n",
            target_of(&Q_A),
            target_of(&Q_B)
        ),
    );
    let out = dir.path("results.csv");
    let (code, _, err) = robocal(&[
        "ik",
        "--robot",
        "indy7",
        "--targets",
        s(&targets),
        "--out",
        s(&out),
    ]);
    // One target failed: exit 1, the file is written all the same.
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("3 targets, 2 solved, 1 not solved"), "{err}");
    let (header, rows) = read_results(&out);
    assert_eq!(header, RESULTS_HEADER);
    assert_eq!(rows.len(), 3);
    for row in &rows {
        assert_eq!(row.len(), 12, "{row:?}");
        for f in &row[..6] {
            assert!(f.parse::<f64>().unwrap().is_finite());
        }
        for f in &row[7..] {
            assert!(f.parse::<f64>().is_ok(), "{row:?}");
        }
        assert!(row[11].parse::<u64>().unwrap() > 0);
    }
    assert_eq!(
        rows.iter().map(|r| r[6].as_str()).collect::<Vec<_>>(),
        ["true", "false", "true"]
    );
    assert!(rows[1][7].parse::<f64>().unwrap() > 1.0);
    // Rows 1 and 3 solve targets 1 and 3 (in order), checked by FK.
    for (row, q_src) in [(&rows[0], &Q_A), (&rows[2], &Q_B)] {
        let q: Vec<f64> = row[..6].iter().map(|f| f.parse().unwrap()).collect();
        assert!(row[7].parse::<f64>().unwrap() <= 1e-6);
        assert!(row[8].parse::<f64>().unwrap() <= 1e-6);
        let (dp, dr) = fk_distance(&q, q_src);
        // The joints are printed with 9 decimals (degrees): 1e-9 deg moves the TCP < 1e-10 m.
        assert!(dp < 2e-6 && dr < 2e-6, "dp {dp}, dr {dr}");
    }
    // Nothing else left in the directory (no temp file).
    assert_eq!(dir.entries(), ["results.csv", "targets.csv"]);
}

#[test]
fn batch_with_seeds_follows_them() {
    let dir = TempDir::new("seeds");
    // No header this time: it is optional.
    let targets = dir.file(
        "targets.csv",
        &format!("{}\n{}\n", target_of(&Q_A), target_of(&Q_B)),
    );
    let seed_row = |q: &[f64]| {
        q.iter()
            .map(|v| format!("{}", v - 2.0))
            .collect::<Vec<_>>()
            .join(",")
    };
    let seeds = dir.file(
        "seeds.csv",
        &format!(
            "q1,q2,q3,q4,q5,q6\n{}\n{}\n",
            seed_row(&Q_A),
            seed_row(&Q_B)
        ),
    );
    let out = dir.path("results.csv");
    let (code, _, err) = robocal(&[
        "ik",
        "--robot",
        "indy7",
        "--targets",
        s(&targets),
        "--seeds",
        s(&seeds),
        "--solver",
        "dls",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    let (header, rows) = read_results(&out);
    assert_eq!(header, RESULTS_HEADER);
    assert_eq!(rows.len(), 2);
    for (row, q_src) in rows.iter().zip([&Q_A, &Q_B]) {
        assert_eq!(row[6], "true");
        assert_eq!(row[10], "0", "a local solver does not restart");
        for (f, want) in row[..6].iter().zip(q_src) {
            assert!((f.parse::<f64>().unwrap() - want).abs() < 1e-3, "{row:?}");
        }
    }
}

/// Runs a batch that must fail with exit code 2; checks that stderr names every `needles`
/// and that no results file (nor a temp file) was written.
fn batch_fails(dir: &TempDir, extra: &[&str], needles: &[&str]) {
    let out = dir.path("results.csv");
    let mut args = vec!["ik", "--robot", "indy7", "--out", s(&out)];
    args.extend_from_slice(extra);
    let (code, stdout, err) = robocal(&args);
    assert_eq!(code, 2, "stdout {stdout}, stderr {err}");
    for n in needles {
        assert!(err.contains(n), "'{n}' not in: {err}");
    }
    assert!(!out.exists(), "a results file was written on failure");
    assert!(
        dir.entries().iter().all(|e| !e.starts_with('.')),
        "{:?}",
        dir.entries()
    );
}

#[test]
fn bad_target_files_name_file_line_and_column_and_write_nothing() {
    let dir = TempDir::new("bad");
    let good = target_of(&Q_A);
    let cases: [(&str, String, &[&str]); 5] = [
        // A typo in the first row is not mistaken for a header (which would drop a target).
        (
            "typo.csv",
            format!("4O0,0,600,0,0,0\n{good}\n"),
            &["typo.csv:1: column 1 ('4O0') is not a number"],
        ),
        (
            "text.csv",
            format!("x,y,z,u,v,w\n{good}\n400,abc,600,0,0,0\n"),
            &["text.csv:3: column 2 ('abc') is not a number"],
        ),
        (
            "nan.csv",
            format!("x,y,z,u,v,w\n{good}\n400,0,600,0,NaN,0\n"),
            &["nan.csv:3: column 5 is not finite"],
        ),
        (
            "inf.csv",
            format!("{good}\ninf,0,600,0,0,0\n"),
            &["inf.csv:2: column 1 is not finite"],
        ),
        (
            "width.csv",
            format!("x,y,z,u,v,w\n{good}\n400,0,600,0,0\n"),
            &["width.csv:3: expected 6 columns", "got 5"],
        ),
    ];
    for (name, text, needles) in cases {
        let f = dir.file(name, &text);
        batch_fails(&dir, &["--targets", s(&f)], needles);
        std::fs::remove_file(f).unwrap();
    }
    let missing = dir.path("missing.csv");
    batch_fails(
        &dir,
        &["--targets", s(&missing)],
        &["cannot read", "missing.csv"],
    );
}

#[test]
fn bad_seed_files_are_rejected_before_anything_is_written() {
    let dir = TempDir::new("badseeds");
    let targets = dir.file(
        "targets.csv",
        &format!("{}\n{}\n", target_of(&Q_A), target_of(&Q_B)),
    );
    let t = s(&targets).to_string();
    let cases: [(&str, &str, &[&str]); 3] = [
        (
            "count.csv",
            "0,0,0,0,0,0\n",
            &["count.csv", "1 seed rows for 2 targets"],
        ),
        (
            "width.csv",
            "0,0,0,0,0,0\n0,0,0,0,0\n",
            &["width.csv:2: expected 6 columns"],
        ),
        // The Indy 7's joint 1 is limited to +-175 deg.
        (
            "limits.csv",
            "0,0,0,0,0,0\n0,0,0,0,0,400\n",
            &["limits.csv:2: column 6", "outside the joint limits"],
        ),
    ];
    for (name, text, needles) in cases {
        let f = dir.file(name, text);
        batch_fails(&dir, &["--targets", &t, "--seeds", s(&f)], needles);
        std::fs::remove_file(f).unwrap();
    }
}

#[test]
fn bad_single_targets_and_unknown_solvers_are_errors() {
    let (code, _, err) = robocal(&["ik", "--robot", "indy7", "--target", "1,2,3,4,5"]);
    assert_eq!(code, 2);
    assert!(err.contains("--target: expected 6 numbers"), "{err}");
    let (code, _, err) = robocal(&["ik", "--robot", "indy7", "--target", "1,2,x,4,5,6"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--target: entry 3 ('x') is not a number"),
        "{err}"
    );
    let (code, _, err) = robocal(&["ik", "--robot", "indy7", "--target", "1,2,NaN,4,5,6"]);
    assert_eq!(code, 2);
    assert!(err.contains("entry 3 is not finite"), "{err}");
    let (code, _, err) = robocal(&[
        "ik",
        "--robot",
        "indy7",
        "--target",
        "400,0,600,0,0,0",
        "--seed",
        "0,0,0",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--seed: robot 'indy7' has 6 joints, got 3 values"),
        "{err}"
    );
    // clap rejects an unknown solver name and lists the valid ones.
    let (code, _, err) = robocal(&[
        "ik",
        "--robot",
        "indy7",
        "--target",
        "400,0,600,0,0,0",
        "--solver",
        "magic",
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("magic") && err.contains("global"), "{err}");
}

#[test]
fn help_lists_the_solver_names() {
    let (code, out, _) = robocal(&["ik", "--help"]);
    assert_eq!(code, 0);
    for name in ["global", "dls", "lm"] {
        assert!(out.contains(name), "{name} not in {out}");
    }
}

#[test]
fn flags_that_cannot_apply_are_errors_and_write_nothing() {
    let dir = TempDir::new("ik-flags");
    let targets = dir.file("targets.csv", "x,y,z,u,v,w\n400,0,600,180,0,90\n");
    let seeds = dir.file("seeds.csv", "0,0,0,0,0,0\n");
    let out = dir.path("results.csv");
    let target = "400,0,600,180,0,90";
    let seed = "0,0,0,0,0,0";
    let cases: [(&[&str], &str); 5] = [
        // --out belongs to --targets: a single target prints its answer.
        (&["--target", target, "--out", s(&out)], "--out"),
        (&["--target", target, "--seeds", s(&seeds)], "--seeds"),
        (
            &["--targets", s(&targets), "--out", s(&out), "--seed", seed],
            "--seed",
        ),
        (
            &[
                "--targets",
                s(&targets),
                "--out",
                s(&out),
                "--seeds",
                s(&seeds),
                "--seed",
                seed,
            ],
            "--seed",
        ),
        // --json prints a single result; a batch writes --out.
        (
            &["--targets", s(&targets), "--out", s(&out), "--json"],
            "--json",
        ),
    ];
    for (extra, flag) in cases {
        let mut args = vec!["ik", "--robot", "indy7"];
        args.extend_from_slice(extra);
        let (code, stdout, err) = robocal(&args);
        assert_eq!(code, 2, "{args:?} was accepted: {stdout}");
        assert!(
            err.contains(flag),
            "{args:?}: the error does not name {flag}: {err}"
        );
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
    // The valid combination still works.
    let (code, _, err) = robocal(&[
        "ik",
        "--robot",
        "indy7",
        "--targets",
        s(&targets),
        "--seeds",
        s(&seeds),
        "--out",
        s(&out),
        "--quiet",
    ]);
    assert!(code == 0 || code == 1, "{err}");
    assert!(out.exists());
}
