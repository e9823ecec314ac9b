//! The lossless rewrite engine.
//!
//! A corrected program is the original bytes with some numbers replaced in place. A dialect
//! (or the correction code) only says "the number at this [`Span`] becomes this value, printed
//! with at least this many decimals" ([`NumberEdit`]); [`apply_edits`] splices the new text
//! into the original bytes and leaves every other byte (comments, FOLDs, I/O, speeds, line
//! endings, Latin-1 bytes) as it was. With no edits the output is the input, byte for byte.
//!
//! A number whose new value prints the same as the original (within half a unit of the last
//! printed decimal at the precision it would be written with) is not touched, so an identity
//! correction is byte-identical too.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use robocal_kinematics::pose::{AngleUnit, LengthUnit, PoseConvention, vector_from_pose};

use crate::error::{Location, ProgramError, Result};
use crate::model::{NumberField, PoseEncoding, Program, Span};

/// Most decimals ever written for one number.
pub const MAX_DECIMALS: u16 = 12;

/// "The number at `span` becomes `value` (in the file's unit), with `decimals` decimals."
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NumberEdit {
    /// Where the number is.
    pub span: Span,
    /// The new value, in the file's unit.
    pub value: f64,
    /// Decimals to print (already at least the original's).
    pub decimals: u16,
}

/// Raw replacement of `span`'s bytes by `text` (for non-numeric data such as a KUKA `S`
/// written in binary, or an ABB confdata).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ByteEdit {
    /// The bytes replaced.
    pub span: Span,
    /// What replaces them.
    pub text: Vec<u8>,
}

/// `value` with exactly `decimals` decimals, never in exponent form, no `-0`.
pub fn format_number(value: f64, decimals: u16) -> String {
    let d = decimals.min(MAX_DECIMALS) as usize;
    let s = format!("{value:.d$}");
    if s.starts_with('-') && s[1..].bytes().all(|b| b == b'0' || b == b'.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// The edit turning `field` into `value`, or `None` when the printed value would not
/// change (`|value - field.value| < 0.5e-d` at the precision the field would be written
/// with, `d = max(field.decimals, min_decimals)`).
pub fn number_edit(field: &NumberField, value: f64, min_decimals: u16) -> Option<NumberEdit> {
    let decimals = field.decimals.max(min_decimals).min(MAX_DECIMALS);
    let half_unit = 0.5 * 10f64.powi(-(decimals as i32));
    if (value - field.value).abs() < half_unit {
        return None;
    }
    Some(NumberEdit {
        span: field.span,
        value,
        decimals,
    })
}

/// The edit turning `field` into `value`, written with the decimals the field was printed
/// with, or more when rounding to them would be further than `tolerance` (file unit) from
/// `value` (at most [`MAX_DECIMALS`]); `None` when the printed value would not change.
pub fn number_edit_within(field: &NumberField, value: f64, tolerance: f64) -> Option<NumberEdit> {
    let mut decimals = field.decimals.min(MAX_DECIMALS);
    while decimals < MAX_DECIMALS {
        let written: f64 = format_number(value, decimals).parse().unwrap_or(f64::NAN);
        if (written - value).abs() <= tolerance {
            break;
        }
        decimals += 1;
    }
    number_edit(field, value, decimals)
}

/// The numbers of `pose` (SI) in `encoding`, chosen near `fields`' current values: angles
/// unwrapped to the nearest multiple of a turn, the quaternion sign matching, the rotation
/// vector's equivalent form (`axis * (angle + 2 pi k)`, any whole `k`) that is nearest.
pub fn encode_pose(
    encoding: &PoseEncoding,
    fields: &[NumberField],
    pose: &Isometry3<f64>,
) -> Vec<f64> {
    let mut v = vector_from_pose(encoding.convention, pose);
    let (lf, af) = file_units_per_si(encoding);
    for x in v.iter_mut().take(3) {
        *x *= lf;
    }
    let old: Vec<f64> = fields.iter().map(|f| f.value).collect();
    match encoding.convention {
        PoseConvention::Quaternion => {
            if old.len() == 7 {
                let dot: f64 = (3..7).map(|i| v[i] * old[i]).sum();
                if dot < 0.0 {
                    for x in v.iter_mut().skip(3) {
                        *x = -*x;
                    }
                }
            }
        }
        PoseConvention::RotationVector => {
            let r = Vector3::new(v[3], v[4], v[5]);
            let angle = r.norm();
            let mut best = r;
            if angle > 1e-12 && old.len() == 6 {
                // Every `axis * (angle + 2 pi k)` is the same rotation; take the `k` nearest
                // to the printed vector, also when it is longer than a turn.
                let turn = 2.0 * std::f64::consts::PI;
                let axis = r / angle;
                let o = Vector3::new(old[3], old[4], old[5]) / af;
                let k0 = ((o.dot(&axis) - angle) / turn).round();
                if k0.is_finite() && k0.abs() < 1e6 {
                    for k in [k0 - 1.0, k0, k0 + 1.0] {
                        let alt = axis * (angle + k * turn);
                        if (alt - o).norm() < (best - o).norm() {
                            best = alt;
                        }
                    }
                }
            }
            for i in 0..3 {
                v[3 + i] = best[i] * af;
            }
        }
        PoseConvention::Rpy | PoseConvention::KukaAbc => {
            let turn = match encoding.angle {
                AngleUnit::Rad => 2.0 * std::f64::consts::PI,
                AngleUnit::Deg => 360.0,
            };
            for x in v.iter_mut().skip(3) {
                *x *= af;
            }
            if old.len() == 6 {
                nearest_euler(&mut v[3..6], &old[3..6], turn);
            }
        }
    }
    v
}

/// The Euler triple `e` (the second of the three is the rotation about y, in both Z-Y-X
/// conventions) as the equivalent triple nearest the printed one `old`: each angle a whole
/// number of turns `turn` from where the decomposition put it, and of the two triples that
/// give every rotation, `(a, b, c)` and `(a + turn/2, turn/2 - b, c + turn/2)`, the nearer.
/// A printed `B 96` stays a `B` beyond a quarter turn instead of becoming `B 84` with the
/// other two angles half a turn away.
fn nearest_euler(e: &mut [f64], old: &[f64], turn: f64) {
    let half = turn / 2.0;
    let wrap = |x: f64, o: f64| x + ((o - x) / turn).round() * turn;
    let first = [wrap(e[0], old[0]), wrap(e[1], old[1]), wrap(e[2], old[2])];
    let second = [
        wrap(e[0] + half, old[0]),
        wrap(half - e[1], old[1]),
        wrap(e[2] + half, old[2]),
    ];
    let distance = |t: &[f64; 3]| (0..3).map(|i| (t[i] - old[i]).powi(2)).sum::<f64>();
    let best = if distance(&second) < distance(&first) {
        second
    } else {
        first
    };
    e.copy_from_slice(&best);
}

/// The file's length and angle units per SI unit (per metre, per radian) in `encoding`.
fn file_units_per_si(encoding: &PoseEncoding) -> (f64, f64) {
    let lf = match encoding.length {
        LengthUnit::M => 1.0,
        LengthUnit::Mm => 1000.0,
    };
    let af = match encoding.angle {
        AngleUnit::Rad => 1.0,
        AngleUnit::Deg => 180.0 / std::f64::consts::PI,
    };
    (lf, af)
}

/// The pose the printed `fields` (in `encoding`) stand for, SI; `None` when they are not a
/// pose of the convention (wrong count, not finite, a zero quaternion).
fn printed_pose(encoding: &PoseEncoding, fields: &[NumberField]) -> Option<Isometry3<f64>> {
    if fields.len() != encoding.convention.len() {
        return None;
    }
    let (lf, af) = file_units_per_si(encoding);
    let angles = encoding.convention != PoseConvention::Quaternion;
    let v: Vec<f64> = fields
        .iter()
        .enumerate()
        .map(|(i, f)| match i {
            0..=2 => f.value / lf,
            _ if angles => f.value / af,
            _ => f.value,
        })
        .collect();
    robocal_kinematics::pose::pose_from_vector(encoding.convention, &v).ok()
}

/// Whether two poses are the same to round-off (1e-12 m, 1e-12 rad): a correction that gives
/// back the printed pose up to the last bits of a double.
fn same_pose(a: &Isometry3<f64>, b: &Isometry3<f64>) -> bool {
    (a.translation.vector - b.translation.vector).norm() <= 1e-12
        && a.rotation.angle_to(&b.rotation) <= 1e-12
}

/// The edits turning the printed pose `fields` (in `encoding`) into `pose` (SI).
///
/// # Errors
/// The fields are not the convention's length, or a value is not finite.
pub fn pose_edits(
    program: &Program,
    encoding: &PoseEncoding,
    fields: &[NumberField],
    pose: &Isometry3<f64>,
) -> Result<Vec<NumberEdit>> {
    if fields.len() != encoding.convention.len() {
        let at = fields
            .first()
            .map(|f| program.span_location(&f.span))
            .unwrap_or_else(|| program.line_location(0, 1));
        return Err(ProgramError::Correction {
            at,
            reason: format!(
                "the pose has {} numbers, {} expected; it cannot be rewritten",
                fields.len(),
                encoding.convention.len()
            ),
        });
    }
    // A pose the correction leaves where it was (an identity correction, or one that does not
    // move this frame) keeps every printed number: re-encoding it could print another
    // representation of the same pose (a second Euler triple, a rotation vector a number of
    // turns shorter), which the robot would run the same but which is not byte-identical.
    if printed_pose(encoding, fields).is_some_and(|p| same_pose(&p, pose)) {
        return Ok(Vec::new());
    }
    let values = encode_pose(encoding, fields, pose);
    // A printed quaternion need not be exactly unit (`0.7071068` twice); when the rotation it
    // stands for has not changed, its numbers stay as printed rather than being re-normalised,
    // so that an identity correction is byte-identical.
    let keep_rotation = encoding.convention == PoseConvention::Quaternion && {
        let q = nalgebra::Quaternion::new(
            fields[3].value,
            fields[4].value,
            fields[5].value,
            fields[6].value,
        );
        q.norm() > 0.0 && UnitQuaternion::from_quaternion(q).angle_to(&pose.rotation) < 5e-9
    };
    let mut out = Vec::new();
    for (i, (f, v)) in fields.iter().zip(values).enumerate() {
        if keep_rotation && i >= 3 {
            continue;
        }
        if !v.is_finite() {
            return Err(ProgramError::Correction {
                at: program.span_location(&f.span),
                reason: "the corrected value is not finite".into(),
            });
        }
        out.extend(match encoding.tolerance(i) {
            Some(tolerance) => number_edit_within(f, v, tolerance),
            None => number_edit(f, v, encoding.min_decimals(i)),
        });
    }
    Ok(out)
}

/// How far a written joint value may be from the corrected one, rad: 1e-6 rad moves a TCP
/// 1 m from the joint axis by at most 0.001 mm, the position tolerance of a written pose.
pub const JOINT_TOLERANCE_RAD: f64 = 1e-6;

/// The edits turning printed joint values `fields` (in `unit`) into `joints` (rad), each
/// with its printed decimals unless that is more than [`JOINT_TOLERANCE_RAD`] from the value
/// (see [`number_edit_within`]).
pub fn joint_edits(fields: &[NumberField], unit: AngleUnit, joints: &[f64]) -> Vec<NumberEdit> {
    let (af, tolerance) = match unit {
        AngleUnit::Rad => (1.0, JOINT_TOLERANCE_RAD),
        AngleUnit::Deg => (
            180.0 / std::f64::consts::PI,
            JOINT_TOLERANCE_RAD.to_degrees(),
        ),
    };
    fields
        .iter()
        .zip(joints)
        .filter_map(|(f, q)| number_edit_within(f, q * af, tolerance))
        .collect()
}

/// Quaternion helper used by tests and dialects: `q` with non-negative `w`.
pub fn canonical(q: UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    if q.w < 0.0 {
        UnitQuaternion::new_unchecked(-q.into_inner())
    } else {
        q
    }
}

/// A [`NumberEdit`] as a correction keeps it until the files are rewritten: the byte range
/// in 32 bits and no line or column (24 bytes instead of 64; a correction of a
/// 100,000-motion program holds some 700,000 of them). The line and column of an error are
/// found again from the file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PackedEdit {
    /// The new value, in the file's unit.
    value: f64,
    /// Index into [`Program::files`].
    file: u32,
    /// Byte offset of the number's first byte.
    byte_start: u32,
    /// Byte offset after the number's last byte.
    byte_end: u32,
    /// Decimals to print.
    decimals: u16,
}

impl PackedEdit {
    /// `edit` packed; `None` when its file index or byte range does not fit in 32 bits (a
    /// file larger than 4 GiB, far beyond [`crate::model::MAX_FILE_BYTES`]).
    pub(crate) fn new(edit: &NumberEdit) -> Option<PackedEdit> {
        Some(PackedEdit {
            value: edit.value,
            file: u32::try_from(edit.span.file()).ok()?,
            byte_start: u32::try_from(edit.span.byte_start()).ok()?,
            byte_end: u32::try_from(edit.span.byte_end()).ok()?,
            decimals: edit.decimals,
        })
    }

    /// Whether it edits the number at `span`.
    pub(crate) fn is_at(&self, span: &Span) -> bool {
        (
            self.file as usize,
            self.byte_start as usize,
            self.byte_end as usize,
        ) == (span.file(), span.byte_start(), span.byte_end())
    }
}

/// One edit of [`apply_edits`], by reference: a number (its text is formatted when it is
/// written, not kept) or raw bytes.
#[derive(Clone, Copy)]
enum Replacement<'a> {
    Number(&'a NumberEdit),
    Packed(&'a PackedEdit),
    Bytes(&'a ByteEdit),
}

impl Replacement<'_> {
    /// File index and byte range of the replaced bytes.
    fn range(&self) -> (usize, usize, usize) {
        match self {
            Replacement::Number(NumberEdit { span, .. })
            | Replacement::Bytes(ByteEdit { span, .. }) => {
                (span.file(), span.byte_start(), span.byte_end())
            }
            Replacement::Packed(e) => (e.file as usize, e.byte_start as usize, e.byte_end as usize),
        }
    }

    /// The bytes written in place of [`Replacement::range`].
    fn text(&self) -> std::borrow::Cow<'_, [u8]> {
        match self {
            Replacement::Number(e) => format_number(e.value, e.decimals).into_bytes().into(),
            Replacement::Packed(e) => format_number(e.value, e.decimals).into_bytes().into(),
            Replacement::Bytes(e) => e.text.as_slice().into(),
        }
    }

    /// At least the length of [`Replacement::text`], without formatting it: sign, integer
    /// digits (one more for a carry when rounding), point and decimals.
    fn max_text_len(&self) -> usize {
        let (value, decimals) = match self {
            Replacement::Number(e) => (e.value, e.decimals),
            Replacement::Packed(e) => (e.value, e.decimals),
            Replacement::Bytes(e) => return e.text.len(),
        };
        let a = value.abs();
        // f64 has at most 309 integer digits; NaN and inf print as 3 letters.
        let digits = if a < 1.0 || !a.is_finite() {
            3
        } else {
            (a.log10().floor().min(309.0) as usize) + 2
        };
        let d = usize::from(decimals.min(MAX_DECIMALS));
        1 + digits + if d > 0 { 1 + d } else { 0 }
    }

    /// Where the replaced bytes start, for an error message.
    fn location(&self, program: &Program) -> Location {
        match self {
            Replacement::Number(NumberEdit { span, .. })
            | Replacement::Bytes(ByteEdit { span, .. }) => program.span_location(span),
            Replacement::Packed(e) => match program.files.get(e.file as usize) {
                Some(f) => f.location(e.byte_start as usize),
                None => program.line_location(e.file as usize, 1),
            },
        }
    }

    /// The order edits are applied in: file, byte range, then text (which only two edits of
    /// the same bytes need, so only they format theirs).
    fn order(&self, other: &Replacement<'_>) -> std::cmp::Ordering {
        self.range()
            .cmp(&other.range())
            .then_with(|| self.text().cmp(&other.text()))
    }

    /// Whether both replace the same bytes by the same text (a named target used by several
    /// motions: applied once).
    fn same(&self, other: &Replacement<'_>) -> bool {
        self.range() == other.range() && self.text() == other.text()
    }
}

/// Apply `numbers` and `bytes` edits to the program's files; returns every file's new bytes
/// (in [`Program::files`] order; a file without edits is returned unchanged).
///
/// Edits of the same span with the same new text are merged (a named target used by several
/// motions); different texts for one span, or overlapping spans, are an error. The edits are
/// sorted by reference and each number is formatted as it is written, so the only memory
/// besides the new bytes is one reference per edit.
///
/// # Errors
/// [`ProgramError::ConflictingEdit`].
pub fn apply_edits(
    program: &Program,
    numbers: &[NumberEdit],
    bytes: &[ByteEdit],
) -> Result<Vec<Vec<u8>>> {
    let mut all: Vec<Replacement<'_>> = numbers
        .iter()
        .map(Replacement::Number)
        .chain(bytes.iter().map(Replacement::Bytes))
        .collect();
    all.sort_unstable_by(|a, b| a.order(b));
    splice(program, all.into_iter())
}

/// [`apply_edits`] with the number edits packed ([`PackedEdit`]), as the correction keeps
/// them. Both lists are sorted in place and merged as they are written, so nothing but the
/// new bytes is allocated.
///
/// # Errors
/// As [`apply_edits`].
pub(crate) fn apply_packed_edits(
    program: &Program,
    numbers: &mut [PackedEdit],
    bytes: &mut [ByteEdit],
) -> Result<Vec<Vec<u8>>> {
    numbers.sort_unstable_by(|a, b| Replacement::Packed(a).order(&Replacement::Packed(b)));
    bytes.sort_unstable_by(|a, b| Replacement::Bytes(a).order(&Replacement::Bytes(b)));
    let mut numbers = numbers.iter().map(Replacement::Packed).peekable();
    let mut bytes = bytes.iter().map(Replacement::Bytes).peekable();
    // The two sorted lists in one order (a number first on a tie, as a stable sort of both
    // would put it).
    let merged = std::iter::from_fn(move || match (numbers.peek(), bytes.peek()) {
        (Some(n), Some(b)) if b.order(n).is_lt() => bytes.next(),
        (Some(_), _) => numbers.next(),
        (None, _) => bytes.next(),
    });
    splice(program, merged)
}

/// The files of `program` with the edits `sorted` (in [`Replacement::order`]) spliced in:
/// equal edits are applied once; the same bytes written with two texts, or two edits that
/// share bytes, are an error at the first such pair.
fn splice<'a>(
    program: &Program,
    sorted: impl Iterator<Item = Replacement<'a>> + Clone,
) -> Result<Vec<Vec<u8>>> {
    // Each file's new bytes get their whole room at once: a buffer grown by doubling would
    // hold up to twice the file.
    let mut room: Vec<usize> = program.files.iter().map(|f| f.bytes.len()).collect();
    for r in sorted.clone() {
        let (file, start, end) = r.range();
        if let Some(n) = room.get_mut(file) {
            *n = n.saturating_add(r.max_text_len().saturating_sub(end.saturating_sub(start)));
        }
    }
    let mut prev: Option<Replacement<'a>> = None;
    let mut it = sorted
        .filter_map(|r| match prev {
            Some(p) if p.same(&r) => None,
            _ => {
                let checked = match prev {
                    Some(p) => check_overlap(program, &p, &r).map(|()| r),
                    None => Ok(r),
                };
                prev = Some(r);
                Some(checked)
            }
        })
        .peekable();
    let mut out = Vec::with_capacity(program.files.len());
    for (fi, file) in program.files.iter().enumerate() {
        let mut buf = Vec::with_capacity(room[fi]);
        let mut pos = 0;
        while let Some(edit) = it.next_if(|e| e.as_ref().map_or(true, |e| e.range().0 == fi)) {
            let edit = edit?;
            let (_, byte_start, byte_end) = edit.range();
            let end = byte_end.min(file.bytes.len());
            let start = byte_start.min(end);
            buf.extend_from_slice(&file.bytes[pos.min(start)..start]);
            buf.extend_from_slice(&edit.text());
            pos = end;
        }
        buf.extend_from_slice(&file.bytes[pos.min(file.bytes.len())..]);
        out.push(buf);
    }
    // Edits of no file are not applied, but still checked.
    for edit in it {
        edit?;
    }
    Ok(out)
}

/// The error for two consecutive, different edits `a` then `b` (sorted) that overlap: the
/// same span written with two texts, or two spans that share bytes.
fn check_overlap(program: &Program, a: &Replacement<'_>, b: &Replacement<'_>) -> Result<()> {
    let (ra, rb) = (a.range(), b.range());
    if ra.0 != rb.0 || rb.1 >= ra.2 {
        return Ok(());
    }
    let why = if ra == rb {
        format!(
            "this number would be written as both {} and {} (a named target used with \
             different frames or tools); declare one target per use",
            String::from_utf8_lossy(&a.text()),
            String::from_utf8_lossy(&b.text())
        )
    } else {
        "two edits overlap".to_string()
    };
    Err(ProgramError::ConflictingEdit {
        at: b.location(program),
        reason: why,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::model::SourceFile;

    /// The two Euler triples `nearest_euler` chooses between are the same rotation, in both
    /// Z-Y-X conventions, for angles all over the circle.
    #[test]
    fn the_second_euler_triple_is_the_same_rotation() {
        use robocal_kinematics::pose::pose_from_vector;
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 * std::f64::consts::PI
                - std::f64::consts::PI
        };
        for convention in [PoseConvention::Rpy, PoseConvention::KukaAbc] {
            for _ in 0..200 {
                let (a, b, c) = (next(), next(), next());
                let pi = std::f64::consts::PI;
                let one = pose_from_vector(convention, &[0.0, 0.0, 0.0, a, b, c]).unwrap();
                let two =
                    pose_from_vector(convention, &[0.0, 0.0, 0.0, a + pi, pi - b, c + pi]).unwrap();
                assert!(
                    one.rotation.angle_to(&two.rotation) < 1e-12,
                    "{convention:?} {a} {b} {c}"
                );
            }
        }
        // A triple beyond a quarter turn stays there.
        let mut e = [180.0, 84.0, 360.0];
        nearest_euler(&mut e, &[0.0, 96.0, 180.0], 360.0);
        assert_eq!(e, [0.0, 96.0, 180.0]);
    }

    #[test]
    fn format_has_no_negative_zero_and_no_exponent() {
        assert_eq!(format_number(-0.0000001, 3), "0.000");
        assert_eq!(format_number(1e-9, 3), "0.000");
        assert_eq!(format_number(-12.34567, 2), "-12.35");
        assert_eq!(format_number(1e20, 1), "100000000000000000000.0");
    }

    #[test]
    fn no_edits_is_byte_identical_and_edits_replace_only_their_bytes() {
        let text = b"A 1.5, B 2\r\n; caf\xe9 comment\r\nC 3.25\n".to_vec();
        let f = SourceFile::new("x.src", text.clone());
        let s1 = f.span(0, 2, 5);
        let s3 = f.span(0, 30, 34);
        assert_eq!(&text[30..34], b"3.25");
        let p = Program::new(crate::dialect_by_name("krl").unwrap(), vec![f]);
        assert_eq!(apply_edits(&p, &[], &[]).unwrap()[0], text);
        let field = NumberField {
            span: s1,
            value: 1.5,
            decimals: 1,
        };
        let e1 = number_edit(&field, 1.75, 0).unwrap();
        assert_eq!(e1.decimals, 1);
        let e3 = NumberEdit {
            span: s3,
            value: -3.125,
            decimals: 3,
        };
        let out = apply_edits(&p, &[e3, e1], &[]).unwrap();
        assert_eq!(
            out[0],
            b"A 1.8, B 2\r\n; caf\xe9 comment\r\nC -3.125\n".to_vec()
        );
        assert!(number_edit(&field, 1.5 + 1e-9, 0).is_none());
    }

    #[test]
    fn a_changed_number_keeps_its_printed_precision_within_a_thousandth() {
        let f = SourceFile::new("x.src", b"X 12.345\n".to_vec());
        let field = NumberField {
            span: f.span(0, 2, 8),
            value: 12.345,
            decimals: 3,
        };
        // 3 decimals lose at most 0.0005: kept.
        assert_eq!(
            number_edit_within(&field, 14.6789, 1e-3).unwrap().decimals,
            3
        );
        // Printed with 1 decimal: 14.7 would be 0.021 off; 14.679 is within 0.001.
        let coarse = NumberField {
            decimals: 1,
            ..field
        };
        let e = number_edit_within(&coarse, 14.6789, 1e-3).unwrap();
        assert_eq!(e.decimals, 3);
        assert!(
            (format_number(e.value, e.decimals).parse::<f64>().unwrap() - 14.6789).abs() <= 1e-3
        );
        // Unchanged at the printed precision: no edit.
        assert!(number_edit_within(&field, 12.3452, 1e-3).is_none());
    }

    #[test]
    fn packed_edits_write_and_refuse_as_the_plain_ones() {
        let text = b"A 1.5, B 2\r\nC 3.25 D 4\n".to_vec();
        let f = SourceFile::new("x.src", text);
        let spans = [f.span(0, 2, 5), f.span(0, 9, 10), f.span(0, 14, 18)];
        let d = f.span(0, 21, 22);
        let overlapping = f.span(0, 15, 17);
        let p = Program::new(crate::dialect_by_name("krl").unwrap(), vec![f]);
        let e = |k: usize, value: f64| NumberEdit {
            span: spans[k],
            value,
            decimals: 2,
        };
        let byte = |span: Span, text: &[u8]| ByteEdit {
            span,
            text: text.to_vec(),
        };
        let cases: Vec<(Vec<NumberEdit>, Vec<ByteEdit>)> = vec![
            (vec![], vec![]),
            (
                vec![e(2, -1.0), e(0, 7.25), e(1, 3.0)],
                vec![byte(d, b"44")],
            ),
            // A named target used twice: applied once.
            (vec![e(0, 7.25), e(2, 1.0), e(0, 7.25)], vec![]),
            // The same number written two ways.
            (vec![e(0, 7.25), e(0, 7.5)], vec![]),
            // A byte edit inside a number.
            (vec![e(2, 1.0)], vec![byte(overlapping, b"x")]),
            // A byte edit writing the number's own text is the same edit.
            (vec![e(1, 3.0)], vec![byte(spans[1], b"3.00")]),
        ];
        for (numbers, bytes) in cases {
            let plain = apply_edits(&p, &numbers, &bytes).map_err(|e| e.to_string());
            let mut packed: Vec<PackedEdit> = numbers
                .iter()
                .map(|e| PackedEdit::new(e).unwrap())
                .collect();
            let mut packed_bytes = bytes.clone();
            let got =
                apply_packed_edits(&p, &mut packed, &mut packed_bytes).map_err(|e| e.to_string());
            assert_eq!(got, plain, "{numbers:?} {bytes:?}");
        }
        let ok = apply_edits(&p, &[e(2, -1.0), e(0, 7.25)], &[byte(d, b"44")]).unwrap();
        assert_eq!(ok[0], b"A 7.25, B 2\r\nC -1.00 D 44\n".to_vec());
    }

    #[test]
    fn conflicting_edits_are_refused_with_the_place() {
        let f = SourceFile::new("p.script", b"x = 1.0\n".to_vec());
        let s = f.span(0, 4, 7);
        let p = Program::new(crate::dialect_by_name("urscript").unwrap(), vec![f]);
        let a = NumberEdit {
            span: s,
            value: 2.0,
            decimals: 1,
        };
        let b = NumberEdit {
            span: s,
            value: 3.0,
            decimals: 1,
        };
        assert_eq!(
            apply_edits(&p, &[a, a], &[]).unwrap()[0],
            b"x = 2.0\n".to_vec()
        );
        let err = apply_edits(&p, &[a, b], &[]).unwrap_err().to_string();
        assert!(err.starts_with("p.script:1:5:"), "{err}");
    }
}
