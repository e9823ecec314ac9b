//! Every program of the public corpus in `fixtures/programs/corpus/` (see its README and
//! `MANIFEST.csv`): read with the dialect the manifest names, written back unchanged by an
//! identity correction, and moved by a small base-frame correction whose result is checked,
//! target by target, against an independent nalgebra computation from the printed numbers.
//!
//! The manifest records what each file is expected to do today: `expected` (`parses` or
//! `refused: <part of the message>`), `motions` (how many motions are read),
//! `expected_identity` (`unchanged` or `refused: ...`) and `expected_correction` (`corrected`
//! or `refused: ...`). A reader that
//! improves or regresses changes one of these, and this test names the file and the column to
//! update; no file is skipped.
#![allow(clippy::unwrap_used)]

use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use robocal_kinematics::Robot;
use robocal_kinematics::pose::{AngleUnit, LengthUnit, PoseConvention};
use robocal_programs::{
    CorrectionInput, Dialect, Mode, NumberField, PoseEncoding, Program, SourceFile, Target,
    Verdict, correct, dialect_by_name,
};

/// Tolerance of a corrected Cartesian target: 0.001 mm and 0.001 deg. The rewritten numbers
/// carry at least 1 um, 1e-5 deg, 1e-7 rad or 1e-8 per quaternion component, so rounding
/// stays below this.
const CARTESIAN_TOLERANCE_M: f64 = 1e-6;
const CARTESIAN_TOLERANCE_RAD: f64 = 0.001 * std::f64::consts::PI / 180.0;
/// Tolerance of a re-solved joint target, compared through forward kinematics: the IK stops
/// within 1e-6 m and 1e-6 rad (its default tolerances) and the joints are printed to 1e-5 deg
/// or 1e-7 rad, so the flange may lie up to 0.002 mm and 0.001 deg from the corrected pose.
const JOINT_TOLERANCE_M: f64 = 2e-6;
const JOINT_TOLERANCE_RAD: f64 = 0.001 * std::f64::consts::PI / 180.0;
/// A printed pose decoded here and the crate's reading of it agree to rounding.
const DECODE_TOLERANCE: f64 = 1e-9;

const DIALECTS: [&str; 5] = ["urscript", "krl", "rapid", "fanuc-ls", "inform"];
const LICENCES: [&str; 8] = [
    "MIT",
    "BSD-2-Clause",
    "BSD-3-Clause",
    "Apache-2.0",
    "ISC",
    "CC0-1.0",
    "Unlicense",
    "BSL-1.0",
];

fn corpus_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/programs/corpus")
}

/// One row of `MANIFEST.csv`, by column name.
struct Entry {
    line: usize,
    cols: HashMap<String, String>,
}

impl Entry {
    fn get(&self, name: &str) -> &str {
        self.cols
            .get(name)
            .map(String::as_str)
            .unwrap_or_else(|| panic!("MANIFEST.csv:{}: no column '{name}'", self.line))
    }
    fn path(&self) -> &str {
        self.get("path")
    }
}

/// RFC 4180 fields: `"..."` with `""` for a quote, separated by commas, one record a line.
fn csv_records(text: &str) -> Vec<(usize, Vec<String>)> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let mut fields = Vec::new();
        let mut cur = String::new();
        let mut quoted = false;
        let mut chars = line.chars().peekable();
        while let Some(c) = chars.next() {
            match (c, quoted) {
                ('"', true) if chars.peek() == Some(&'"') => {
                    cur.push('"');
                    chars.next();
                }
                ('"', _) => quoted = !quoted,
                (',', false) => fields.push(std::mem::take(&mut cur)),
                (c, _) => cur.push(c),
            }
        }
        assert!(!quoted, "MANIFEST.csv:{}: unbalanced quote", i + 1);
        fields.push(cur);
        out.push((i + 1, fields));
    }
    out
}

fn manifest() -> Vec<Entry> {
    let text = std::fs::read_to_string(corpus_dir().join("MANIFEST.csv")).unwrap();
    let mut records = csv_records(&text).into_iter();
    let (_, header) = records.next().expect("MANIFEST.csv is empty");
    records
        .map(|(line, fields)| {
            assert_eq!(
                fields.len(),
                header.len(),
                "MANIFEST.csv:{line}: {} fields, the header has {}",
                fields.len(),
                header.len()
            );
            Entry {
                line,
                cols: header.iter().cloned().zip(fields).collect(),
            }
        })
        .collect()
}

fn files_under(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files_under(&p, out);
        } else {
            out.push(p);
        }
    }
}

#[test]
fn manifest_and_corpus_agree() {
    let dir = corpus_dir();
    let entries = manifest();
    assert!(
        entries.len() >= 60,
        "the corpus has {} programs, at least 60 expected",
        entries.len()
    );
    let mut listed = BTreeSet::new();
    let mut problems = Vec::new();
    for e in &entries {
        let at = format!("MANIFEST.csv:{} ({})", e.line, e.path());
        for (col, name) in [("path", e.path()), ("companion", e.get("companion"))] {
            if name.is_empty() {
                continue;
            }
            if !dir.join(name).is_file() {
                problems.push(format!("{at}: {col} '{name}' does not exist"));
            }
            if !listed.insert(name.to_string()) {
                problems.push(format!("{at}: '{name}' is listed twice"));
            }
        }
        if !DIALECTS.contains(&e.get("dialect")) {
            problems.push(format!("{at}: unknown dialect '{}'", e.get("dialect")));
        }
        if !e
            .path()
            .starts_with(&format!("{}/", folder_of(e.get("dialect"))))
        {
            problems.push(format!("{at}: not in the folder of its dialect"));
        }
        for col in ["license", "file_header_license"] {
            let l = e.get(col);
            // A file's own header need not state a licence; the repository's must be known.
            let stated = !(l.is_empty() && col == "file_header_license");
            if stated && !LICENCES.contains(&l) {
                problems.push(format!("{at}: {col} '{l}' is not a permissive licence"));
            }
        }
        let commit = e.get("commit");
        if commit.len() != 40 || !commit.bytes().all(|b| b.is_ascii_hexdigit()) {
            problems.push(format!("{at}: commit '{commit}' is not a 40-digit hash"));
        }
        for col in ["repository", "source_path", "copyright"] {
            if e.get(col).is_empty() {
                problems.push(format!("{at}: {col} is empty"));
            }
        }
        if !dir.join(e.get("license_file")).is_file() {
            problems.push(format!(
                "{at}: licence text '{}' is missing",
                e.get("license_file")
            ));
        }
        if !e.get("companion").is_empty() && e.get("companion_source_path").is_empty() {
            problems.push(format!("{at}: companion without its source path"));
        }
        let expected = e.get("expected");
        if expected != "parses" && !expected.starts_with("refused: ") {
            problems.push(format!(
                "{at}: expected '{expected}' is neither 'parses' nor 'refused: ...'"
            ));
        }
        for (col, ok_word) in [
            ("expected_identity", "unchanged"),
            ("expected_correction", "corrected"),
        ] {
            let v = e.get(col);
            let known = v == ok_word || v.starts_with("refused: ");
            let needed = expected == "parses" && e.get("dialect") != "inform";
            // Required for a program that is read; otherwise empty or a valid value.
            if !known && (needed || !v.is_empty()) {
                problems.push(format!(
                    "{at}: {col} '{v}' is neither '{ok_word}' nor 'refused: ...'"
                ));
            }
        }
        if expected == "parses"
            && e.get("dialect") != "inform"
            && e.get("motions").parse::<usize>().is_err()
        {
            problems.push(format!(
                "{at}: motions '{}' is not a count",
                e.get("motions")
            ));
        }
    }
    let mut all = Vec::new();
    files_under(&dir, &mut all);
    for p in all {
        let rel = p
            .strip_prefix(&dir)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        let own = ["MANIFEST.csv", "README.md", ".gitattributes"].contains(&rel.as_str())
            || rel.starts_with("LICENSES/");
        if !own && !listed.contains(&rel) {
            problems.push(format!("{rel}: in the corpus but not in MANIFEST.csv"));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

fn folder_of(dialect: &str) -> &'static str {
    match dialect {
        "urscript" => "urscript",
        "krl" => "krl",
        "rapid" => "rapid",
        "fanuc-ls" => "fanuc",
        _ => "inform",
    }
}

/// The robot model a dialect's joint targets are re-solved with.
fn robot_for(dialect: &str) -> Option<Robot> {
    let name = match dialect {
        "urscript" => "ur5e",
        "krl" => "kr6_r900",
        "rapid" => "irb120",
        "fanuc-ls" => "lrmate200id",
        _ => return None,
    };
    Some(robocal_kinematics::builtin(name).unwrap())
}

/// The small correction: 1 deg about z and a few millimetres, in the robot base frame.
fn small_correction() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.002, -0.003, 0.0015),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1f64.to_radians()),
    )
}

/// A frame for every frame name the program uses without declaring it (`UF1`, `BASE_DATA[1]`,
/// a work object defined elsewhere): all different and far from the identity, so that a
/// target corrected in the wrong frame shows.
fn undeclared_frames(p: &Program) -> HashMap<String, Isometry3<f64>> {
    let mut out = HashMap::new();
    for (k, f) in p.used_frames().into_iter().enumerate() {
        if f.decl.is_none() {
            let k = k as f64;
            let pose = Isometry3::from_parts(
                Translation3::new(0.3 + 0.1 * k, -0.2 + 0.05 * k, 0.05),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), (25.0 + 10.0 * k).to_radians())
                    * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 5f64.to_radians()),
            );
            out.insert(f.name.clone(), pose);
        }
    }
    out
}

/// The pose the printed numbers stand for, computed here from the convention's definition
/// (not with the crate's conversions): KUKA `Rz(A) Ry(B) Rx(C)`; Fanuc and RPY `Rz(w) Ry(v)
/// Rx(u)`; ABB quaternion `(w, x, y, z)`, normalised; UR rotation vector (axis times angle).
fn decode(encoding: &PoseEncoding, fields: &[NumberField]) -> Option<Isometry3<f64>> {
    if fields.len() != encoding.convention.len() {
        return None;
    }
    let v: Vec<f64> = fields.iter().map(|f| f.value).collect();
    let to_m = match encoding.length {
        LengthUnit::Mm => 1e-3,
        LengthUnit::M => 1.0,
    };
    let to_rad = match encoding.angle {
        AngleUnit::Deg => std::f64::consts::PI / 180.0,
        AngleUnit::Rad => 1.0,
    };
    let rz = |a: f64| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a * to_rad);
    let ry = |a: f64| UnitQuaternion::from_axis_angle(&Vector3::y_axis(), a * to_rad);
    let rx = |a: f64| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), a * to_rad);
    let rotation = match encoding.convention {
        PoseConvention::KukaAbc => rz(v[3]) * ry(v[4]) * rx(v[5]),
        PoseConvention::Rpy => rz(v[5]) * ry(v[4]) * rx(v[3]),
        PoseConvention::Quaternion => {
            let q = nalgebra::Quaternion::new(v[3], v[4], v[5], v[6]);
            if q.norm() == 0.0 {
                return None;
            }
            UnitQuaternion::from_quaternion(q)
        }
        PoseConvention::RotationVector => {
            UnitQuaternion::from_scaled_axis(Vector3::new(v[3], v[4], v[5]) * to_rad)
        }
    };
    Some(Isometry3::from_parts(
        Translation3::new(v[0] * to_m, v[1] * to_m, v[2] * to_m),
        rotation,
    ))
}

fn distance(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    (
        (a.translation.vector - b.translation.vector).norm(),
        a.rotation.angle_to(&b.rotation),
    )
}

/// Byte ranges (file, start, end) of every number a correction in targets mode may rewrite:
/// the printed numbers of Cartesian and joint targets and via points.
fn rewritable(p: &Program) -> Vec<(usize, usize, usize)> {
    let mut out = Vec::new();
    for m in &p.motions {
        for t in std::iter::once(&m.target).chain(m.via.iter()) {
            let fields = match t {
                Target::Cartesian(c) => &c.fields,
                Target::Joints(j) => &j.fields,
                Target::Unknown(_) => continue,
            };
            out.extend(
                fields
                    .iter()
                    .map(|f| (f.span.file(), f.span.byte_start(), f.span.byte_end())),
            );
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// Checks that `new` is `old` with some of the `spans` (sorted, of file `file`) replaced by
/// other numbers and every other byte as it was.
fn only_numbers_changed(old: &[u8], new: &[u8], spans: &[(usize, usize)]) -> Result<(), String> {
    let is_number = |b: &u8| b.is_ascii_digit() || b"+-.eE".contains(b);
    let (mut o, mut n) = (0, 0);
    for &(start, end) in spans {
        if start < o {
            return Err(format!("overlapping number spans at byte {start}"));
        }
        let gap = &old[o..start];
        if new.get(n..n + gap.len()) != Some(gap) {
            return Err(format!(
                "a byte outside the targets' numbers changed after byte {o}"
            ));
        }
        n += gap.len();
        let len = new[n..].iter().take_while(|b| is_number(b)).count();
        if len == 0 {
            return Err(format!(
                "the number at byte {start} was replaced by text that is no number"
            ));
        }
        n += len;
        o = end;
    }
    if new.get(n..) != Some(&old[o..]) {
        return Err(format!(
            "a byte outside the targets' numbers changed after byte {o}"
        ));
    }
    Ok(())
}

/// Re-reads corrected files under their original names.
fn reparse(dialect: &dyn Dialect, p: &Program, bytes: &[Vec<u8>]) -> Result<Program, String> {
    let files = p
        .files
        .iter()
        .zip(bytes)
        .map(|(f, b)| SourceFile::new(f.name.clone(), b.clone()))
        .collect();
    dialect.parse(files).map_err(|e| e.to_string())
}

/// Whether `message` names one of the program's `files` followed by a 1-based line
/// (`file:12`).
fn names_file_and_line(message: &str, files: &[String]) -> bool {
    files.iter().any(|file| {
        message.match_indices(file.as_str()).any(|(i, _)| {
            let rest = &message[i + file.len()..];
            rest.strip_prefix(':')
                .is_some_and(|r| r.starts_with(|c: char| c.is_ascii_digit()))
        })
    })
}

/// Compares an outcome with a manifest column: `Ok` must be `ok_word`, `Err` must be
/// `refused: <substring of the message>` and name the file and a line.
fn check_outcome(
    column: &str,
    expected: &str,
    ok_word: &str,
    outcome: &Result<(), String>,
    files: &[String],
    problems: &mut Vec<String>,
    at: &str,
) {
    match (outcome, expected.strip_prefix("refused: ")) {
        (Ok(()), None) if expected == ok_word => {}
        (Ok(()), _) => problems.push(format!(
            "{at}: {column} says '{expected}', but it now succeeds: set {column} to '{ok_word}'"
        )),
        (Err(msg), Some(reason)) => {
            if !msg.contains(reason) {
                problems.push(format!(
                    "{at}: {column} says '{expected}', the message is now: {msg}"
                ));
            }
            if !names_file_and_line(msg, files) {
                problems.push(format!(
                    "{at}: the refusal does not name the file and line: {msg}"
                ));
            }
        }
        (Err(msg), None) => problems.push(format!(
            "{at}: {column} says '{expected}', but it is refused: {msg}"
        )),
    }
}

#[derive(Default)]
struct Summary {
    motions: usize,
    cartesian: usize,
    joints: usize,
    unknown: usize,
    changed: usize,
    checked: usize,
    notes: usize,
    not_understood: usize,
    /// Motions the correction says it did not correct exactly.
    not_corrected: usize,
    /// Largest distance of a corrected Cartesian target from F^-1 C F T (m, rad).
    worst_cartesian: (f64, f64),
    /// Largest distance of a re-solved joint target's flange from C applied to it (m, rad).
    worst_joint: (f64, f64),
}

fn worst(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0.max(b.0), a.1.max(b.1))
}

/// Parse, identity, small correction and the check of every target of one program.
fn check_program(e: &Entry, dialect: &dyn Dialect, problems: &mut Vec<String>) -> Option<Summary> {
    let at = format!("{} (MANIFEST.csv:{})", e.path(), e.line);
    let path = corpus_dir().join(e.path());
    let files = match dialect.load(&path) {
        Ok(f) => f,
        Err(err) => {
            problems.push(format!("{at}: cannot be loaded: {err}"));
            return None;
        }
    };
    let expected_files = 1 + usize::from(!e.get("companion").is_empty());
    if files.len() != expected_files {
        problems.push(format!(
            "{at}: {} files loaded, {expected_files} expected (companion '{}')",
            files.len(),
            e.get("companion")
        ));
    }
    let file_names: Vec<String> = files.iter().map(|f| f.name.clone()).collect();
    let parsed = dialect.parse(files);
    let outcome = parsed.as_ref().map(|_| ()).map_err(|err| err.to_string());
    check_outcome(
        "expected",
        e.get("expected"),
        "parses",
        &outcome,
        &file_names,
        problems,
        &at,
    );
    let p = parsed.ok()?;
    let mut s = Summary {
        motions: p.motions.len(),
        notes: 0,
        not_understood: p.not_understood.len(),
        ..Summary::default()
    };
    for m in &p.motions {
        for t in std::iter::once(&m.target).chain(m.via.iter()) {
            match t {
                Target::Cartesian(_) => s.cartesian += 1,
                Target::Joints(_) => s.joints += 1,
                Target::Unknown(_) => s.unknown += 1,
            }
        }
    }
    if e.get("motions").parse::<usize>().ok() != Some(p.motions.len()) {
        problems.push(format!(
            "{at}: {} motions read, the manifest says {}: update motions",
            p.motions.len(),
            e.get("motions")
        ));
    }

    let robot = robot_for(p.dialect.name());
    let frames = undeclared_frames(&p);
    let input = |c| CorrectionInput {
        correction: c,
        frames: &frames,
        robot: robot.as_ref(),
    };
    let originals: Vec<Vec<u8>> = p.files.iter().map(|f| f.bytes.clone()).collect();

    // Identity: every byte stays.
    let identity = Isometry3::identity();
    let id = correct(&p, Mode::Targets, input(&identity));
    let outcome = id.as_ref().map(|_| ()).map_err(|err| err.to_string());
    check_outcome(
        "expected_identity",
        e.get("expected_identity"),
        "unchanged",
        &outcome,
        &file_names,
        problems,
        &at,
    );
    if let Ok(id) = &id {
        for (f, out) in originals.iter().zip(&id.files) {
            if f != &out.bytes {
                problems.push(format!(
                    "{at}: the identity correction changed {}",
                    out.file_name
                ));
            }
        }
        if id.changed != 0 {
            problems.push(format!(
                "{at}: the identity correction changed {} targets",
                id.changed
            ));
        }
    }

    // The small correction, checked target by target.
    let c = small_correction();
    let small = correct(&p, Mode::Targets, input(&c));
    let outcome = small.as_ref().map(|_| ()).map_err(|err| err.to_string());
    check_outcome(
        "expected_correction",
        e.get("expected_correction"),
        "corrected",
        &outcome,
        &file_names,
        problems,
        &at,
    );
    let Ok(corrected) = small else {
        return Some(s);
    };
    s.changed = corrected.changed;
    s.notes = corrected.notes.len();
    let bytes: Vec<Vec<u8>> = corrected.files.iter().map(|f| f.bytes.clone()).collect();
    let spans = rewritable(&p);
    for (k, (old, new)) in originals.iter().zip(&bytes).enumerate() {
        let mine: Vec<(usize, usize)> = spans
            .iter()
            .filter(|(f, _, _)| *f == k)
            .map(|&(_, a, b)| (a, b))
            .collect();
        if let Err(msg) = only_numbers_changed(old, new, &mine) {
            problems.push(format!("{at}: {}: {msg}", p.files[k].name));
        }
    }
    let q = match reparse(dialect, &p, &bytes) {
        Ok(q) => q,
        Err(err) => {
            problems.push(format!(
                "{at}: the corrected program cannot be read back: {err}"
            ));
            return Some(s);
        }
    };
    if q.motions.len() != p.motions.len() {
        problems.push(format!(
            "{at}: {} motions before the correction, {} after",
            p.motions.len(),
            q.motions.len()
        ));
        return Some(s);
    }
    for (i, (m, n)) in p.motions.iter().zip(&q.motions).enumerate() {
        let here = format!("{at}: motion at line {}", m.line);
        if (m.kind, m.line, m.file, &m.frame, &m.tool)
            != (n.kind, n.line, n.file, &n.frame, &n.tool)
        {
            problems.push(format!("{here}: kind, line, frame or tool changed"));
            continue;
        }
        // Only a motion the crate says it corrected is checked against the maths; every other
        // one must keep its numbers, unless its named target is rewritten for another motion
        // (its verdict says so).
        let Some(verdict) = corrected.motions.get(i) else {
            problems.push(format!(
                "{here}: the correction gives this motion no verdict"
            ));
            continue;
        };
        if verdict.verdict != Verdict::Corrected {
            s.not_corrected += usize::from(verdict.verdict == Verdict::NotCorrected);
            let moves_with_another = verdict.reason.contains("rewritten for another motion");
            let values = |t: &Target| match t {
                Target::Cartesian(c) => c.fields.iter().map(|f| f.value).collect::<Vec<_>>(),
                Target::Joints(j) => j.fields.iter().map(|f| f.value).collect(),
                Target::Unknown(_) => Vec::new(),
            };
            let same = std::iter::once((&m.target, &n.target))
                .chain(m.via.iter().zip(n.via.iter()))
                .all(|(a, b)| values(a) == values(b));
            if !same && !moves_with_another {
                problems.push(format!(
                    "{here}: verdict '{}' ({}), but its numbers changed",
                    verdict.verdict.as_str(),
                    verdict.reason
                ));
            }
            continue;
        }
        let pairs = std::iter::once((&m.target, &n.target)).chain(m.via.iter().zip(n.via.iter()));
        for (before, after) in pairs {
            match (before, after) {
                (Target::Cartesian(t0), Target::Cartesian(t1)) => {
                    let (Some(v0), Some(v1)) = (
                        decode(&t0.encoding, &t0.fields),
                        decode(&t1.encoding, &t1.fields),
                    ) else {
                        problems.push(format!("{here}: the printed pose cannot be decoded"));
                        continue;
                    };
                    let (dt, dr) = distance(&v0, &t0.pose);
                    if dt > DECODE_TOLERANCE || dr > DECODE_TOLERANCE {
                        problems.push(format!(
                            "{here}: the crate reads the printed pose {dt:.3e} m / {dr:.3e} rad away from its numbers"
                        ));
                    }
                    let f = match &m.frame {
                        None => Isometry3::identity(),
                        Some(fr) => match fr.decl.and_then(|i| p.frames.get(i)) {
                            Some(d) => decode(&d.encoding, &d.fields).unwrap_or(d.pose),
                            None => frames[&fr.name],
                        },
                    };
                    let expected = f.inverse() * c * f * v0;
                    let (dt, dr) = distance(&v1, &expected);
                    s.checked += 1;
                    s.worst_cartesian = worst(s.worst_cartesian, (dt, dr));
                    if dt > CARTESIAN_TOLERANCE_M || dr > CARTESIAN_TOLERANCE_RAD {
                        problems.push(format!(
                            "{here}: target {} is {:.4} mm / {:.4} deg from F^-1 C F T",
                            t0.name.as_deref().unwrap_or("(inline)"),
                            dt * 1e3,
                            dr.to_degrees()
                        ));
                    }
                }
                (Target::Joints(j0), Target::Joints(j1)) => {
                    let Some(robot) = robot.as_ref() else {
                        continue;
                    };
                    let n_joints = robot.n_joints();
                    let fk = |q: &[f64]| {
                        robot
                            .model_from_controller(&q[..n_joints])
                            .and_then(|m| robot.fk_flange(&m))
                    };
                    let (Ok(f0), Ok(f1)) = (fk(&j0.joints), fk(&j1.joints)) else {
                        problems.push(format!(
                            "{here}: forward kinematics of the joint target failed"
                        ));
                        continue;
                    };
                    let base = *robot.base();
                    let expected = base * c * base.inverse() * f0;
                    let (dt, dr) = distance(&f1, &expected);
                    s.checked += 1;
                    s.worst_joint = worst(s.worst_joint, (dt, dr));
                    if dt > JOINT_TOLERANCE_M || dr > JOINT_TOLERANCE_RAD {
                        problems.push(format!(
                            "{here}: joint target {} reaches {:.4} mm / {:.4} deg from C applied to it",
                            j0.name.as_deref().unwrap_or("(inline)"),
                            dt * 1e3,
                            dr.to_degrees()
                        ));
                    }
                }
                (Target::Unknown(a), Target::Unknown(b)) if a == b => {}
                _ => problems.push(format!("{here}: the target changed its kind")),
            }
        }
    }
    // Frame and tool declarations are not moved in targets mode.
    for (d0, d1) in p
        .frames
        .iter()
        .chain(&p.tools)
        .zip(q.frames.iter().chain(&q.tools))
    {
        if d0
            .fields
            .iter()
            .map(|f| f.value)
            .ne(d1.fields.iter().map(|f| f.value))
        {
            problems.push(format!("{at}: declaration {} changed", d0.name));
        }
    }
    Some(s)
}

#[test]
fn every_program_of_the_corpus() {
    let entries = manifest();
    let mut problems = Vec::new();
    let mut lines = Vec::new();
    let mut totals = Summary::default();
    let mut inform_waiting = 0;
    for e in &entries {
        let dialect = match dialect_by_name(e.get("dialect")) {
            Ok(d) => d,
            // The INFORM dialect is not part of this crate yet: until it is, its programs
            // are listed but cannot be read, and this says so. Once `dialect_by_name("inform")`
            // succeeds they are checked like every other program (and their manifest rows
            // need `expected`, `motions`, `expected_identity` and `expected_correction`).
            Err(err) if e.get("dialect") == "inform" => {
                assert!(err.to_string().contains("unknown dialect"), "{err}");
                inform_waiting += 1;
                continue;
            }
            Err(err) => panic!("{}: {err}", e.path()),
        };
        let Some(s) = check_program(e, dialect.get(), &mut problems) else {
            lines.push(format!("{:<72} refused", e.path()));
            continue;
        };
        lines.push(format!(
            "{:<72} motions {:>4}  cartesian {:>4}  joint {:>3}  unstated {:>3}  changed {:>4}  checked {:>4}  notes {:>3}  not understood {:>4}  not corrected {:>4}",
            e.path(),
            s.motions,
            s.cartesian,
            s.joints,
            s.unknown,
            s.changed,
            s.checked,
            s.notes,
            s.not_understood,
            s.not_corrected
        ));
        totals.motions += s.motions;
        totals.checked += s.checked;
        totals.changed += s.changed;
        totals.worst_cartesian = worst(totals.worst_cartesian, s.worst_cartesian);
        totals.worst_joint = worst(totals.worst_joint, s.worst_joint);
    }
    println!("{}", lines.join("\n"));
    println!(
        "{} programs: {} motions, {} targets changed, {} checked against nalgebra; {} INFORM programs wait for the dialect",
        entries.len(),
        totals.motions,
        totals.changed,
        totals.checked,
        inform_waiting
    );
    println!(
        "largest deviation: Cartesian targets {:.6} mm / {:.6} deg, joint targets {:.6} mm / {:.6} deg",
        totals.worst_cartesian.0 * 1e3,
        totals.worst_cartesian.1.to_degrees(),
        totals.worst_joint.0 * 1e3,
        totals.worst_joint.1.to_degrees()
    );
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
