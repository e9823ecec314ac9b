//! End-to-end tests of `robocal register`, `robocal transform` and `robocal compose`, checked
//! against matrices computed here with nalgebra.
#![allow(clippy::unwrap_used)]

use crate::common;
use common::{TempDir, fixture, robocal, s};

use std::path::{Path, PathBuf};

use nalgebra::{Matrix4, Point3, Rotation3, Vector3};

/// The `"matrix"` of a transform JSON document.
fn matrix_of(doc: &serde_json::Value) -> Matrix4<f64> {
    let rows = doc["matrix"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    let mut m = Matrix4::zeros();
    for (r, row) in rows.iter().enumerate() {
        let row = row.as_array().unwrap();
        assert_eq!(row.len(), 4);
        for (c, v) in row.iter().enumerate() {
            m[(r, c)] = v.as_f64().unwrap();
        }
    }
    m
}

fn matrix_json(m: &Matrix4<f64>) -> String {
    let rows: Vec<Vec<f64>> = (0..4)
        .map(|r| (0..4).map(|c| m[(r, c)]).collect())
        .collect();
    serde_json::json!({ "matrix": rows }).to_string()
}

/// A rigid transform (rotation from thesis RPY in degrees, translation in metres).
fn rigid(rpy_deg: [f64; 3], t_m: [f64; 3]) -> Matrix4<f64> {
    let r = Rotation3::from_euler_angles(
        rpy_deg[0].to_radians(),
        rpy_deg[1].to_radians(),
        rpy_deg[2].to_radians(),
    );
    let mut m = r.to_homogeneous();
    m.fixed_view_mut::<3, 1>(0, 3)
        .copy_from(&Vector3::from(t_m));
    m
}

/// Object points (mm), not coplanar.
const OBJECT_MM: [[f64; 3]; 6] = [
    [0.0, 0.0, 0.0],
    [250.0, 0.0, 0.0],
    [0.0, 180.0, 0.0],
    [250.0, 180.0, 40.0],
    [120.0, 60.0, -75.0],
    [-30.0, 200.0, 90.0],
];

/// A pairs CSV of exact rigid data: base = T * object (mm).
fn pairs_csv(t: &Matrix4<f64>, object_mm: &[[f64; 3]]) -> String {
    let mut text = String::from("base_x,base_y,base_z,object_x,object_y,object_z\n");
    for o in object_mm {
        let b = t.transform_point(&(Point3::from(*o) * 1e-3)) * 1e3;
        text.push_str(&format!(
            "{},{},{},{},{},{}\n",
            b.x, b.y, b.z, o[0], o[1], o[2]
        ));
    }
    text
}

fn max_abs_diff(a: &Matrix4<f64>, b: &Matrix4<f64>) -> f64 {
    (a - b).abs().max()
}

#[test]
fn register_json_of_table_4_1_has_the_documented_shape() {
    let pairs = fixture("thesis/table_4_1_point_pairs.csv");
    let (code, out, err) = robocal(&["register", "--pairs", &pairs, "--json"]);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in [
        "method",
        "matrix",
        "rms_residual_m",
        "max_residual_m",
        "residuals_m",
        "leave_one_out_m",
        "orthonormality_error",
    ] {
        assert!(doc.get(key).is_some(), "missing {key}");
    }
    assert_eq!(doc["method"], "rigid");
    let m = matrix_of(&doc);
    assert_eq!(m.row(3), nalgebra::RowVector4::new(0.0, 0.0, 0.0, 1.0));
    // Seven pairs in Table 4.1: one residual and one leave-one-out error each.
    let residuals = doc["residuals_m"].as_array().unwrap();
    assert_eq!(residuals.len(), 7);
    assert_eq!(doc["leave_one_out_m"].as_array().unwrap().len(), 7);
    let res: Vec<f64> = residuals.iter().map(|v| v.as_f64().unwrap()).collect();
    let rms = (res.iter().map(|r| r * r).sum::<f64>() / 7.0).sqrt();
    let max = res.iter().copied().fold(0.0, f64::max);
    assert!((doc["rms_residual_m"].as_f64().unwrap() - rms).abs() < 1e-12);
    assert!((doc["max_residual_m"].as_f64().unwrap() - max).abs() < 1e-12);
    // A rigid fit is a rotation: orthonormal to rounding.
    assert!(doc["orthonormality_error"].as_f64().unwrap() < 1e-12);
    // Point 1 is the object origin, 280.7, 230.8, 426.5 mm in the base frame: the fitted
    // translation is within the residuals of it.
    let t = Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]);
    assert!((t - Vector3::new(0.2807, 0.2308, 0.4265)).norm() <= res[0] + 1e-12);
}

#[test]
fn register_recovers_an_exact_rigid_transform_with_every_method() {
    let dir = TempDir::new("exact");
    let truth = rigid([-20.0, 10.0, 30.0], [0.3, -0.1, 0.5]);
    let pairs = dir.file("pairs.csv", &pairs_csv(&truth, &OBJECT_MM));
    // Three-point: origin, a point on +X, a point in the XY plane.
    let three = dir.file("three.csv", &pairs_csv(&truth, &OBJECT_MM[..3]));
    for (method, file, n) in [
        ("rigid", &pairs, 6),
        ("similarity", &pairs, 6),
        ("affine", &pairs, 6),
        ("three-point", &three, 3),
    ] {
        let (code, out, err) =
            robocal(&["register", "--pairs", s(file), "--method", method, "--json"]);
        assert_eq!(code, 0, "{method}: {err}");
        let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(doc["method"], method);
        let m = matrix_of(&doc);
        assert!(max_abs_diff(&m, &truth) < 1e-9, "{method}: {m} vs {truth}");
        let res = doc["residuals_m"].as_array().unwrap();
        assert_eq!(res.len(), n);
        assert!(res.iter().all(|r| r.as_f64().unwrap() < 1e-9), "{method}");
        assert!(doc["rms_residual_m"].as_f64().unwrap() < 1e-9);
        assert!(doc["max_residual_m"].as_f64().unwrap() < 1e-9);
        assert!(doc["orthonormality_error"].as_f64().unwrap() < 1e-9);
    }
}

#[test]
fn register_in_metres_and_with_unit_suffixed_columns_agrees_with_millimetres() {
    let dir = TempDir::new("units");
    let truth = rigid([5.0, -3.0, 120.0], [-0.2, 0.4, 0.1]);
    let mm = pairs_csv(&truth, &OBJECT_MM);
    // The same numbers in metres, without suffixes, read with --length-unit m.
    let mut m_text = String::from("base_x,base_y,base_z,object_x,object_y,object_z\n");
    for line in mm.lines().skip(1) {
        let v: Vec<String> = line
            .split(',')
            .map(|f| format!("{}", f.parse::<f64>().unwrap() * 1e-3))
            .collect();
        m_text.push_str(&(v.join(",") + "\n"));
    }
    let in_m = dir.file("m.csv", &m_text);
    // Suffixed columns override the flag: `_mm` columns with --length-unit m.
    let suffixed = dir.file(
        "suffixed.csv",
        &mm.replacen(
            "base_x,base_y,base_z,object_x,object_y,object_z",
            "base_x_mm,base_y_mm,base_z_mm,object_x_mm,object_y_mm,object_z_mm",
            1,
        ),
    );
    for file in [&in_m, &suffixed] {
        let (code, out, err) = robocal(&[
            "register",
            "--pairs",
            s(file),
            "--length-unit",
            "m",
            "--json",
        ]);
        assert_eq!(code, 0, "{err}");
        let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert!(max_abs_diff(&matrix_of(&doc), &truth) < 1e-9);
    }
    // The human table prints the translation in the unit of the flag.
    let (code, out, _) = robocal(&["register", "--pairs", s(&in_m), "--length-unit", "m"]);
    assert_eq!(code, 0);
    assert!(out.contains("translation in m"), "{out}");
}

/// Runs a command that must fail with exit code 2 and name every needle on stderr.
fn fails(args: &[&str], needles: &[&str]) {
    let (code, out, err) = robocal(args);
    assert_eq!(code, 2, "stdout {out}, stderr {err}");
    for n in needles {
        assert!(err.contains(n), "'{n}' not in: {err}");
    }
}

#[test]
fn register_rejects_bad_pair_files_naming_file_line_and_column() {
    let dir = TempDir::new("badpairs");
    let header = "base_x,base_y,base_z,object_x,object_y,object_z\n";
    let cases: [(&str, String, &[&str]); 5] = [
        (
            "text.csv",
            format!("{header}1,2,3,4,5,6\n1,2,x,4,5,6\n"),
            &["text.csv:3:3: base_z = 'x' is not a number"],
        ),
        (
            "nan.csv",
            format!("{header}1,2,3,4,5,6\n1,2,3,4,NaN,6\n"),
            &["nan.csv:3:5: object_y is not a finite number"],
        ),
        (
            "width.csv",
            format!("{header}1,2,3,4,5,6\n1,2,3,4,5\n"),
            &["width.csv:3:"],
        ),
        (
            "column.csv",
            "base_x,base_y,base_z,object_x,object_y\n1,2,3,4,5\n".to_string(),
            &["column.csv:1:1: no column 'object_z'"],
        ),
        (
            "empty.csv",
            header.to_string(),
            &["empty.csv: no point pairs"],
        ),
    ];
    for (name, text, needles) in cases {
        let f = dir.file(name, &text);
        fails(&["register", "--pairs", s(&f), "--json"], needles);
    }
    let missing = dir.path("missing.csv");
    fails(
        &["register", "--pairs", s(&missing)],
        &["cannot read", "missing.csv"],
    );
    let ok = dir.file("ok.csv", &pairs_csv(&Matrix4::identity(), &OBJECT_MM));
    fails(
        &["register", "--pairs", s(&ok), "--method", "magic"],
        &["--method", "magic"],
    );
    // Three-point registration needs exactly three pairs.
    fails(
        &["register", "--pairs", s(&ok), "--method", "three-point"],
        &["ok.csv"],
    );
}

/// Reads a path CSV written by `transform`: (header, rows of numbers after the `row` label).
fn read_path_csv(path: &Path) -> (String, Vec<(String, [f64; 6])>) {
    let text = std::fs::read_to_string(path).unwrap();
    // `#` lines state the frame and units.
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header = lines.next().unwrap().to_string();
    let n_fields = header.split(',').count();
    let first = usize::from(header.starts_with("row"));
    let rows = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), n_fields, "{l}");
            let mut v = [0.0; 6];
            for (k, x) in v.iter_mut().enumerate() {
                *x = f[k + first].parse().unwrap();
            }
            let label = if first == 1 {
                f[0].to_string()
            } else {
                String::new()
            };
            (label, v)
        })
        .collect();
    (header, rows)
}

/// The pose of `x,y,z,u,v,w` (mm, deg) as a 4x4 matrix in metres.
fn pose_matrix(v: &[f64; 6]) -> Matrix4<f64> {
    rigid([v[3], v[4], v[5]], [v[0] * 1e-3, v[1] * 1e-3, v[2] * 1e-3])
}

#[test]
fn transform_by_identity_leaves_table_4_2_unchanged() {
    let dir = TempDir::new("identity");
    let t = dir.file("t.json", &matrix_json(&Matrix4::identity()));
    let input = PathBuf::from(fixture("thesis/table_4_2_virtual_path.csv"));
    let out = dir.path("out.csv");
    let (code, _, err) = robocal(&[
        "transform",
        "--path",
        s(&input),
        "--transform",
        s(&t),
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    let (header, rows) = read_path_csv(&out);
    assert_eq!(header, "row,x_mm,y_mm,z_mm,u_deg,v_deg,w_deg");
    let (_, original) = read_path_csv(&input);
    assert_eq!(rows.len(), original.len());
    for ((label, got), (want_label, want)) in rows.iter().zip(&original) {
        assert_eq!(label, want_label);
        assert!(
            max_abs_diff(&pose_matrix(got), &pose_matrix(want)) < 1e-12,
            "row {label}: {got:?} vs {want:?}"
        );
        // Table 4.2's angles are inside the RPY principal ranges: the numbers come back too.
        for k in 0..6 {
            assert!((got[k] - want[k]).abs() < 1e-9, "row {label}: {got:?}");
        }
    }
    assert_eq!(dir.entries(), ["out.csv", "t.json"]);
}

#[test]
fn transform_applies_the_register_output_to_every_pose() {
    let dir = TempDir::new("apply");
    let truth = rigid([3.0, -4.0, 25.0], [0.12, -0.05, 0.02]);
    let pairs = dir.file("pairs.csv", &pairs_csv(&truth, &OBJECT_MM));
    let (code, json, err) = robocal(&["register", "--pairs", s(&pairs), "--json"]);
    assert_eq!(code, 0, "{err}");
    // The whole `register --json` document is a valid transform file.
    let t = dir.file("t.json", &json);
    let input = PathBuf::from(fixture("thesis/table_4_2_virtual_path.csv"));
    let out = dir.path("out.csv");
    let (code, _, err) = robocal(&[
        "transform",
        "--path",
        s(&input),
        "--transform",
        s(&t),
        "--path-frame",
        "object",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    // The register output maps object -> base: it does not fit a base-frame path.
    let (code, _, err) = robocal(&[
        "transform",
        "--path",
        s(&input),
        "--transform",
        s(&t),
        "--out",
        s(&dir.path("refused.csv")),
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("maps object -> base") && err.contains("needs base -> base"),
        "{err}"
    );
    assert!(!dir.path("refused.csv").exists());
    let (_, rows) = read_path_csv(&out);
    let (_, original) = read_path_csv(&input);
    assert_eq!(rows.len(), original.len());
    for ((_, got), (label, p)) in rows.iter().zip(&original) {
        let want = truth * pose_matrix(p);
        assert!(max_abs_diff(&pose_matrix(got), &want) < 1e-9, "row {label}");
    }
}

#[test]
fn transform_rejects_bad_input_and_writes_nothing() {
    let dir = TempDir::new("badtransform");
    let good_t = dir.file("t.json", &matrix_json(&Matrix4::identity()));
    let good_path = dir.file("path.csv", "x,y,z,u,v,w\n400,0,600,0,0,0\n");
    let out = dir.path("out.csv");
    let run = |path: &Path, t: &Path, needles: &[&str]| {
        fails(
            &[
                "transform",
                "--path",
                s(path),
                "--transform",
                s(t),
                "--out",
                s(&out),
            ],
            needles,
        );
        assert!(!out.exists(), "output written on failure");
        assert!(dir.entries().iter().all(|e| !e.starts_with('.')));
    };
    let cases: [(&str, &str, &[&str]); 4] = [
        (
            "text.csv",
            "x,y,z,u,v,w\n400,0,600,0,0,0\n400,0,600,0,abc,0\n",
            &["text.csv:3:5: v = 'abc' is not a number"],
        ),
        (
            "nan.csv",
            "x,y,z,u,v,w\n400,0,NaN,0,0,0\n",
            &["nan.csv:2:3: z is not a finite number"],
        ),
        (
            "width.csv",
            "x,y,z,u,v,w\n400,0,600,0,0,0\n400,0,600\n",
            &["width.csv:3:"],
        ),
        (
            "nocol.csv",
            "x,y,z,u,v\n400,0,600,0,0\n",
            &["nocol.csv:1:1: no column 'w'"],
        ),
    ];
    for (name, text, needles) in cases {
        let f = dir.file(name, text);
        run(&f, &good_t, needles);
        std::fs::remove_file(f).unwrap();
    }
    let bad_t: [(&str, &str, &[&str]); 4] = [
        (
            "syntax.json",
            "{\"matrix\": [[1,0,0,0],\n[0,1,0,0],[0,0,1,0]",
            &["syntax.json: line 2, column"],
        ),
        (
            "rows.json",
            "{\"matrix\": [[1,0,0,0],[0,1,0,0],[0,0,1,0]]}",
            &["rows.json", "3 rows, expected 4"],
        ),
        (
            "entry.json",
            "{\"matrix\": [[1,0,0,0],[0,1,\"a\",0],[0,0,1,0],[0,0,0,1]]}",
            &["entry.json", "\"matrix\"[1][2] is not a number"],
        ),
        (
            "nomatrix.json",
            "{\"m\": 1}",
            &["nomatrix.json", "no \"matrix\""],
        ),
    ];
    for (name, text, needles) in bad_t {
        let f = dir.file(name, text);
        run(&good_path, &f, needles);
        std::fs::remove_file(f).unwrap();
    }
    run(
        &dir.path("missing.csv"),
        &good_t,
        &["cannot read", "missing.csv"],
    );
    run(
        &good_path,
        &dir.path("missing.json"),
        &["cannot read", "missing.json"],
    );
}

#[test]
fn compose_of_a_transform_with_itself_is_the_identity_and_general_compose_is_the_product() {
    let dir = TempDir::new("compose");
    let a = rigid([10.0, -5.0, 42.4], [0.277, 0.241, 0.414]);
    let b = rigid([-2.0, 1.0, 47.0], [0.281, 0.231, 0.426]);
    let fa = dir.file("a.json", &matrix_json(&a));
    let fb = dir.file("b.json", &matrix_json(&b));
    let (code, out, err) = robocal(&[
        "compose",
        "--base-from-real",
        s(&fa),
        "--base-from-virtual",
        s(&fa),
    ]);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(doc["frame"]["to"], "base");
    assert_eq!(doc["frame"]["from"], "base");
    assert_eq!(doc["kind"], "base_correction");
    assert_eq!(doc["units"], "m");
    assert!(max_abs_diff(&matrix_of(&doc), &Matrix4::identity()) < 1e-12);

    // The base-frame correction C = base_from_real * inverse(base_from_virtual), written
    // with --out; the thesis's inverse(base_from_real) * base_from_virtual beside it.
    let out_file = dir.path("rv.json");
    let (code, stdout, err) = robocal(&[
        "compose",
        "--base-from-real",
        s(&fa),
        "--base-from-virtual",
        s(&fb),
        "--out",
        s(&out_file),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.is_empty());
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out_file).unwrap()).unwrap();
    let want = a * b.try_inverse().unwrap();
    assert!(max_abs_diff(&matrix_of(&doc), &want) < 1e-12);
    assert!(doc["orthonormality_error"].as_f64().unwrap() < 1e-12);
    let thesis = &doc["real_from_virtual"];
    let thesis = serde_json::json!({ "matrix": thesis });
    assert!(max_abs_diff(&matrix_of(&thesis), &(a.try_inverse().unwrap() * b)) < 1e-12);
    // The correction is a base -> base map: compose refuses it as a work object.
    let (code, _, err) = robocal(&[
        "compose",
        "--base-from-real",
        s(&out_file),
        "--base-from-virtual",
        s(&fa),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("base -> base"), "{err}");
    // Moving a base-frame CAD pose V with C lands it on the real object: C * V = a * inv(b) * V.
    let v = b * pose_matrix(&[10.0, 20.0, 0.0, 0.0, 0.0, 30.0]);
    let path = dir.file("v.csv", &{
        let iso = nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::new(v[(0, 3)], v[(1, 3)], v[(2, 3)]),
            nalgebra::UnitQuaternion::from_matrix(&v.fixed_view::<3, 3>(0, 0).into_owned()),
        );
        let p = robocal_kinematics::pose::xyzrpy_from_pose(&iso);
        format!(
            "x,y,z,u,v,w\n{},{},{},{},{},{}\n",
            p[0] * 1e3,
            p[1] * 1e3,
            p[2] * 1e3,
            p[3].to_degrees(),
            p[4].to_degrees(),
            p[5].to_degrees()
        )
    });
    let moved = dir.path("moved.csv");
    let (code, _, err) = robocal(&[
        "transform",
        "--path",
        s(&path),
        "--transform",
        s(&out_file),
        "--out",
        s(&moved),
    ]);
    assert_eq!(code, 0, "{err}");
    let (_, rows) = read_path_csv(&moved);
    let want = a * pose_matrix(&[10.0, 20.0, 0.0, 0.0, 0.0, 30.0]);
    assert!(max_abs_diff(&pose_matrix(&rows[0].1), &want) < 1e-9);
}

#[test]
fn compose_rejects_bad_input_and_writes_nothing() {
    let dir = TempDir::new("badcompose");
    let good = dir.file("a.json", &matrix_json(&Matrix4::identity()));
    let singular = dir.file("singular.json", &matrix_json(&Matrix4::zeros()));
    let broken = dir.file("broken.json", "{\"matrix\": [[1,0,0,0]");
    let out = dir.path("rv.json");
    for (real, virt, needle) in [
        (&broken, &good, "broken.json"),
        (&good, &broken, "broken.json"),
        (&singular, &good, "singular.json"),
    ] {
        fails(
            &[
                "compose",
                "--base-from-real",
                s(real),
                "--base-from-virtual",
                s(virt),
                "--out",
                s(&out),
            ],
            &[needle],
        );
        assert!(!out.exists());
    }
    assert!(dir.entries().iter().all(|e| !e.starts_with('.')));
}
