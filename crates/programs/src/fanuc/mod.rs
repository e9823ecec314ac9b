//! Fanuc LS, the ASCII form of a teach-pendant (TP) program (`.ls`).
//!
//! An LS file has sections: `/PROG name`, `/ATTR` (owner, dates, line count, default group),
//! `/APPL`, `/MN` (the numbered program lines) and `/POS` (the taught positions), then
//! `/END`. What is read, after Fanuc's *HandlingTool Operator's Manual* and the LS files that
//! controllers and offline tools (RoboDK, ROBOGUIDE) write:
//!
//! - `/MN` motion lines `n:J P[1] 100% FINE ;`, `n:L P[2:name] 500mm/sec CNT50 ;`, and the
//!   circular motion `n:C P[3]` with its continuation line `: P[4] 200mm/sec FINE ;` (via
//!   point first). `UFRAME_NUM=n` and `UTOOL_NUM=n` select the frame and tool.
//! - `/POS` entries `P[n]{ GP1: UF : 1, UT : 2, CONFIG : 'N U T, 0, 0, 0', X = .. mm,
//!   Y = .. mm, Z = .. mm, W = .. deg, P = .. deg, R = .. deg };`, where W, P, R are rotations
//!   about the fixed X, Y and Z axes, `R = Rz(R) Ry(P) Rx(W)`; or the joint representation
//!   `J1 = .. deg, .., J6 = .. deg`. Only motion group 1 (`GP1`) is modelled; other groups'
//!   numbers are kept as they are.
//!
//! Frames and tools: a position is stored relative to the user frame `UF n` and tool `UT n`
//! it was taught with. **The LS file does not contain the frame or tool values**: they live
//! in the controller's frame tables (`$MNUFRAME`, `$MNUTOOL`, set on the pendant). They are
//! therefore named frames without a value, `UF1`, `UF2`, .. and tools `UT1`, ..: give a user
//! frame's value with `--frame UF1=frame.json` to correct targets in it, and type a corrected
//! frame on the pendant. `UF 0` is the world frame, taken here as the robot base frame in
//! which the correction is expressed (a motion in `UF 0` has no frame in the model).
//!
//! Passed through and listed in `not_understood`: motions to position registers (`PR[n]`,
//! held by the controller), motions with `Offset`, `Tool_Offset`, `VOFFSET` or an `INC` that
//! turns the tool or moves the joints, `A` (circular arc) motions, `UFRAME[n]=`/
//! `UTOOL[n]=` assignments, other instructions that use positions (`PR[1]=P[3]`), and
//! positions with more than one motion group.
//!
//! `INC` with a Cartesian position whose `W`, `P`, `R` are 0 is an increment along the user
//! frame's axes ([`crate::model::Increment`]): a correction turns it by its rotation seen in
//! the frame (see [`mod@crate::correct`]).
//!
//! A position with components printed as `*` (not taught) has no value: motions to it are
//! listed and not corrected, with the untaught components named; the file is still read.
//!
//! A correction keeps the `CONFIG` string as printed: whether the corrected pose keeps
//! flip/up/top and the turn numbers needs the joint solution, so such targets are reported as
//! "configuration not re-checked".

use std::collections::HashMap;

use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use robocal_kinematics::pose::{
    AngleUnit, LengthUnit, PoseConvention, matrix_from_rpy, xyzrpy_from_pose,
};

use crate::dialect::Dialect;
use crate::error::{Location, ProgramError, Result};
use crate::model::{
    CartesianTarget, Configuration, FrameRef, Increment, IncrementFrame, JointTarget, Motion,
    MotionForm, MoveKind, NotUnderstood, NumberField, PoseEncoding, Program, SourceFile, Target,
};
use crate::rapid::printed_decimals;

/// The Fanuc LS dialect.
#[derive(Debug, Clone, Copy, Default)]
pub struct FanucLs;

/// How an LS position is printed: `X, Y, Z` in mm, `W, P, R` in degrees,
/// `R = Rz(R) Ry(P) Rx(W)` (the roll-pitch-yaw convention of `robocal_kinematics::pose`).
pub const FANUC_ENCODING: PoseEncoding = PoseEncoding {
    convention: PoseConvention::Rpy,
    length: LengthUnit::Mm,
    angle: AngleUnit::Deg,
};

impl Dialect for FanucLs {
    fn notation_label(&self) -> (&'static str, &'static str) {
        (
            "Fanuc (user frame)",
            "mm, deg (W about X, P about Y, R about Z)",
        )
    }

    fn name(&self) -> &'static str {
        "fanuc-ls"
    }

    fn extensions(&self) -> &'static [&'static str] {
        &["ls"]
    }

    fn detect(&self, text: &[u8]) -> bool {
        let head = &text[..text.len().min(64 * 1024)];
        let starts = head
            .iter()
            .position(|c| !c.is_ascii_whitespace())
            .is_some_and(|i| head[i..].starts_with(b"/PROG"));
        starts && head.windows(4).any(|w| w == b"/MN\n" || w == b"/MN\r")
    }

    fn parse(&self, files: Vec<SourceFile>) -> Result<Program> {
        parse_fanuc(files)
    }

    fn notation(&self, pose: &Isometry3<f64>) -> String {
        fanuc_notation(pose)
    }

    fn aliases(&self) -> &'static [&'static str] {
        &["fanuc", "ls"]
    }

    fn export(
        &self,
        motions: &[crate::path::PathMotion],
        tool: Option<&Isometry3<f64>>,
        source: &str,
    ) -> Result<crate::export::Export> {
        crate::export::to_fanuc_ls(motions, tool, source)
    }
}

/// A frame in the pendant's user-frame notation: `X = .. mm, Y = .. mm, Z = .. mm,
/// W = .. deg, P = .. deg, R = .. deg` (`R = Rz(R) Ry(P) Rx(W)`).
pub fn fanuc_notation(pose: &Isometry3<f64>) -> String {
    let v = xyzrpy_from_pose(pose);
    let f = |x: f64, d: u16| crate::rewrite::format_number(x, d);
    format!(
        "X = {} mm, Y = {} mm, Z = {} mm, W = {} deg, P = {} deg, R = {} deg",
        f(v[0] * 1000.0, 3),
        f(v[1] * 1000.0, 3),
        f(v[2] * 1000.0, 3),
        f(v[3].to_degrees(), 5),
        f(v[4].to_degrees(), 5),
        f(v[5].to_degrees(), 5)
    )
}

fn syntax(file: &SourceFile, byte: usize, reason: impl Into<String>) -> ProgramError {
    ProgramError::Syntax {
        at: file.location(byte.min(file.bytes.len())),
        reason: reason.into(),
    }
}
// ---------------------------------------------------------------------------
// /POS tokens
// ---------------------------------------------------------------------------

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PosKind {
    Ident,
    /// A number, its sign included.
    Number,
    /// `'N U T, 0, 0, 0'` (quotes included in the range).
    Quoted,
    /// `********`: a component that is not taught.
    Untaught,
    Punct(u8),
}

#[derive(Debug, Clone, Copy)]
struct PosTok {
    kind: PosKind,
    start: usize,
    end: usize,
    line: usize,
    col: usize,
}

/// The tokeniser of `src[from..to]` (the body of the `/POS` section), one token at a time.
struct PosLexer<'a> {
    src: &'a [u8],
    file: &'a str,
    /// Next byte to read.
    i: usize,
    to: usize,
    /// 1-based line of byte `i` and the byte offset where that line starts.
    line: usize,
    line_start: usize,
}

impl<'a> PosLexer<'a> {
    /// A lexer over `src[from..to]`; `line`/`line_start` are the 1-based line and byte offset
    /// of the line that contains `from`.
    fn new(
        src: &'a [u8],
        from: usize,
        to: usize,
        line: usize,
        line_start: usize,
        file: &'a str,
    ) -> PosLexer<'a> {
        PosLexer {
            src,
            file,
            i: from,
            to,
            line,
            line_start,
        }
    }

    /// The next token, `None` at the end of the section.
    fn next_token(&mut self) -> Result<Option<PosTok>> {
        while self.i < self.to {
            let c = self.src[self.i];
            if c == b'\n' {
                self.i += 1;
                self.line += 1;
                self.line_start = self.i;
                continue;
            }
            if c.is_ascii_whitespace() {
                self.i += 1;
                continue;
            }
            let col = self.i - self.line_start + 1;
            let start = self.i;
            let kind = self.token_kind(c, col)?;
            return Ok(Some(PosTok {
                kind,
                start,
                end: self.i,
                line: self.line,
                col,
            }));
        }
        Ok(None)
    }

    /// Reads the token that starts with byte `c` at `i` (column `col`), leaving `i` after it.
    fn token_kind(&mut self, c: u8, col: usize) -> Result<PosKind> {
        let (src, to, start) = (self.src, self.to, self.i);
        let error = |reason: &str| parse_error(self.file, self.line, col, reason);
        let mut i = start;
        let kind = if c.is_ascii_alphabetic() || c == b'_' || c == b'$' {
            while i < to && (src[i].is_ascii_alphanumeric() || src[i] == b'_' || src[i] == b'$') {
                i += 1;
            }
            PosKind::Ident
        } else if c.is_ascii_digit()
            || ((c == b'-' || c == b'+' || c == b'.')
                && src
                    .get(i + 1)
                    .is_some_and(|d| d.is_ascii_digit() || *d == b'.'))
        {
            if c == b'-' || c == b'+' {
                i += 1;
            }
            let end = scan_decimal(src, i, to);
            let glued = end < to
                && (src[end].is_ascii_alphanumeric() || src[end] == b'.' || src[end] == b'_');
            if end == i || glued {
                let mut bad_end = end;
                while bad_end < to
                    && (src[bad_end].is_ascii_alphanumeric()
                        || src[bad_end] == b'.'
                        || src[bad_end] == b'_')
                {
                    bad_end += 1;
                }
                return Err(error(&format!(
                    "malformed number `{}`",
                    String::from_utf8_lossy(&src[start..bad_end])
                )));
            }
            i = end;
            PosKind::Number
        } else if c == b'\'' || c == b'"' {
            i += 1;
            while i < to && src[i] != c && src[i] != b'\n' {
                i += 1;
            }
            if i >= to || src[i] != c {
                return Err(error("quoted text not closed on its line"));
            }
            i += 1;
            PosKind::Quoted
        } else if c == b'*' {
            // Untaught components print as `********`.
            while i < to && src[i] == b'*' {
                i += 1;
            }
            PosKind::Untaught
        } else {
            i += 1;
            PosKind::Punct(c)
        };
        self.i = i;
        Ok(kind)
    }
}

/// End of the unsigned decimal `12`, `12.5`, `.5`, `1.0e-3` starting at `i`.
fn scan_decimal(src: &[u8], mut i: usize, to: usize) -> usize {
    let digits = |src: &[u8], mut i: usize| {
        while i < to && src[i].is_ascii_digit() {
            i += 1;
        }
        i
    };
    i = digits(src, i);
    if i < to && src[i] == b'.' {
        i = digits(src, i + 1);
    }
    if i < to && (src[i] == b'e' || src[i] == b'E') {
        let mut k = i + 1;
        if k < to && (src[k] == b'+' || src[k] == b'-') {
            k += 1;
        }
        let e = digits(src, k);
        if e > k {
            i = e;
        }
    }
    i
}
// ---------------------------------------------------------------------------
// /MN: program lines
// ---------------------------------------------------------------------------

/// A reference `P[n]`, `P[n:comment]` or `PR[n]` in a motion line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PosRef {
    /// `P[n]`: a position of the `/POS` section.
    Local(u32),
    /// `PR[n]`: a position register, held by the controller, not in the file.
    Register(u32),
}

/// Reads a `P[..]`/`PR[..]` at `s[i..]` (after optional spaces); returns the reference, the
/// byte index (in `s`) where it starts, and the index after its `]`.
fn read_pos_ref(s: &[u8], mut i: usize) -> Option<(PosRef, usize, usize)> {
    while i < s.len() && (s[i] == b' ' || s[i] == b'\t') {
        i += 1;
    }
    let start = i;
    let register = if s[i..].starts_with(b"PR[") {
        i += 3;
        true
    } else if s[i..].starts_with(b"P[") {
        i += 2;
        false
    } else {
        return None;
    };
    let digits_start = i;
    while i < s.len() && s[i].is_ascii_digit() {
        i += 1;
    }
    if i == digits_start {
        return None;
    }
    let index: u32 = std::str::from_utf8(&s[digits_start..i])
        .ok()?
        .parse()
        .ok()?;
    if i < s.len() && s[i] == b':' {
        while i < s.len() && s[i] != b']' && s[i] != b'\n' {
            i += 1;
        }
    }
    if i >= s.len() || s[i] != b']' {
        return None;
    }
    let r = if register {
        PosRef::Register(index)
    } else {
        PosRef::Local(index)
    };
    Some((r, start, i + 1))
}

fn parse_error(file: &str, line: usize, col: usize, reason: &str) -> ProgramError {
    ProgramError::Syntax {
        at: Location {
            file: file.to_string(),
            line,
            column: col,
        },
        reason: reason.to_string(),
    }
}

// ---------------------------------------------------------------------------
// /POS entries
// ---------------------------------------------------------------------------

/// One taught position (group 1).
#[derive(Debug, Clone)]
struct PosEntry {
    target: Target,
    uf: Option<u32>,
    ut: Option<u32>,
    /// The components printed as `*` (not taught): the position has no value.
    untaught: Vec<String>,
}

fn small_int(file: &SourceFile, t: &PosTok, what: &str) -> Result<u32> {
    let s = std::str::from_utf8(&file.bytes[t.start..t.end]).unwrap_or("");
    s.parse::<u32>().map_err(|_| {
        parse_error(
            &file.name,
            t.line,
            t.col,
            &format!("{what} must be a whole number, found `{s}`"),
        )
    })
}

/// Tokens lexed ahead at a time while the `/POS` section is read.
const LEX_AHEAD: usize = 4096;

/// Parses the `/POS` section into entries by position number; lines with a second motion
/// group are returned for the not-understood list. The tokens are lexed as the entries are
/// read, so that at most an entry and [`LEX_AHEAD`] tokens are held; the errors are those of
/// lexing the whole section first and reading it afterwards (an entry that does not end
/// before the tokens lexed so far is read again with more, up to the end of the section).
fn parse_positions(
    file: &SourceFile,
    index: usize,
    mut lexer: PosLexer<'_>,
) -> Result<(HashMap<u32, PosEntry>, Vec<usize>)> {
    let mut out = HashMap::new();
    let mut multi_group = Vec::new();
    let mut buf: Vec<PosTok> = Vec::new();
    let mut pos = 0usize;
    let mut done = false;
    loop {
        let window = &buf[pos..];
        if !window.is_empty() {
            match parse_position(file, index, window, &out) {
                Ok(p) if p.next < window.len() || done => {
                    if let Some(line) = p.multi_group_line
                        && !multi_group.contains(&line)
                    {
                        multi_group.push(line);
                    }
                    out.insert(p.number, p.entry);
                    pos += p.next;
                    continue;
                }
                Err(e) if done => return Err(e),
                _ => {}
            }
        } else if done {
            return Ok((out, multi_group));
        }
        buf.drain(..pos);
        pos = 0;
        let want = buf.len() + LEX_AHEAD.max(buf.len());
        while buf.len() < want {
            match lexer.next_token()? {
                Some(t) => buf.push(t),
                None => {
                    done = true;
                    break;
                }
            }
        }
    }
}

/// One `/POS` entry read by [`parse_position`].
struct ParsedPos {
    /// Its position number `n` of `P[n]`.
    number: u32,
    entry: PosEntry,
    /// Index of the token after its `;`.
    next: usize,
    /// Its line, when it has a motion group other than group 1.
    multi_group_line: Option<usize>,
}

/// Reads the `/POS` entry `P[n]{ .. };` that starts at `toks[0]`; `known` holds the entries
/// read before it.
fn parse_position(
    file: &SourceFile,
    index: usize,
    toks: &[PosTok],
    known: &HashMap<u32, PosEntry>,
) -> Result<ParsedPos> {
    let src = &file.bytes;
    let tx = |t: &PosTok| std::str::from_utf8(&src[t.start..t.end]).unwrap_or("");
    let err = |t: &PosTok, what: &str| {
        parse_error(
            &file.name,
            t.line,
            t.col,
            &format!(
                "{what}, found `{}`",
                String::from_utf8_lossy(&src[t.start..t.end])
            ),
        )
    };
    let end_err = |what: &str| {
        let (line, col) = toks.last().map_or((1, 1), |t| (t.line, t.col));
        parse_error(
            &file.name,
            line,
            col,
            &format!("{what}: the /POS section ends first"),
        )
    };
    let i = 0usize;
    let mut multi_group = false;
    {
        let head = toks[i];
        if !(head.kind == PosKind::Ident && tx(&head) == "P") {
            return Err(err(&head, "expected a position `P[n]{`"));
        }
        let get = |k: usize| toks.get(k).copied();
        let open = get(i + 1).ok_or_else(|| end_err("expected `[`"))?;
        if !(open.kind == PosKind::Punct(b'[')) {
            return Err(err(&open, "expected `[` after P"));
        }
        let num = get(i + 2).ok_or_else(|| end_err("expected the position number"))?;
        if num.kind != PosKind::Number {
            return Err(err(&num, "expected the position number"));
        }
        let n = small_int(file, &num, "a position number")?;
        // Skip the optional `:"comment"` up to `]`, then `{`.
        let mut k = i + 3;
        let mut depth = 1;
        while let Some(t) = get(k) {
            k += 1;
            match t.kind {
                PosKind::Punct(b'[') => depth += 1,
                PosKind::Punct(b']') => {
                    depth -= 1;
                    if depth == 0 {
                        break;
                    }
                }
                PosKind::Punct(b'{' | b'}' | b';') => {
                    return Err(err(&t, "unbalanced bracket: `[` of P[] is not closed"));
                }
                _ => {}
            }
        }
        if depth != 0 {
            return Err(end_err("unbalanced bracket: `[` of P[] is not closed"));
        }
        let brace = get(k).ok_or_else(|| end_err("expected `{`"))?;
        if brace.kind != PosKind::Punct(b'{') {
            return Err(err(&brace, "expected `{` after P[..]"));
        }
        k += 1;
        // Groups until `}`.
        let mut group = 0u32;
        let mut uf = None;
        let mut ut = None;
        let mut config: Option<PosTok> = None;
        let mut cart: [Option<PosTok>; 6] = [None; 6];
        let mut joints: Vec<(u32, PosTok)> = Vec::new();
        let mut untaught: Vec<String> = Vec::new();
        loop {
            let t = get(k)
                .ok_or_else(|| end_err("unbalanced bracket: `{` of the position is not closed"))?;
            match t.kind {
                PosKind::Punct(b'}') => {
                    k += 1;
                    break;
                }
                PosKind::Punct(b',') => {
                    k += 1;
                    continue;
                }
                PosKind::Ident => {}
                _ => return Err(err(&t, "expected a field name")),
            }
            let key = tx(&t).to_string();
            let sep = get(k + 1).ok_or_else(|| end_err("expected `:` or `=`"))?;
            if !matches!(sep.kind, PosKind::Punct(b':' | b'=')) {
                return Err(err(&sep, &format!("expected `:` or `=` after {key}")));
            }
            if key.len() >= 3
                && key.starts_with("GP")
                && key[2..].bytes().all(|b| b.is_ascii_digit())
            {
                group = key[2..].parse().unwrap_or(0);
                if group != 1 {
                    multi_group = true;
                }
                k += 2;
                continue;
            }
            let value =
                get(k + 2).ok_or_else(|| end_err(&format!("expected the value of {key}")))?;
            k += 3;
            // An optional unit word after the value.
            if let Some(u) = get(k)
                && u.kind == PosKind::Ident
                && get(k + 1).is_none_or(|x| !matches!(x.kind, PosKind::Punct(b':' | b'=')))
            {
                k += 1;
            }
            if group != 1 {
                continue;
            }
            match key.as_str() {
                "UF" => uf = Some(small_int(file, &value, "UF")?),
                "UT" => ut = Some(small_int(file, &value, "UT")?),
                "CONFIG" => {
                    if value.kind != PosKind::Quoted {
                        return Err(err(
                            &value,
                            "CONFIG is a quoted string like 'N U T, 0, 0, 0'",
                        ));
                    }
                    config = Some(value);
                }
                "X" | "Y" | "Z" | "W" | "P" | "R" if value.kind == PosKind::Untaught => {
                    untaught.push(key.clone());
                }
                // An untaught robot axis makes the position untaught; an external axis is kept.
                _ if value.kind == PosKind::Untaught
                    && key.len() >= 2
                    && key.starts_with('J')
                    && key[1..].bytes().all(|b| b.is_ascii_digit()) =>
                {
                    untaught.push(key.clone());
                }
                _ if value.kind == PosKind::Untaught
                    && key.len() >= 2
                    && key.starts_with('E')
                    && key[1..].bytes().all(|b| b.is_ascii_digit()) => {}
                "X" | "Y" | "Z" | "W" | "P" | "R" => {
                    if value.kind != PosKind::Number {
                        return Err(err(&value, &format!("malformed number for {key}")));
                    }
                    let slot = "XYZWPR".find(key.as_str()).unwrap_or(0);
                    cart[slot] = Some(value);
                }
                _ if key.len() >= 2
                    && (key.starts_with('J') || key.starts_with('E'))
                    && key[1..].bytes().all(|b| b.is_ascii_digit()) =>
                {
                    if value.kind != PosKind::Number {
                        return Err(err(&value, &format!("malformed number for {key}")));
                    }
                    if let Some(axis) = key.strip_prefix('J') {
                        joints.push((axis.parse().unwrap_or(0), value));
                    }
                }
                _ => {}
            }
        }
        let semi = get(k).ok_or_else(|| end_err("expected `;` after the position"))?;
        if semi.kind != PosKind::Punct(b';') {
            return Err(err(&semi, "expected `;` after `}`"));
        }
        let next = k + 1;
        let field = |t: &PosTok| -> Result<NumberField> {
            let text = &src[t.start..t.end];
            let s = std::str::from_utf8(text).unwrap_or("");
            let value: f64 = s.parse().map_err(|_| {
                parse_error(
                    &file.name,
                    t.line,
                    t.col,
                    &format!("malformed number `{s}`"),
                )
            })?;
            if !value.is_finite() {
                return Err(parse_error(
                    &file.name,
                    t.line,
                    t.col,
                    &format!("number `{s}` is out of range"),
                ));
            }
            Ok(NumberField {
                span: file.span(index, t.start, t.end),
                value,
                decimals: printed_decimals(text.strip_prefix(b"-").unwrap_or(text)),
            })
        };
        let name = format!("P[{n}]");
        let target = if !untaught.is_empty() {
            // Not taught: the robot has nowhere to go until it is; nothing to correct.
            Target::Unknown(name.clone())
        } else if cart.iter().any(Option::is_some) {
            if !joints.is_empty() {
                return Err(parse_error(
                    &file.name,
                    head.line,
                    head.col,
                    &format!("{name} has both X..R and J values"),
                ));
            }
            let mut fields = Vec::with_capacity(6);
            for (slot, t) in cart.iter().enumerate() {
                let t = t.ok_or_else(|| {
                    parse_error(
                        &file.name,
                        head.line,
                        head.col,
                        &format!("{name} has no {}", &"XYZWPR"[slot..=slot]),
                    )
                })?;
                fields.push(field(&t)?);
            }
            let v: Vec<f64> = fields.iter().map(|f| f.value).collect();
            // `matrix_from_rpy` is orthonormal by construction; the direct (non-iterative)
            // conversion keeps it exact.
            let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
                matrix_from_rpy([v[3].to_radians(), v[4].to_radians(), v[5].to_radians()]),
            ));
            let pose = Isometry3::from_parts(
                Translation3::from(Vector3::new(v[0], v[1], v[2]) * 1e-3),
                rotation,
            );
            let config = match config {
                Some(c) => Configuration::Fanuc {
                    text: String::from_utf8_lossy(&src[c.start + 1..c.end - 1]).into_owned(),
                    span: file.span(index, c.start + 1, c.end - 1),
                },
                None => Configuration::None,
            };
            Target::Cartesian(Box::new(CartesianTarget {
                pose,
                config,
                encoding: FANUC_ENCODING,
                fields,
                name: Some(name.clone()),
                decl_line: head.line,
                decl_file: index,
            }))
        } else if !joints.is_empty() {
            joints.sort_by_key(|(j, _)| *j);
            let fields = joints
                .iter()
                .map(|(_, t)| field(t))
                .collect::<Result<Vec<_>>>()?;
            Target::Joints(JointTarget {
                joints: fields.iter().map(|f| f.value.to_radians()).collect(),
                unit: AngleUnit::Deg,
                fields,
                name: Some(name.clone()),
                decl_line: head.line,
                decl_file: index,
            })
        } else {
            Target::Unknown(name.clone())
        };
        if known.contains_key(&n) {
            return Err(parse_error(
                &file.name,
                head.line,
                head.col,
                &format!("{name} is defined twice in /POS"),
            ));
        }
        Ok(ParsedPos {
            number: n,
            entry: PosEntry {
                target,
                uf,
                ut,
                untaught,
            },
            next,
            multi_group_line: multi_group.then_some(head.line),
        })
    }
}

// ---------------------------------------------------------------------------
// /MN lines
// ---------------------------------------------------------------------------

/// TCP speed of a motion's speed word (`500mm/sec`, `240cm/min`, `20inch/min`), m/s.
fn speed_of(rest: &str) -> Option<f64> {
    let word = rest.split_whitespace().next()?;
    let digits = word
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(word.len());
    let value: f64 = word[..digits].parse().ok()?;
    match &word[digits..] {
        "mm/sec" => Some(value * 1e-3),
        "cm/min" => Some(value * 0.01 / 60.0),
        "inch/min" => Some(value * 0.0254 / 60.0),
        _ => None,
    }
}

fn frame_name(uf: Option<u32>) -> Option<FrameRef> {
    match uf {
        None | Some(0) => None,
        Some(n) => Some(FrameRef {
            name: format!("UF{n}"),
            decl: None,
        }),
    }
}

fn tool_name(ut: Option<u32>) -> Option<FrameRef> {
    ut.map(|n| FrameRef {
        name: format!("UT{n}"),
        decl: None,
    })
}

/// A `name=number` selection (`UFRAME_NUM=1`): `Some(Some(n))`, `Some(None)` when the value
/// is not a number (a register), `None` when the line is not that selection.
fn selection(body: &str, word: &str) -> Option<Option<u32>> {
    let rest = body.strip_prefix(word)?.trim_start().strip_prefix('=')?;
    let value = rest.trim_end().trim_end_matches(';').trim();
    Some(value.parse::<u32>().ok())
}

fn parse_fanuc(files: Vec<SourceFile>) -> Result<Program> {
    let mut motions = Vec::new();
    let mut not_understood = Vec::new();
    for (index, file) in files.iter().enumerate() {
        read_file(file, index, &mut motions, &mut not_understood)?;
    }
    let mut program = Program::new("fanuc-ls", files);
    program.motions = motions;
    program.not_understood = not_understood;
    Ok(program)
}

fn read_file(
    file: &SourceFile,
    index: usize,
    motions: &mut Vec<Motion>,
    not_understood: &mut Vec<NotUnderstood>,
) -> Result<()> {
    let n_lines = file.line_count();
    let mut mn = None;
    let mut pos = None;
    let mut end = None;
    for l in 1..=n_lines {
        let t = file.line_bytes(l).trim_ascii();
        let is =
            |w: &[u8]| t.starts_with(w) && t.get(w.len()).is_none_or(|c| c.is_ascii_whitespace());
        if is(b"/MN") {
            mn = Some(l);
        } else if is(b"/POS") {
            pos = Some(l);
        } else if is(b"/END") {
            end = Some(l);
        }
    }
    let Some(mn) = mn else {
        return Err(syntax(
            file,
            0,
            "no /MN section: this is not a Fanuc LS program",
        ));
    };
    let nu = |line: usize| NotUnderstood {
        file: index,
        line,
        text: String::from_utf8_lossy(file.line_bytes(line))
            .trim()
            .to_string(),
    };
    let mut positions = HashMap::new();
    let mut pending: Vec<PendingPos> = Vec::new();
    let mut multi_group: Vec<usize> = Vec::new();
    if let Some(p) = pos {
        let from = file.line_range(p).end;
        let to = end.map_or(file.bytes.len(), |e| file.line_range(e).start);
        // The /POS line itself ends at `from`; tokens start on the next line.
        let (line, line_start) = if from < file.bytes.len() {
            let next = (from..file.bytes.len())
                .find(|&b| file.bytes[b] == b'\n')
                .map_or(file.bytes.len(), |b| b + 1);
            (p + 1, next)
        } else {
            (p + 1, from)
        };
        let lexer = PosLexer::new(
            &file.bytes,
            line_start.min(to),
            to,
            line,
            line_start,
            &file.name,
        );
        let (entries, multi) = parse_positions(file, index, lexer)?;
        positions = entries;
        not_understood.extend(multi.iter().map(|&l| nu(l)));
        multi_group = multi;
    }
    let mn_end = pos.or(end).unwrap_or(n_lines + 1);
    // Group physical lines into instructions: `n:` starts one, `:` continues it.
    let mut instr: Vec<(usize, usize, usize)> = Vec::new(); // (line, body byte start, body byte end)
    let mut groups: Vec<Vec<(usize, usize, usize)>> = Vec::new();
    for l in mn + 1..mn_end {
        let r = file.line_range(l);
        let bytes = &file.bytes[r.clone()];
        let lead = bytes.iter().take_while(|c| c.is_ascii_whitespace()).count();
        if lead == bytes.len() {
            continue;
        }
        let digits = bytes[lead..]
            .iter()
            .take_while(|c| c.is_ascii_digit())
            .count();
        let numbered = digits > 0 && bytes.get(lead + digits) == Some(&b':');
        let continued = digits == 0 && bytes[lead] == b':';
        let body_start = if numbered {
            r.start + lead + digits + 1
        } else if continued {
            r.start + lead + 1
        } else {
            r.start + lead
        };
        if !continued && !instr.is_empty() {
            groups.push(std::mem::take(&mut instr));
        }
        instr.push((l, body_start, r.end));
    }
    if !instr.is_empty() {
        groups.push(instr);
    }
    let mut uframe: Option<u32> = Some(0);
    let mut utool: Option<u32> = None;
    for g in groups {
        let (line, b0, e0) = g[0];
        let body_bytes = &file.bytes[b0..e0];
        let body = String::from_utf8_lossy(body_bytes);
        let body = body.trim();
        if body.starts_with("//") || body.starts_with('!') {
            continue;
        }
        if let Some(sel) = selection(body, "UFRAME_NUM") {
            uframe = sel;
            if sel.is_none() {
                not_understood.push(nu(line));
            }
            continue;
        }
        if let Some(sel) = selection(body, "UTOOL_NUM") {
            utool = sel;
            if sel.is_none() {
                not_understood.push(nu(line));
            }
            continue;
        }
        let letter = body.as_bytes().first().copied();
        let after_letter = body.get(1..).unwrap_or("");
        let is_motion = matches!(letter, Some(b'J' | b'L' | b'C' | b'A'))
            && after_letter.starts_with([' ', '\t'])
            && {
                let t = after_letter.trim_start();
                t.starts_with("P[") || t.starts_with("PR[")
            };
        if !is_motion {
            let uses_positions = body.contains("P[")
                || body.starts_with("UFRAME[")
                || body.starts_with("UTOOL[")
                || body.contains("OFFSET CONDITION");
            if uses_positions {
                not_understood.push(nu(line));
            }
            continue;
        }
        // Byte offset of the motion letter in the file.
        let lead = body_bytes
            .iter()
            .take_while(|c| c.is_ascii_whitespace())
            .count();
        let letter_at = b0 + lead;
        let line_bytes = &file.bytes[..e0];
        let Some((first, first_at, first_end)) = read_pos_ref(line_bytes, letter_at + 1) else {
            not_understood.push(nu(line));
            continue;
        };
        let kind = match letter {
            Some(b'J') => MoveKind::Joint,
            Some(b'L') => MoveKind::Linear,
            _ => MoveKind::Circular,
        };
        let mut listed = false;
        let mut list = |not_understood: &mut Vec<NotUnderstood>| {
            if !listed {
                not_understood.push(nu(line));
                listed = true;
            }
        };
        if letter == Some(b'A') {
            list(not_understood);
        }
        // A position of /POS is named here and put into the motion once the whole file is
        // read (`fill_positions`); the motion holds an empty placeholder until then.
        let resolve = |r: PosRef, at: usize| -> Result<Resolved> {
                match r {
                    PosRef::Local(n) => match positions.get(&n) {
                        Some(p) => Ok((
                            Target::Unknown(String::new()),
                            Some(n),
                            frame_name(p.uf),
                            tool_name(p.ut),
                        )),
                        None => Err(ProgramError::Undeclared {
                            at: file.location(at),
                            kind: "target",
                            name: format!("P[{n}]"),
                            hint: "; the /POS section has no entry for it".into(),
                        }),
                    },
                    PosRef::Register(n) => Ok((
                        Target::Unknown(format!("PR[{n}]")),
                        None,
                        frame_name(uframe),
                        tool_name(utool),
                    )),
                }
            };
        let (mut target, mut target_pos, mut frame, mut tool) = resolve(first, first_at)?;
        let mut refs = vec![first];
        let mut via = None;
        let mut via_pos = None;
        let mut rest_start = first_end;
        let mut rest_end = e0;
        if letter == Some(b'C') {
            // The end point is the first thing on the continuation line.
            let second = g
                .get(1)
                .and_then(|&(_, b, e)| read_pos_ref(&file.bytes[..e], b).map(|r| (r, e)));
            let Some(((second, second_at, second_end), e1)) = second else {
                not_understood.push(nu(line));
                continue;
            };
            let (t2, p2, f2, tl2) = resolve(second, second_at)?;
            refs.push(second);
            via = Some(target);
            via_pos = target_pos;
            target = t2;
            target_pos = p2;
            frame = f2.or(frame);
            tool = tl2.or(tool);
            rest_start = second_end;
            rest_end = e1;
        }
        let position = |n: u32| positions.get(&n).map(|p| &p.target);
        let target_ref = target_pos.and_then(position).unwrap_or(&target);
        let via_ref = via_pos.and_then(position).or(via.as_ref());
        if matches!(first, PosRef::Register(_)) || matches!(target_ref, Target::Unknown(_)) {
            list(not_understood);
        }
        let mut all_text = String::new();
        for &(_, b, e) in &g {
            all_text.push_str(&String::from_utf8_lossy(&file.bytes[b..e]));
            all_text.push(' ');
        }
        let upper = all_text.to_ascii_uppercase();
        let words: Vec<&str> = upper
            .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .filter(|w| !w.is_empty())
            .collect();
        let has = |w: &str| words.contains(&w);
        let mut form = MotionForm::Absolute;
        let mut issues = Vec::new();
        for r in &refs {
            if let PosRef::Local(n) = r
                && let Some(p) = positions.get(n)
                && !p.untaught.is_empty()
            {
                issues.push(format!(
                    "P[{n}] is not taught ({} printed as `*`): the controller stops at this \
                     motion until the position is taught; there is nothing to correct",
                    p.untaught.join(", ")
                ));
            }
        }
        if letter == Some(b'A') {
            issues.push(
                "circular arc motion (A): the arc through several points is not modelled".into(),
            );
        }
        let mut increment = None;
        if has("INC") {
            form = MotionForm::Relative;
            // A Cartesian increment along the user frame's axes that does not turn the tool
            // is corrected by turning it; anything else is flagged.
            match (target_ref, letter) {
                (Target::Cartesian(t), Some(b'J' | b'L'))
                    if t.fields.len() == 6 && t.fields[3..].iter().all(|f| f.value == 0.0) =>
                {
                    increment = Some(Increment {
                        frame: IncrementFrame::Frame,
                        translation: [Some(t.fields[0]), Some(t.fields[1]), Some(t.fields[2])],
                        metres_per_unit: 1e-3,
                        rotates: false,
                    });
                }
                _ => issues.push(
                    "incremental motion (INC) that turns the tool or moves the joints: the \
                     position is an increment from where the robot is, not a point in the \
                     user frame, and is not corrected"
                        .into(),
                ),
            }
        }
        if has("TOOL_OFFSET") {
            form = MotionForm::Offset;
            issues.push(
                "Tool_Offset: the target is shifted by a tool-frame offset the controller holds \
                 (a register or the TOOL_OFFSET CONDITION); its value is not in the program"
                    .into(),
            );
        } else if has("VOFFSET") {
            form = MotionForm::Offset;
            issues.push(
                "VOFFSET: the target is shifted by a vision offset measured at run time".into(),
            );
        } else if has("OFFSET") {
            form = MotionForm::Offset;
            issues.push(
                "Offset: the target is shifted by a position register offset (in the user \
                 frame's axes) that the correction does not turn; its value is not in the program"
                    .into(),
            );
        }
        if has("COORD") {
            issues.push(
                "coordinated motion (COORD): the user frame moves with the leader group, the \
                 correction assumes a fixed frame"
                    .into(),
            );
        }
        let decl_lines = [Some(target_ref), via_ref]
            .into_iter()
            .flatten()
            .filter_map(|t| match t {
                Target::Cartesian(c) => Some(c.decl_line),
                Target::Joints(j) => Some(j.decl_line),
                Target::Unknown(_) => None,
            })
            .collect::<Vec<_>>();
        if decl_lines.iter().any(|l| multi_group.contains(l)) {
            issues.push(
                "the position also drives a second motion group (a rail or positioner, kept as \
                 printed): the correction assumes that the robot base and the user frame do not \
                 move with it"
                    .into(),
            );
        }
        if !issues.is_empty() {
            list(not_understood);
        }
        let speed_m_s = speed_of(&String::from_utf8_lossy(&file.bytes[rest_start..rest_end]));
        crate::limits::check_motion_count(motions.len(), file, line)?;
        for (n, via) in [(target_pos, false), (via_pos, true)] {
            if let Some(number) = n {
                pending.push(PendingPos {
                    motion: motions.len(),
                    via,
                    number,
                });
            }
        }
        motions.push(Motion {
            kind,
            target,
            via,
            frame: frame.clone(),
            tool,
            speed_m_s,
            file: index,
            line,
            form,
            frame_source: crate::model::FrameSource::of(&frame),
            offset: None,
            issues,
            condition: None,
            execution: None,
            increment,
        });
    }
    fill_positions(motions, pending, positions);
    Ok(())
}

/// A target and where it comes from, as a motion line names it: the target (an empty
/// placeholder for a `/POS` position), the position's number, its user frame and tool.
type Resolved = (Target, Option<u32>, Option<FrameRef>, Option<FrameRef>);

/// A motion's target (or via point) to be filled from a `/POS` position.
struct PendingPos {
    /// Index in the program's motions.
    motion: usize,
    /// The via point, not the end point.
    via: bool,
    /// The position number.
    number: u32,
}

/// Puts each `/POS` position into the motions that name it, once the file is read: a copy
/// for each use but the last, which takes the position itself (a position used once is then
/// held once, not twice).
fn fill_positions(
    motions: &mut [Motion],
    pending: Vec<PendingPos>,
    mut positions: HashMap<u32, PosEntry>,
) {
    let mut uses: HashMap<u32, usize> = HashMap::with_capacity(pending.len());
    for p in &pending {
        *uses.entry(p.number).or_insert(0) += 1;
    }
    for p in &pending {
        let Some(left) = uses.get_mut(&p.number) else {
            continue;
        };
        *left -= 1;
        let target = if *left == 0 {
            positions.remove(&p.number).map(|e| e.target)
        } else {
            positions.get(&p.number).map(|e| e.target.clone())
        };
        if let (Some(target), Some(m)) = (target, motions.get_mut(p.motion)) {
            if p.via {
                m.via = Some(target);
            } else {
                m.target = target;
            }
        }
    }
}
