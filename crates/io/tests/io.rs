//! The I/O layer end to end: path CSV, cells and reports round trips, bad input naming the
//! place, and all-or-nothing writing (failures, old sets, concurrent writers).
#![allow(clippy::unwrap_used)]

use std::path::PathBuf;

use proptest::prelude::*;
use robocal_io::{
    CellSpec, CsvOptions, IoError, OutputKind, OutputSet, Report, TextTable, check_output, outputs,
    parse_path_csv, path_to_csv, write_file_atomic,
};
use robocal_kinematics::{builtin, pose::Units};
use robocal_pathregen::{Params, Path, Tag, Waypoint, follow_path};

fn indy7() -> robocal_kinematics::Robot {
    builtin("indy7").unwrap()
}

fn path_from_joints(q0: &[f64; 6], dq: &[f64; 6], n: usize) -> Path {
    let robot = indy7();
    Path::new(
        (0..n)
            .map(|k| {
                let q: Vec<f64> = q0.iter().zip(dq).map(|(a, d)| a + d * k as f64).collect();
                Waypoint::linear(robot.fk(&q).unwrap())
            })
            .collect(),
    )
}

/// A fresh scratch directory under the system temp dir.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "robocal-io-test-{name}-{}-{:x}",
        std::process::id(),
        rand_suffix()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn rand_suffix() -> u64 {
    use std::time::{SystemTime, UNIX_EPOCH};
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

fn names(dir: &std::path::Path) -> Vec<String> {
    let mut n: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    n.sort();
    n
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, .. ProptestConfig::default() })]

    /// The CSV round trip keeps poses, move types and tags.
    #[test]
    fn csv_round_trip(q0 in prop::array::uniform6(-1.0f64..1.0)) {
        let mut path = path_from_joints(&q0, &[0.05; 6], 3);
        path.waypoints[1] = path.waypoints[1].clone().with_tag(Tag::Approach);
        let text = path_to_csv(&path, Units::MM_DEG);
        let back = parse_path_csv(&text, &CsvOptions::default()).unwrap();
        for (a, b) in path.waypoints.iter().zip(&back.waypoints) {
            prop_assert!((a.pose.translation.vector - b.pose.translation.vector).norm() < 1e-9);
            prop_assert!(a.pose.rotation.angle_to(&b.pose.rotation) < 1e-7);
            prop_assert_eq!(a.move_type, b.move_type);
            prop_assert_eq!(&a.tags, &b.tags);
        }
    }
}

#[test]
fn report_has_schema_version_frame_and_units() {
    let robot = indy7();
    let q0 = [0.1, -0.3, -1.2, 0.2, -1.1, 0.3];
    let path = path_from_joints(&q0, &[0.02, 0.01, -0.02, 0.03, 0.02, -0.01], 3);
    let regen = follow_path(&robot, &path, &q0, &Params::default()).unwrap();
    let report = Report::new(&regen, robot.name());
    let doc: serde_json::Value = serde_json::from_str(&report.to_json()).unwrap();
    assert_eq!(doc["schema_version"], 3);
    assert_eq!(doc["frame"], "base");
    assert_eq!(doc["units"], "SI");
}

#[test]
fn ambiguous_path_columns_name_both() {
    let err = parse_path_csv(
        "x,x_m,y,z,u,v,w\n1,2,3,4,5,6,7\n",
        &CsvOptions {
            source_name: "p.csv".into(),
            ..CsvOptions::default()
        },
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "p.csv:1:2: columns 'x' and 'x_m' both give x: keep one"
    );
    let err = parse_path_csv("x_deg,y,z,u,v,w\n1,2,3,4,5,6\n", &CsvOptions::default()).unwrap_err();
    assert!(err.to_string().contains("not a unit of length"), "{err}");
}

#[test]
fn unknown_tag_nan_and_empty_are_rejected() {
    let opts = CsvOptions::default();
    let err = parse_path_csv("1,2,3,4,5,6,L,approach|weld\n", &opts).unwrap_err();
    assert!(
        matches!(err, IoError::UnknownTag { line: 1, column: 8, ref tag, .. } if tag == "weld"),
        "{err:?}"
    );
    let err = parse_path_csv("1,2,3,4,NaN,6\n", &opts).unwrap_err();
    assert!(
        matches!(
            err,
            IoError::NonFinite {
                line: 1,
                column: 5,
                ..
            }
        ),
        "{err:?}"
    );
    let err = parse_path_csv("x,y,z,u,v,w\n# only a comment\n", &opts).unwrap_err();
    assert!(matches!(err, IoError::Empty { .. }), "{err:?}");
}

/// A set of two files.
fn set(tag: &str) -> OutputSet {
    let mut s = OutputSet::default();
    s.add("a.csv", format!("{tag}\n"));
    s.add("b.csv", format!("{tag}\n"));
    s
}

#[test]
fn failed_set_write_leaves_nothing_not_even_parent_folders() {
    let root = scratch("failed");
    let out = root.join("new/deeper/out");
    let mut bad = set("x");
    bad.add("bad/name.csv", "x");
    let err = bad.write_atomically(&out).unwrap_err();
    // The error names the --out given, not a temporary name.
    assert!(
        matches!(&err, IoError::Write { path, .. } if *path == out),
        "{err:?}"
    );
    assert!(!err.to_string().contains("robocal-tmp"), "{err}");
    assert!(names(&root).is_empty(), "left behind: {:?}", names(&root));
    // A write that fails inside the file system (the parent is a file) leaves nothing.
    let blocker = root.join("file");
    std::fs::write(&blocker, "x").unwrap();
    assert!(set("y").write_atomically(&blocker.join("out")).is_err());
    assert_eq!(names(&root), ["file"]);
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn old_set_survives_a_failure_and_is_replaced_by_a_complete_one() {
    let root = scratch("old");
    let out = root.join("out");
    set("old").write_atomically(&out).unwrap();
    assert_eq!(names(&out), [".robocal-output", "a.csv", "b.csv"]);
    let mut bad = set("new");
    bad.add(".hidden", "x");
    assert!(bad.write_atomically(&out).is_err());
    assert_eq!(std::fs::read_to_string(out.join("a.csv")).unwrap(), "old\n");
    assert_eq!(names(&root), ["out"]);
    let mut fewer = OutputSet::default();
    fewer.add("a.csv", "new\n");
    fewer.write_atomically(&out).unwrap();
    assert_eq!(names(&out), [".robocal-output", "a.csv"]);
    assert_eq!(names(&root), ["out"]);
    // A directory of other files is never replaced.
    let foreign = root.join("foreign");
    std::fs::create_dir(&foreign).unwrap();
    std::fs::write(foreign.join("thesis.tex"), "keep me").unwrap();
    let err = set("x").write_atomically(&foreign).unwrap_err();
    assert!(
        err.to_string().contains("not a robocal output set"),
        "{err}"
    );
    assert_eq!(names(&foreign), ["thesis.tex"]);
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn concurrent_writers_leave_one_complete_set() {
    let root = scratch("race");
    let out = root.join("out");
    for round in 0..10 {
        let handles: Vec<_> = (0..4)
            .map(|w| {
                let out = out.clone();
                std::thread::spawn(move || {
                    let tag = format!("writer {w} round {round}");
                    let mut s = set(&tag);
                    s.add("c.csv", format!("{tag}\n"));
                    s.write_atomically(&out).map(|()| tag)
                })
            })
            .collect();
        let results: Vec<_> = handles.into_iter().map(|h| h.join().unwrap()).collect();
        assert!(results.iter().any(Result::is_ok), "{results:?}");
        for r in results.iter().filter_map(|r| r.as_ref().err()) {
            assert!(
                matches!(r, IoError::Write { path, .. } if *path == out),
                "{r:?}"
            );
        }
        // One writer's complete set, never a mix, and nothing else beside it.
        let a = std::fs::read_to_string(out.join("a.csv")).unwrap();
        for f in ["b.csv", "c.csv"] {
            assert_eq!(std::fs::read_to_string(out.join(f)).unwrap(), a);
        }
        assert_eq!(names(&root), ["out"]);
    }
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn single_files_are_atomic_and_concurrent_writers_do_not_collide() {
    let root = scratch("single");
    let out = root.join("sub/results.csv");
    write_file_atomic(&out, b"first\n").unwrap();
    let handles: Vec<_> = (0..8)
        .map(|w| {
            let out = out.clone();
            std::thread::spawn(move || write_file_atomic(&out, format!("writer {w}\n").as_bytes()))
        })
        .collect();
    for h in handles {
        h.join().unwrap().unwrap();
    }
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.starts_with("writer ") && text.ends_with('\n'),
        "{text}"
    );
    assert_eq!(names(&root.join("sub")), ["results.csv"]);
    // A failure (the target is a directory) names it and leaves nothing.
    let err = write_file_atomic(&root.join("sub"), b"x").unwrap_err();
    assert!(matches!(&err, IoError::Write { path, .. } if *path == root.join("sub")));
    // Missing parents are created and removed again on failure.
    let blocked = root.join("sub/results.csv/inner/x.csv");
    assert!(write_file_atomic(&blocked, b"x").is_err());
    assert_eq!(names(&root.join("sub")), ["results.csv"]);
    std::fs::remove_dir_all(&root).unwrap();
}
#[test]
fn outputs_are_deterministic() {
    let robot = indy7();
    let q0 = [0.1, -0.3, -1.2, 0.2, -1.1, 0.3];
    let path = path_from_joints(&q0, &[0.02, 0.01, -0.02, 0.03, 0.02, -0.01], 3);
    let render = || {
        let regen = follow_path(&robot, &path, &q0, &Params::default()).unwrap();
        let report = Report::new(&regen, robot.name());
        outputs(&regen, &report, &robot, Units::MM_DEG)
    };
    let a = render();
    let b = render();
    assert_eq!(a, b);
    let report: serde_json::Value = serde_json::from_slice(a.get("report.json").unwrap()).unwrap();
    for key in [
        "feasible",
        "samples",
        "max_position_deviation_m",
        "max_rotation_deviation_rad",
        "max_joint_step_rad",
        "segments",
        "waypoints",
        "singular_regions",
        "approach_segments",
    ] {
        assert!(report.get(key).is_some(), "report.json lacks {key}");
    }
    assert_eq!(report["segments"][0]["move"], "L");
}

#[test]
fn malformed_csv_names_line_and_column() {
    let opts = CsvOptions {
        source_name: "p.csv".into(),
        ..CsvOptions::default()
    };
    let err = parse_path_csv("x,y,z,u,v,w\n1,2,3,4,5,6\n1,2,abc,4,5,6\n", &opts).unwrap_err();
    assert!(
        matches!(
            err,
            IoError::Parse {
                line: 3,
                column: 3,
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().starts_with("p.csv:3:3:"));
    let err = parse_path_csv("1,2,3,4,5\n", &opts).unwrap_err();
    assert!(matches!(err, IoError::Parse { line: 1, .. }), "{err:?}");
    let err = parse_path_csv("1,2,3,4,5,6,X\n", &opts).unwrap_err();
    assert!(
        matches!(
            err,
            IoError::Parse {
                line: 1,
                column: 7,
                ..
            }
        ),
        "{err:?}"
    );
    let err = parse_path_csv("x,y,z,u,v,q\n", &opts).unwrap_err();
    assert!(
        matches!(
            err,
            IoError::Parse {
                line: 1,
                column: 6,
                ..
            }
        ),
        "{err:?}"
    );
}

#[test]
fn bad_cells_are_rejected() {
    let err = CellSpec::parse("robot = \"indy7\"\n", "c.toml").unwrap_err();
    assert!(
        matches!(err, IoError::Cell { ref field, .. } if field == "base_from_object"),
        "{err:?}"
    );
    let err = CellSpec::parse(
        "robot = \"indy7\"\nbase_from_object = [1, 2, 3]\n",
        "c.toml",
    )
    .unwrap_err();
    assert!(matches!(err, IoError::Cell { .. }));
    let err = CellSpec::parse(
        "robot = \"indy7\"\nbase_from_object_matrix = [[1,0,0,0],[0,1,0,0],[0,0,0.78,0],[0,0,0,1]]\n",
        "c.toml",
    )
    .unwrap_err();
    assert!(err.to_string().contains("not a rotation"), "{err}");
    let err = CellSpec::parse("robot = 3\n", "c.toml").unwrap_err();
    assert!(err.to_string().contains("line 1"), "{err}");
    let cell = CellSpec::parse(
        "robot = \"indy7\"\nlength_unit = \"m\"\ntool = [0, 0, 0.101, 0, 0, 0]\nbase_from_object_matrix = [[1,0,0,0.5],[0,1,0,0],[0,0,1,0.2],[0,0,0,1]]\n[registration]\nmethod = \"affine\"\npairs = \"p.csv\"\n",
        "c.toml",
    )
    .unwrap();
    assert!((cell.tool.unwrap().translation.z - 0.101).abs() < 1e-15);
    assert!(cell.tcp.is_none());
    assert!((cell.base_from_object.translation.x - 0.5).abs() < 1e-15);
    assert_eq!(
        cell.registration_method,
        robocal_registration::Method::Affine
    );
}

#[test]
fn a_tcp_section_names_its_poses_method_and_units() {
    let head = "robot = \"indy7\"\nangle_unit = \"rad\"\nbase_from_object = [0, 0, 0, 0, 0, 0]\n";
    let cell = CellSpec::parse(
        &format!(
            "{head}[tcp]\nposes = \"tcp.csv\"\nmethod = \"4point\"\norientation = [0, 0.5, 0]\n"
        ),
        "c.toml",
    )
    .unwrap();
    let tcp = cell.tcp.unwrap();
    assert_eq!(tcp.poses, "tcp.csv");
    assert_eq!(tcp.method, Some(robocal_registration::TcpMethod::FourPoint));
    // The poses file's angles default to the cell's unit.
    assert_eq!(tcp.angle_unit, robocal_kinematics::pose::AngleUnit::Rad);
    assert!((tcp.orientation.unwrap().angle() - 0.5).abs() < 1e-12);
    assert!(cell.tool.is_none());
    let cases = [
        ("[tcp]\nmethod = \"6point\"\n", "missing field `poses`"),
        (
            "[tcp]\nposes = \"t.csv\"\nmethod = \"3point\"\n",
            "c.toml: tcp.method: unknown method '3point'",
        ),
        (
            "[tcp]\nposes = \"t.csv\"\nangle_unit = \"grad\"\n",
            "c.toml: tcp.angle_unit:",
        ),
        (
            "[tcp]\nposes = \"t.csv\"\nmethod = \"6point\"\norientation = [0, 0, 0]\n",
            "c.toml: tcp.orientation: is for the 4-point method",
        ),
        (
            "[tcp]\nposes = \"t.csv\"\norientation = [0, 0]\n",
            "c.toml: tcp.orientation: expected 3 numbers",
        ),
        ("[tcp]\nposes = \" \"\n", "c.toml: tcp.poses: empty"),
        (
            "[tcp]\nposes = \"t.csv\"\nsigma = 1\n",
            "unknown field `sigma`",
        ),
    ];
    for (section, expected) in cases {
        let msg = CellSpec::parse(&format!("{head}{section}"), "c.toml")
            .unwrap_err()
            .to_string();
        assert!(msg.contains(expected), "{section:?}: {msg}");
    }
}

#[test]
fn replacing_a_set_keeps_what_robocal_did_not_write() {
    let root = scratch("keep");
    let out = root.join("out");
    set("old").write_atomically(&out).unwrap();
    let manifest = std::fs::read_to_string(out.join(".robocal-output")).unwrap();
    assert!(manifest.starts_with("# robocal output set"), "{manifest}");
    assert!(manifest.ends_with("\na.csv\nb.csv\n"), "{manifest}");
    // The user adds a file and a folder to the earlier set.
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    std::fs::create_dir(out.join("photos")).unwrap();
    std::fs::write(out.join("photos/cell.jpg"), "jpeg").unwrap();
    let mut fewer = OutputSet::default();
    fewer.add("a.csv", "new\n");
    fewer.write_atomically(&out).unwrap();
    // b.csv (written by robocal, not in the new set) is gone; the user's entries stay.
    assert_eq!(
        names(&out),
        [".robocal-output", "a.csv", "notes.txt", "photos"]
    );
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("photos/cell.jpg")).unwrap(),
        "jpeg"
    );
    assert_eq!(std::fs::read_to_string(out.join("a.csv")).unwrap(), "new\n");
    assert_eq!(names(&root), ["out"]);
    // A user file with a name the new set writes is not replaced: the write fails.
    std::fs::write(out.join("b.csv"), "my own b").unwrap();
    let err = set("x").write_atomically(&out).unwrap_err();
    assert!(
        err.to_string()
            .contains("'b.csv', which robocal did not write"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("b.csv")).unwrap(),
        "my own b"
    );
    assert_eq!(std::fs::read_to_string(out.join("a.csv")).unwrap(), "new\n");
    assert_eq!(names(&root), ["out"]);
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn a_directory_without_the_manifest_is_never_replaced_unless_empty() {
    let root = scratch("foreign-names");
    // Holding only names of the new set is not enough.
    let mine = root.join("mine");
    std::fs::create_dir(&mine).unwrap();
    std::fs::write(mine.join("a.csv"), "precious").unwrap();
    let err = set("x").write_atomically(&mine).unwrap_err();
    assert!(
        err.to_string().contains("not a robocal output set"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(mine.join("a.csv")).unwrap(),
        "precious"
    );
    // The same refusal before any work.
    let err = check_output(&mine, OutputKind::Directory, &["a.csv"], &[]).unwrap_err();
    assert!(
        err.to_string().contains("not a robocal output set"),
        "{err}"
    );
    // An empty directory is replaced.
    let empty = root.join("empty");
    std::fs::create_dir(&empty).unwrap();
    set("x").write_atomically(&empty).unwrap();
    assert_eq!(names(&empty), [".robocal-output", "a.csv", "b.csv"]);
    // The manifest of an earlier robocal (no names) counts as naming the new set's files.
    let legacy = root.join("legacy");
    std::fs::create_dir(&legacy).unwrap();
    std::fs::write(legacy.join(".robocal-output"), "robocal output set\n").unwrap();
    std::fs::write(legacy.join("a.csv"), "old").unwrap();
    std::fs::write(legacy.join("extra.csv"), "old extra").unwrap();
    set("x").write_atomically(&legacy).unwrap();
    assert_eq!(
        names(&legacy),
        [".robocal-output", "a.csv", "b.csv", "extra.csv"]
    );
    assert_eq!(
        std::fs::read_to_string(legacy.join("a.csv")).unwrap(),
        "x\n"
    );
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn outputs_never_overwrite_an_input() {
    let root = scratch("inputs");
    let dir = root.join("cell");
    std::fs::create_dir(&dir).unwrap();
    let program = dir.join("p.script");
    std::fs::write(&program, "def p():\nend\n").unwrap();
    // The output directory holds the input (also given another way).
    for out in [dir.clone(), dir.join("."), root.join("cell/../cell")] {
        let err = check_output(&out, OutputKind::Directory, &[], &[&program]).unwrap_err();
        assert!(
            matches!(&err, IoError::OverwritesInput { input, .. } if *input == program),
            "{err:?}"
        );
        let text = err.to_string();
        assert!(
            text.contains("p.script") && text.contains("holds the input"),
            "{text}"
        );
    }
    // The input directory itself, or a parent of it.
    assert!(check_output(&root, OutputKind::Directory, &[], &[&program]).is_err());
    // A subdirectory (existing or not) is fine.
    assert!(check_output(&dir.join("out"), OutputKind::Directory, &[], &[&program]).is_ok());
    // A file output: the same file, by its path, through `..`, a symbolic link, a hard link.
    let err = check_output(&program, OutputKind::File, &[], &[&program]).unwrap_err();
    assert!(
        err.to_string().contains("would overwrite the input"),
        "{err}"
    );
    assert!(
        check_output(
            &root.join("cell/../cell/p.script"),
            OutputKind::File,
            &[],
            &[&program]
        )
        .is_err()
    );
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(&program, root.join("link.script")).unwrap();
        assert!(
            check_output(
                &root.join("link.script"),
                OutputKind::File,
                &[],
                &[&program]
            )
            .is_err()
        );
    }
    std::fs::hard_link(&program, root.join("hard.script")).unwrap();
    assert!(
        check_output(
            &root.join("hard.script"),
            OutputKind::File,
            &[],
            &[&program]
        )
        .is_err()
    );
    assert!(check_output(&dir.join("q.script"), OutputKind::File, &[], &[&program]).is_ok());
    // The kind of an existing output is checked before any work.
    let err = check_output(&program, OutputKind::Directory, &[], &[]).unwrap_err();
    assert!(
        err.to_string().contains("exists and is not a directory"),
        "{err}"
    );
    let err = check_output(&dir, OutputKind::File, &[], &[]).unwrap_err();
    assert!(err.to_string().contains("is a directory"), "{err}");
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn table_lines_are_the_files_lines_deep_into_a_long_file() {
    // Comments and blank lines between records, and a bad cell far down: the line is exact.
    let mut text = String::from("# header comment\nx,y\n");
    let mut line = 2;
    for i in 0..20_000 {
        if i % 7 == 0 {
            text.push_str("# c\n\n");
            line += 2;
        }
        text.push_str(&format!("{i},{i}\n"));
        line += 1;
    }
    text.push_str("1,oops\n");
    line += 1;
    let table = TextTable::parse(&text, "t.csv").unwrap();
    assert_eq!(table.header_line, 2);
    assert_eq!(table.rows[0].0, 5);
    let last = table.rows.last().unwrap();
    assert_eq!(last.0, line);
    let cols = table
        .resolve(&[("y", robocal_io::Quantity::Length)], Units::default())
        .unwrap();
    let err = table.si(table.rows.len() - 1, &cols[0]).unwrap_err();
    assert!(
        err.to_string().starts_with(&format!("t.csv:{line}:2:")),
        "{err}"
    );
}
