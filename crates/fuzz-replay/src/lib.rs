#![doc = include_str!("../README.md")]

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use robocal_ik::{IkConfig, IterativeSolver, LevenbergMarquardt, WeightedDls};
use robocal_io::{CellSpec, CsvOptions};
use robocal_kinematics::ChainSelection;
use robocal_kinematics::pose::{LengthUnit, Units};
use robocal_programs::{NumberField, Program, SourceFile, Target};
use robocal_registration::{FitOptions, Method};

/// One fuzz target: its name (the file name in `fuzz/fuzz_targets/` and the folder name under
/// `fuzz/corpus/` and `fuzz/regressions/`) and its body.
pub type FuzzTarget = (&'static str, fn(&[u8]));

/// Every target, by name.
pub const TARGETS: [FuzzTarget; 13] = [
    ("robot_toml", robot_toml),
    ("urdf", urdf),
    ("path_csv", path_csv),
    ("cell_toml", cell_toml),
    ("pairs_csv", pairs_csv),
    ("transform_json", transform_json),
    ("program_urscript", program_urscript),
    ("program_krl", program_krl),
    ("program_rapid", program_rapid),
    ("program_fanuc", program_fanuc),
    ("program_inform", program_inform),
    ("registration_fit", registration_fit),
    ("ik_fk_check", ik_fk_check),
];

/// The input as text the way the tool reads files (invalid UTF-8 is an error, not a panic);
/// `None` when it is not text.
fn text(data: &[u8]) -> Option<&str> {
    robocal_io::decode_utf8(data, "<fuzz input>").ok()
}

/// Robot TOML (`robocal_kinematics::robot_from_toml_str`); an accepted robot evaluates FK at
/// zero joints without a panic.
pub fn robot_toml(data: &[u8]) {
    let Some(t) = text(data) else { return };
    if let Ok(robot) = robocal_kinematics::robot_from_toml_str(t) {
        let _ = robot.fk(&vec![0.0; robot.n_joints()]);
    }
}

/// URDF (`robocal_kinematics::robot_from_urdf_str_with`, default chain selection); an
/// accepted robot evaluates FK at zero joints without a panic.
pub fn urdf(data: &[u8]) {
    let Some(t) = text(data) else { return };
    if let Ok(robot) = robocal_kinematics::robot_from_urdf_str_with(t, &ChainSelection::default()) {
        let _ = robot.fk(&vec![0.0; robot.n_joints()]);
    }
}

/// Path CSV (`robocal_io::parse_path_csv`), read as mm/deg and as m/rad; every accepted
/// waypoint pose is finite.
pub fn path_csv(data: &[u8]) {
    let Some(t) = text(data) else { return };
    for units in [Units::MM_DEG, Units::SI] {
        let opts = CsvOptions {
            units,
            source_name: "<fuzz input>".into(),
        };
        if let Ok(path) = robocal_io::parse_path_csv(t, &opts) {
            for w in &path.waypoints {
                assert_pose_finite(&w.pose, "path waypoint");
            }
        }
    }
}

/// Cell TOML (`robocal_io::CellSpec::parse`).
pub fn cell_toml(data: &[u8]) {
    let Some(t) = text(data) else { return };
    let _ = CellSpec::parse(t, "<fuzz input>");
}

/// Point pairs CSV (`robocal_io::parse_pairs_csv`), unsuffixed columns read as mm and as m;
/// every accepted point is finite.
pub fn pairs_csv(data: &[u8]) {
    let Some(t) = text(data) else { return };
    for unit in [LengthUnit::Mm, LengthUnit::M] {
        if let Ok(pairs) = robocal_io::parse_pairs_csv(t, unit, "<fuzz input>") {
            for p in pairs.base.iter().chain(pairs.object.iter()) {
                assert!(
                    p.coords.iter().all(|v| v.is_finite()),
                    "pairs CSV accepted a non-finite point {p:?}"
                );
            }
        }
    }
}

/// Transform JSON (`robocal_io::parse_transform_json`); an accepted matrix is finite.
pub fn transform_json(data: &[u8]) {
    let Some(t) = text(data) else { return };
    if let Ok(file) = robocal_io::parse_transform_json(t, "<fuzz input>") {
        assert!(
            file.matrix.iter().all(|v| v.is_finite()),
            "transform JSON accepted a non-finite matrix {}",
            file.matrix
        );
    }
}

/// URScript (`robocal_programs::parse_program("urscript", ..)`) and its unchanged write-back.
pub fn program_urscript(data: &[u8]) {
    program(
        "urscript",
        vec![SourceFile::new("fuzz.script", data.to_vec())],
    );
}

/// KUKA KRL: the input up to its first NUL byte is the `.src`, the rest (when there is a NUL)
/// its `.dat`; parsed with `robocal_programs::parse_program("krl", ..)` and written back.
pub fn program_krl(data: &[u8]) {
    let files = match data.iter().position(|b| *b == 0) {
        Some(i) => vec![
            SourceFile::new("fuzz.src", data[..i].to_vec()),
            SourceFile::new("fuzz.dat", data[i + 1..].to_vec()),
        ],
        None => vec![SourceFile::new("fuzz.src", data.to_vec())],
    };
    program("krl", files);
}

/// ABB RAPID (`robocal_programs::parse_program("rapid", ..)`) and its unchanged write-back.
pub fn program_rapid(data: &[u8]) {
    program("rapid", vec![SourceFile::new("fuzz.mod", data.to_vec())]);
}

/// Fanuc LS (`robocal_programs::parse_program("fanuc-ls", ..)`) and its unchanged write-back.
pub fn program_fanuc(data: &[u8]) {
    program("fanuc-ls", vec![SourceFile::new("fuzz.ls", data.to_vec())]);
}

/// Yaskawa INFORM (`robocal_programs::parse_program("inform", ..)`) and its unchanged
/// write-back.
pub fn program_inform(data: &[u8]) {
    program("inform", vec![SourceFile::new("FUZZ.JBI", data.to_vec())]);
}

/// Parses `files` with `dialect`; an accepted program has finite targets, every number's
/// span inside its file, is written back byte for byte by `apply_edits` without edits, and
/// is corrected without a panic ([`corrections`]).
fn program(dialect: &str, files: Vec<SourceFile>) {
    let originals: Vec<Vec<u8>> = files.iter().map(|f| f.bytes.clone()).collect();
    let Ok(program) = robocal_programs::parse_program(dialect, files) else {
        return;
    };
    check_program_spans(&program);
    let written = robocal_programs::apply_edits(&program, &[], &[])
        .unwrap_or_else(|e| panic!("{dialect}: writing back without edits failed: {e}"));
    assert_eq!(
        written.len(),
        program.files.len(),
        "{dialect}: write-back returned a different number of files"
    );
    for (i, (new, old)) in written.iter().zip(&originals).enumerate() {
        assert!(
            new == old,
            "{dialect}: file {} written back without edits differs from its input",
            i + 1
        );
    }
    corrections(dialect, &program);
}

/// Every motion corrected in both modes, by the identity and by a small rigid motion: a
/// correction either refuses with an error or gives one verdict per motion, never a panic.
fn corrections(dialect: &str, program: &Program) {
    use robocal_programs::{CorrectionInput, CorrectionOptions, Mode, Scope, correct_motions};
    let frames = std::collections::HashMap::new();
    let small = Isometry3::from_parts(
        Translation3::new(0.003, -0.002, 0.001),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.01),
    );
    let all = CorrectionOptions {
        scope: Scope::All,
        ..CorrectionOptions::default()
    };
    for c in [Isometry3::identity(), small] {
        for mode in [Mode::Targets, Mode::Frame] {
            for options in [&all, &CorrectionOptions::default()] {
                let input = CorrectionInput {
                    correction: &c,
                    frames: &frames,
                    robot: None,
                };
                if let Ok(out) = correct_motions(program, mode, input, options, &[]) {
                    assert_eq!(
                        out.motions.len(),
                        program.motions.len(),
                        "{dialect}: a correction gave another number of verdicts than motions"
                    );
                    if c == Isometry3::identity() {
                        for (f, o) in program.files.iter().zip(&out.files) {
                            assert!(
                                f.bytes == o.bytes,
                                "{dialect}: an identity correction ({mode:?}) changed {}",
                                f.name
                            );
                        }
                    }
                }
            }
        }
    }
}

fn check_program_spans(program: &Program) {
    let check = |fields: &[NumberField], what: &str| {
        for f in fields {
            let s = &f.span;
            let file = program.files.get(s.file()).unwrap_or_else(|| {
                panic!(
                    "{what}: span names file {} of {}",
                    s.file(),
                    program.files.len()
                )
            });
            assert!(
                s.byte_start() <= s.byte_end() && s.byte_end() <= file.bytes.len(),
                "{what}: span {}..{} outside the {} bytes of its file",
                s.byte_start(),
                s.byte_end(),
                file.bytes.len()
            );
            assert!(f.value.is_finite(), "{what}: non-finite number {}", f.value);
        }
    };
    let target = |t: &Target, what: &str| match t {
        Target::Cartesian(c) => {
            assert_pose_finite(&c.pose, what);
            check(&c.fields, what);
        }
        Target::Joints(j) => {
            assert!(
                j.joints.iter().all(|v| v.is_finite()),
                "{what}: non-finite joints {:?}",
                j.joints
            );
            check(&j.fields, what);
        }
        // A target the parser kept as text (not understood): no numbers to check.
        Target::Unknown(_) => {}
    };
    for m in &program.motions {
        target(&m.target, "motion target");
        if let Some(via) = &m.via {
            target(via, "motion via point");
        }
    }
    for d in program.frames.iter().chain(program.tools.iter()) {
        assert_pose_finite(&d.pose, "frame or tool declaration");
        check(&d.fields, "frame or tool declaration");
    }
}

fn assert_pose_finite(pose: &Isometry3<f64>, what: &str) {
    assert!(
        pose.translation.vector.iter().all(|v| v.is_finite())
            && pose.rotation.coords.iter().all(|v| v.is_finite()),
        "{what}: a non-finite pose was accepted: {pose:?}"
    );
}

/// A little-endian reader of fuzz bytes that yields zeros once the input is used up.
struct Bytes<'a> {
    data: &'a [u8],
}

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        match self.data.split_first() {
            Some((b, rest)) => {
                self.data = rest;
                *b
            }
            None => 0,
        }
    }
    fn i16(&mut self) -> i16 {
        i16::from_le_bytes([self.u8(), self.u8()])
    }
    fn f64_raw(&mut self) -> f64 {
        let mut b = [0u8; 8];
        for x in &mut b {
            *x = self.u8();
        }
        f64::from_le_bytes(b)
    }
    fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
}

/// Rotation-matrix tolerance of the registration property: orthonormal and `det = +1` to this.
pub const ROTATION_TOLERANCE: f64 = 1e-9;

/// Registration property: point pairs from the bytes (byte 0: method; byte 1 even: each
/// coordinate a 16-bit integer in mm, odd: raw IEEE-754 doubles in metres, so huge, tiny and
/// non-finite values occur); a fit that returns `Ok` is finite, with a proper rotation.
pub fn registration_fit(data: &[u8]) {
    let mut b = Bytes { data };
    let method = [
        Method::Rigid,
        Method::Similarity,
        Method::Affine,
        Method::ThreePoint,
    ][usize::from(b.u8() % 4)];
    let raw = b.u8() % 2 == 1;
    let coord = |b: &mut Bytes| {
        if raw {
            b.f64_raw()
        } else {
            f64::from(b.i16()) * 1e-3
        }
    };
    let (mut to, mut from) = (Vec::new(), Vec::new());
    while !b.is_empty() && to.len() < 64 {
        to.push(Point3::new(coord(&mut b), coord(&mut b), coord(&mut b)));
        from.push(Point3::new(coord(&mut b), coord(&mut b), coord(&mut b)));
    }
    let Ok(fit) =
        robocal_registration::register::<(), ()>(method, &to, &from, &FitOptions::default())
    else {
        return;
    };
    let l = *fit.transform.linear();
    let t = *fit.transform.translation();
    assert!(
        l.iter().chain(t.iter()).all(|v| v.is_finite()),
        "{method:?} fit returned Ok with a non-finite transform: L = {l}, t = {t}"
    );
    let r = fit.polar.rotation.into_inner();
    assert_proper(&r, method, "polar rotation");
    match method {
        Method::Rigid | Method::ThreePoint => assert_proper(&l, method, "linear part"),
        Method::Similarity => {
            let s = l.column(0).norm();
            assert!(
                s.is_finite() && s > 0.0,
                "similarity fit returned Ok with scale {s}"
            );
            assert_proper(&(l / s), method, "linear part / scale");
        }
        _ => {}
    }
}

fn assert_proper(r: &Matrix3<f64>, method: Method, what: &str) {
    let orth = (r.transpose() * r - Matrix3::identity()).norm();
    let det = r.determinant();
    assert!(
        orth <= ROTATION_TOLERANCE && (det - 1.0).abs() <= ROTATION_TOLERANCE,
        "{method:?} fit returned Ok with an improper {what}: ||R^T R - I|| = {orth:e}, det = {det}\n{r}"
    );
}

/// Absolute slack (m and rad) for the difference in rounding between the solver's own error
/// evaluation and this independent one; both compute the same quantities, so any real
/// violation of the tolerance is many orders of magnitude above it.
pub const RECHECK_ROUNDING: f64 = 1e-12;

/// Joints within `limits` (lower, upper) drawn from the bytes: one `i16` each, mapped linearly
/// onto the range.
fn draw_joints(limits: &[(f64, f64)], b: &mut Bytes) -> Vec<f64> {
    limits
        .iter()
        .map(|(lo, hi)| {
            let u = (f64::from(b.i16()) + 32768.0) / 65535.0;
            lo + u * (hi - lo)
        })
        .collect()
}

/// A pose drawn from the bytes: position `i16 * 1e-4` m, or with bit 4 of `sel` scaled by up
/// to 1e300 (targets far beyond any reach); rotation the scaled axis `i16 * 1e-4` rad.
fn draw_pose(b: &mut Bytes, sel: u8) -> Isometry3<f64> {
    let scale = if sel & 16 == 0 {
        1e-4
    } else {
        10f64.powi(i32::from(b.u8()) * 300 / 255)
    };
    let t = Translation3::new(
        f64::from(b.i16()) * scale,
        f64::from(b.i16()) * scale,
        f64::from(b.i16()) * scale,
    );
    let axis = Vector3::new(
        f64::from(b.i16()) * 1e-4,
        f64::from(b.i16()) * 1e-4,
        f64::from(b.i16()) * 1e-4,
    );
    Isometry3::from_parts(t, UnitQuaternion::from_scaled_axis(axis))
}

/// The rotation angle from `a` to `b`, computed apart from the solver: `R = R_a^T R_b`,
/// `angle = atan2(|vee(R - R^T)| / 2, (tr R - 1) / 2)`.
fn rotation_angle_between(a: &Isometry3<f64>, b: &Isometry3<f64>) -> f64 {
    let r = a.rotation.to_rotation_matrix().into_inner().transpose()
        * b.rotation.to_rotation_matrix().into_inner();
    let vee = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    (0.5 * vee.norm()).atan2(0.5 * (r.trace() - 1.0))
}

/// IK property: byte 0 picks a built-in robot and the step rule; in one half of the inputs the
/// target is the FK of joints drawn from the bytes (reachable), in the other a pose drawn from
/// the bytes (mostly unreachable, some far beyond any reach); the seed is drawn from the bytes. A result that says
/// `converged` must, recomputed with `robocal_kinematics` FK and an independent rotation
/// angle, be within the solver's position and rotation tolerances.
pub fn ik_fk_check(data: &[u8]) {
    let mut b = Bytes { data };
    let sel = b.u8();
    let name = ["indy7", "ur5e", "puma560", "panda"][usize::from(sel % 4)];
    let Ok(robot) = robocal_kinematics::builtin(name) else {
        panic!("built-in robot {name} does not load");
    };
    let n = robot.n_joints();
    let limits: Vec<(f64, f64)> = robot.limits().map(|l| (l.lower, l.upper)).collect();
    let target = if sel & 4 == 0 {
        let q = draw_joints(&limits, &mut b);
        match robot.fk(&q) {
            Ok(t) => t,
            Err(e) => panic!("FK of {name} failed inside its limits: {e}"),
        }
    } else {
        draw_pose(&mut b, sel)
    };
    let seed = draw_joints(&limits, &mut b);
    debug_assert_eq!(seed.len(), n);
    let config = IkConfig::default();
    let solution = if sel & 8 == 0 {
        IterativeSolver::new(robot.clone(), LevenbergMarquardt::default(), config)
            .and_then(|mut s| s.attempt_from(&target, &seed))
    } else {
        IterativeSolver::new(robot.clone(), WeightedDls::thesis(), config)
            .and_then(|mut s| s.attempt_from(&target, &seed))
    };
    let Ok(solution) = solution else { return };
    if !solution.converged {
        return;
    }
    let reached = robot
        .fk(&solution.q)
        .unwrap_or_else(|e| panic!("FK of a converged {name} solution failed: {e}"));
    let dp = (reached.translation.vector - target.translation.vector).norm();
    let angle = rotation_angle_between(&reached, &target);
    assert!(
        dp <= config.position_tolerance_m + RECHECK_ROUNDING
            && angle <= config.rotation_tolerance_rad + RECHECK_ROUNDING,
        "{name}: IK claims convergence but FK of its joints is {dp:e} m and {angle:e} rad \
         from the target (tolerances {:e} m, {:e} rad)",
        config.position_tolerance_m,
        config.rotation_tolerance_rad
    );
}
