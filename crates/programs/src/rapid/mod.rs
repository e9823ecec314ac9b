//! ABB RAPID (`.mod`, `.modx`, `.prg`): modules with `robtarget`, `jointtarget`, `tooldata`
//! and `wobjdata` declarations and `MoveJ`/`MoveL`/`MoveC`/`MoveAbsJ` instructions.
//!
//! What is read, after ABB's *RAPID Instructions, Functions and Data types* reference:
//!
//! - `robtarget` `[[x,y,z],[q1,q2,q3,q4],[cf1,cf4,cf6,cfx],[eax_a,..,eax_f]]`: position in
//!   mm, orientation a unit quaternion with `q1` the scalar part (w, x, y, z), configuration
//!   `confdata`, external axes (`9E9` = not used; never changed). Declared (`CONST`, `PERS`,
//!   `VAR`, with `LOCAL`/`TASK`) or written inline in a motion.
//! - `jointtarget` `[[rax_1..rax_6],[eax_a..eax_f]]`: robot axes in degrees.
//! - `tooldata` `[robhold,[[x,y,z],[q1..q4]],[mass,[cog],[aom],ix,iy,iz]]`: `tframe` is the
//!   tool's `flange_from_tcp`.
//! - `wobjdata` `[robhold,ufprog,ufmec,[[x,y,z],[q]],[[x,y,z],[q]]]`: the user frame `uframe`
//!   (`base_from_user`) and the object frame `oframe` (`user_from_object`); targets are
//!   relative to the object frame, `base_from_tcp = uframe * oframe * target`.
//! - `MoveJ`/`MoveL` `ToPoint, Speed, Zone, Tool [\WObj:=..]`, `MoveC CirPoint, ToPoint, ..`,
//!   `MoveAbsJ ToJointPos, ..`, and their `DO`/`Sync` variants; optional arguments
//!   (`\Conc`, `\ID`, `\T:=`, `\Z:=`, `\NoEOffs`) are skipped. RoboDK's `tool,\WObj:=wobj`
//!   (comma before the switch) is accepted as well.
//!
//! `tool0` and `wobj0` are the controller's built-in identities (flange and robot base):
//! motions with them have no tool / no frame in the model. A tool or work object declared in
//! another module (or a system module) is a named frame without a value.
//!
//! RAPID names are case-insensitive; so are the instruction names here.
//!
//! Control flow: a compact `IF cond instruction;` is read as its instruction; motions in an
//! `IF`/`TEST`/`WHILE` branch, a compact `IF` or an `ERROR`/`UNDO`/`BACKWARD` handler carry
//! the condition they run under ([`Motion::condition`]), which their verdict states. The
//! procedure calls from `main` are followed (at most [`MAX_CALL_DEPTH`] deep; a recursive
//! call is listed and not followed): each motion reached gets its rank in execution order
//! ([`Motion::execution`]), and a work object passed as a routine parameter is resolved per
//! call through the chain of calls. When every call passes the same work object the motion
//! is in that frame; when calls pass different ones (or an expression) the motion is not
//! corrected and its reason names each call. A target passed as a parameter is not resolved.
//!
//! Passed through and listed in `not_understood`: statements that use a target, tool or work
//! object in a way not modelled (`Offs(p10,0,0,50)`, `RelTool`, `p10.trans.z := ..`,
//! `rdkTool.tframe := ..`, program displacement `PDispOn`/`PDispSet`, `EOffsSet`, other
//! motion instructions such as `TriggL` or `SearchL`), arrays of targets, declarations whose
//! values are expressions, and robot-held or coordinated work objects.
//!
//! A correction keeps `confdata` as printed: recomputing `cf1`/`cf4`/`cf6`/`cfx` needs the
//! joint solution of the corrected pose, so such targets are "configuration not re-checked".

use std::collections::HashMap;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use robocal_kinematics::pose::{AngleUnit, LengthUnit, PoseConvention};

use crate::dialect::Dialect;
use crate::error::{Location, ProgramError, Result};
use crate::model::{
    CartesianTarget, Configuration, FrameRef, FrameSource, JointTarget, Motion, MotionForm,
    MoveKind, NotUnderstood, NumberField, PoseDecl, PoseEncoding, Program, SourceFile, Span,
    Target, TargetOffset,
};

/// The ABB RAPID dialect.
#[derive(Debug, Clone, Copy, Default)]
pub struct Rapid;

/// How RAPID prints a pose: mm and a `w, x, y, z` quaternion.
pub const RAPID_ENCODING: PoseEncoding = PoseEncoding {
    convention: PoseConvention::Quaternion,
    length: LengthUnit::Mm,
    angle: AngleUnit::Deg,
};

impl Dialect for Rapid {
    fn notation_label(&self) -> (&'static str, &'static str) {
        ("ABB (wobjdata uframe)", "mm, quaternion q1 = scalar")
    }

    fn name(&self) -> &'static str {
        "rapid"
    }

    fn extensions(&self) -> &'static [&'static str] {
        &["mod", "modx", "prg", "sys"]
    }

    fn detect(&self, text: &[u8]) -> bool {
        let head = &text[..text.len().min(64 * 1024)];
        let lower = head.to_ascii_lowercase();
        let has = |w: &[u8]| lower.windows(w.len()).any(|x| x == w);
        has(b"module") && (has(b"endmodule") || has(b"robtarget") || has(b"movel") || has(b"movej"))
    }

    fn parse(&self, files: Vec<SourceFile>) -> Result<Program> {
        parse_rapid(files)
    }

    fn notation(&self, pose: &Isometry3<f64>) -> String {
        rapid_notation(pose)
    }

    fn aliases(&self) -> &'static [&'static str] {
        &["abb"]
    }

    fn export(
        &self,
        motions: &[crate::path::PathMotion],
        tool: Option<&Isometry3<f64>>,
        source: &str,
    ) -> Result<crate::export::Export> {
        crate::export::to_rapid(motions, tool, source)
    }
}

/// A pose in RAPID's `pose` notation, `[[x,y,z],[q1,q2,q3,q4]]` (mm, quaternion `w` first,
/// `w >= 0`), as typed for a `wobjdata` `uframe` or a `tooldata` `tframe`.
pub fn rapid_notation(pose: &Isometry3<f64>) -> String {
    let t = pose.translation.vector * 1000.0;
    let q = pose.rotation.into_inner();
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    let f = |v: f64, d: usize| crate::rewrite::format_number(v, d as u16);
    format!(
        "[[{},{},{}],[{},{},{},{}]]",
        f(t.x, 3),
        f(t.y, 3),
        f(t.z, 3),
        f(s * q.w, 8),
        f(s * q.i, 8),
        f(s * q.j, 8),
        f(s * q.k, 8)
    )
}
// ---------------------------------------------------------------------------
// Lexer
// ---------------------------------------------------------------------------

/// What a RAPID token is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum TokKind {
    Ident,
    Number,
    Str,
    /// `:=`
    Assign,
    /// Any other single character (brackets, comma, backslash, operators).
    Punct(u8),
}

/// One token: its kind, byte range in the source and 1-based line/column of its start.
#[derive(Debug, Clone, Copy)]
struct Token {
    kind: TokKind,
    start: usize,
    end: usize,
    line: usize,
    col: usize,
}

impl Token {
    fn is_punct(&self, c: u8) -> bool {
        self.kind == TokKind::Punct(c)
    }
}

/// The RAPID tokeniser: comments (`!` to the end of the line), whitespace and the `%%%`
/// header block of .prg/.mod files are dropped. Numbers are unsigned here; a sign is a
/// separate `-`/`+` token. It yields one token at a time, so a file is read without holding
/// all of its tokens; [`Lexer::statement`] reads again the tokens of one statement found
/// before.
struct Lexer<'a> {
    src: &'a [u8],
    file: &'a str,
    /// Next byte to read.
    i: usize,
    /// Where reading stops (the end of the file, or of a statement read again).
    end: usize,
    /// 1-based line of byte `i`.
    line: usize,
    /// Byte offset where that line starts.
    line_start: usize,
    at_line_start: bool,
    in_header: bool,
}

impl<'a> Lexer<'a> {
    /// A lexer over the whole file.
    fn new(src: &'a [u8], file: &'a str) -> Lexer<'a> {
        Lexer {
            src,
            file,
            i: 0,
            end: src.len(),
            line: 1,
            line_start: 0,
            at_line_start: true,
            in_header: false,
        }
    }

    /// A lexer over the statement `stmt` of `file`: the same tokens, with the same lines and
    /// columns, as the whole-file lexer gave for it. Its first byte starts a token, so the
    /// whole-file lexer was outside a header there.
    fn statement(file: &'a SourceFile, stmt: &Stmt) -> Lexer<'a> {
        let (line, col) = file.line_col(stmt.start);
        Lexer {
            src: &file.bytes,
            file: &file.name,
            i: stmt.start,
            end: stmt.end,
            line,
            line_start: stmt.start + 1 - col,
            at_line_start: false,
            in_header: false,
        }
    }

    /// The next token, `None` at the end.
    fn next_token(&mut self) -> Result<Option<Token>> {
        let src = self.src;
        while self.i < self.end {
            let c = src[self.i];
            if c == b'\n' {
                self.i += 1;
                self.line += 1;
                self.line_start = self.i;
                self.at_line_start = true;
                continue;
            }
            if c == b' ' || c == b'\t' || c == b'\r' || c == 0x0c {
                self.i += 1;
                continue;
            }
            // `%%%` lines open and close the header block of .prg/.mod files; the VERSION
            // and LANGUAGE lines between them are not RAPID statements.
            if self.at_line_start && src[self.i..].starts_with(b"%%%") {
                self.in_header = !self.in_header;
                self.i = skip_to_eol(src, self.i);
                continue;
            }
            self.at_line_start = false;
            if self.in_header || c == b'!' {
                self.i = skip_to_eol(src, self.i);
                continue;
            }
            let start = self.i;
            let col = start - self.line_start + 1;
            let kind = self.token_kind(c, col)?;
            return Ok(Some(Token {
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
    fn token_kind(&mut self, c: u8, col: usize) -> Result<TokKind> {
        let (src, start) = (self.src, self.i);
        let error = |reason: &str| parse_error(self.file, self.line, col, reason);
        let mut i = start;
        let kind = if c.is_ascii_alphabetic() || c == b'_' {
            while i < src.len() && (src[i].is_ascii_alphanumeric() || src[i] == b'_') {
                i += 1;
            }
            TokKind::Ident
        } else if c.is_ascii_digit()
            || (c == b'.' && src.get(i + 1).is_some_and(u8::is_ascii_digit))
        {
            i = scan_number(src, i).ok_or_else(|| error("malformed number"))?;
            // A letter, digit or point glued to a number (`12.5.3`, `1e`, `3x`) is a typo.
            if i < src.len() && (src[i].is_ascii_alphanumeric() || src[i] == b'_' || src[i] == b'.')
            {
                let end = skip_word(src, i);
                return Err(error(&format!(
                    "malformed number `{}`",
                    String::from_utf8_lossy(&src[start..end])
                )));
            }
            TokKind::Number
        } else if c == b'"' {
            i += 1;
            loop {
                match src.get(i) {
                    None | Some(b'\n') | Some(b'\r') => {
                        return Err(error("string not closed on its line"));
                    }
                    Some(b'"') if src.get(i + 1) == Some(&b'"') => i += 2,
                    Some(b'\\') if src.get(i + 1) == Some(&b'\\') => i += 2,
                    Some(b'"') => {
                        i += 1;
                        break;
                    }
                    Some(_) => i += 1,
                }
            }
            TokKind::Str
        } else if c == b':' && src.get(i + 1) == Some(&b'=') {
            i += 2;
            TokKind::Assign
        } else {
            i += 1;
            TokKind::Punct(c)
        };
        self.i = i;
        Ok(kind)
    }
}

fn skip_to_eol(src: &[u8], mut i: usize) -> usize {
    while i < src.len() && src[i] != b'\n' {
        i += 1;
    }
    i
}

fn skip_word(src: &[u8], mut i: usize) -> usize {
    while i < src.len() && (src[i].is_ascii_alphanumeric() || src[i] == b'_' || src[i] == b'.') {
        i += 1;
    }
    i
}

/// Scans an unsigned decimal literal `123`, `1.5`, `.5`, `2.`, `9E9`, `9E+09`, `1.5e-3`
/// starting at `i`; returns the end, or `None` when an exponent has no digits.
fn scan_number(src: &[u8], mut i: usize) -> Option<usize> {
    while i < src.len() && src[i].is_ascii_digit() {
        i += 1;
    }
    if i < src.len() && src[i] == b'.' {
        i += 1;
        while i < src.len() && src[i].is_ascii_digit() {
            i += 1;
        }
    }
    if i < src.len() && (src[i] == b'e' || src[i] == b'E') {
        i += 1;
        if i < src.len() && (src[i] == b'+' || src[i] == b'-') {
            i += 1;
        }
        let digits_start = i;
        while i < src.len() && src[i].is_ascii_digit() {
            i += 1;
        }
        if i == digits_start {
            return None;
        }
    }
    Some(i)
}
// ---------------------------------------------------------------------------
// Statements
// ---------------------------------------------------------------------------

fn ident_is(src: &[u8], t: &Token, word: &str) -> bool {
    t.kind == TokKind::Ident && src[t.start..t.end].eq_ignore_ascii_case(word.as_bytes())
}

fn text<'a>(src: &'a [u8], t: &Token) -> &'a str {
    // Tokens other than strings are ASCII by construction; strings may hold any byte.
    std::str::from_utf8(&src[t.start..t.end]).unwrap_or("")
}

/// Where the statement that starts at `tokens[0]` ends (the index after its last token).
/// Routine heads (`PROC main()`), block keywords (`IF .. THEN`, `WHILE .. DO`, `ENDPROC`)
/// and labels are statements of their own; everything else ends with `;`. Brackets must
/// balance inside every statement. `tokens` runs to the end of the file, or far enough: an
/// end before the last token given does not depend on the tokens after them.
fn statement_end(src: &[u8], tokens: &[Token], file: &str) -> Result<usize> {
    let n = tokens.len();
    let start = 0usize;
    let mut j = start;
    while j < n && (ident_is(src, &tokens[j], "LOCAL") || ident_is(src, &tokens[j], "TASK")) {
        j += 1;
    }
    let head = tokens.get(j).copied().unwrap_or(tokens[start]);
    let word = if head.kind == TokKind::Ident {
        text(src, &head).to_ascii_uppercase()
    } else {
        String::new()
    };
    let end = match word.as_str() {
        "MODULE" | "PROC" | "FUNC" | "TRAP" | "TEST" | "RECORD" => {
            let mut k = j + 1;
            while k < n && tokens[k].line == head.line {
                k += 1;
            }
            k
        }
        "ENDMODULE" | "ENDPROC" | "ENDFUNC" | "ENDTRAP" | "ENDIF" | "ENDWHILE" | "ENDFOR"
        | "ENDTEST" | "ENDRECORD" | "ELSE" | "UNDO" | "BACKWARD" => j + 1,
        "ERROR" => {
            // `ERROR (ERR_A, ERR_B)`: the list closes at the first `)` after its `(`.
            if tokens.get(j + 1).is_some_and(|t| t.is_punct(b'(')) {
                find_at_depth0(src, tokens, j + 2, file, |t| t.is_punct(b')'))? + 1
            } else {
                j + 1
            }
        }
        "DEFAULT" if tokens.get(j + 1).is_some_and(|t| t.is_punct(b':')) => j + 2,
        "IF" | "ELSEIF" => {
            find_at_depth0(src, tokens, j + 1, file, |t| {
                ident_is(src, t, "THEN") || t.is_punct(b';')
            })? + 1
        }
        "WHILE" | "FOR" => {
            find_at_depth0(src, tokens, j + 1, file, |t| ident_is(src, t, "DO"))? + 1
        }
        "CASE" => find_at_depth0(src, tokens, j + 1, file, |t| t.is_punct(b':'))? + 1,
        _ if head.kind == TokKind::Ident && j + 1 < n && tokens[j + 1].is_punct(b':') => j + 2,
        _ => find_at_depth0(src, tokens, j, file, |t| t.is_punct(b';'))? + 1,
    };
    check_brackets(src, &tokens[start..end], file)?;
    Ok(end)
}

/// A statement found by the first reading of a file: the byte range from its first token's
/// start to its last token's end, and whether it is a data declaration.
#[derive(Debug, Clone, Copy)]
struct Stmt {
    start: usize,
    end: usize,
    decl: bool,
}

/// Tokens lexed ahead at a time while a file is cut into statements.
const LEX_AHEAD: usize = 4096;

/// Cuts `file` into statements, handing each one's tokens to `each` (the slice runs on
/// past the statement's `end`, as far as the tokens are lexed) as soon as its end is known,
/// so that at most a statement and [`LEX_AHEAD`] tokens are held. The errors are those of
/// lexing the whole file first and cutting it afterwards: a statement that does not end
/// before the tokens lexed so far is tried again with more, up to the end of the file.
fn for_each_statement(
    file: &SourceFile,
    mut each: impl FnMut(&[Token], usize),
) -> Result<()> {
    let src = &file.bytes;
    let mut lexer = Lexer::new(src, &file.name);
    let mut buf: Vec<Token> = Vec::new();
    let mut pos = 0usize;
    let mut done = false;
    loop {
        let window = &buf[pos..];
        if !window.is_empty() {
            match statement_end(src, window, &file.name) {
                Ok(end) if end < window.len() || done => {
                    each(window, end);
                    pos += end;
                    continue;
                }
                Err(e) if done => return Err(e),
                _ => {}
            }
        } else if done {
            return Ok(());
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

/// Index of the first token at or after `from` (outside brackets) that satisfies `stop`;
/// an error naming the statement's first token when the file ends first.
fn find_at_depth0(
    src: &[u8],
    tokens: &[Token],
    from: usize,
    file: &str,
    stop: impl Fn(&Token) -> bool,
) -> Result<usize> {
    let mut depth = 0i64;
    for (k, t) in tokens.iter().enumerate().skip(from) {
        if depth == 0 && stop(t) {
            return Ok(k);
        }
        match t.kind {
            TokKind::Punct(b'[' | b'(' | b'{') => depth += 1,
            TokKind::Punct(b']' | b')' | b'}') => depth -= 1,
            _ => {}
        }
        if depth < 0 {
            return Err(parse_error(
                file,
                t.line,
                t.col,
                &format!("unbalanced bracket: `{}` closes nothing", text(src, t)),
            ));
        }
        // A statement never runs into the next routine: that is a missing `;`.
        if k > from && depth == 0 && is_block_keyword(src, t) && !stop(t) {
            let first = tokens.get(from).unwrap_or(t);
            return Err(parse_error(
                file,
                first.line,
                first.col,
                &format!(
                    "statement is not closed by `;` before `{}` on line {}",
                    text(src, t),
                    t.line
                ),
            ));
        }
    }
    let t = tokens.get(from).or(tokens.last());
    let (line, col) = t.map(|t| (t.line, t.col)).unwrap_or((1, 1));
    if depth > 0 {
        return Err(parse_error(
            file,
            line,
            col,
            "unbalanced bracket: the file ends inside brackets",
        ));
    }
    Err(parse_error(
        file,
        line,
        col,
        "statement is not closed by `;` before the end of the file",
    ))
}

fn is_block_keyword(src: &[u8], t: &Token) -> bool {
    const WORDS: [&str; 8] = [
        "ENDPROC",
        "ENDMODULE",
        "ENDFUNC",
        "ENDTRAP",
        "PROC",
        "MODULE",
        "FUNC",
        "TRAP",
    ];
    t.kind == TokKind::Ident && WORDS.iter().any(|w| ident_is(src, t, w))
}

/// Every `[`/`(`/`{` in a statement is closed by its partner in the same statement.
fn check_brackets(src: &[u8], tokens: &[Token], file: &str) -> Result<()> {
    let mut stack: Vec<&Token> = Vec::new();
    for t in tokens {
        match t.kind {
            TokKind::Punct(b'[' | b'(' | b'{') => stack.push(t),
            TokKind::Punct(close @ (b']' | b')' | b'}')) => {
                let want = match close {
                    b']' => b'[',
                    b')' => b'(',
                    _ => b'{',
                };
                match stack.pop() {
                    Some(open) if open.is_punct(want) => {}
                    Some(open) => {
                        return Err(parse_error(
                            file,
                            t.line,
                            t.col,
                            &format!(
                                "unbalanced bracket: `{}` closes `{}` opened at line {}, column {}",
                                close as char,
                                text(src, open),
                                open.line,
                                open.col
                            ),
                        ));
                    }
                    None => {
                        return Err(parse_error(
                            file,
                            t.line,
                            t.col,
                            &format!("unbalanced bracket: `{}` closes nothing", close as char),
                        ));
                    }
                }
            }
            _ => {}
        }
    }
    if let Some(open) = stack.last() {
        return Err(parse_error(
            file,
            open.line,
            open.col,
            &format!("unbalanced bracket: `{}` is never closed", text(src, open)),
        ));
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Aggregates: `[[x,y,z],[q1,q2,q3,q4],...]`
// ---------------------------------------------------------------------------

/// A number literal read from the file, sign included in its byte range.
#[derive(Debug, Clone, Copy)]
struct NumLit {
    value: f64,
    start: usize,
    end: usize,
    line: usize,
    col: usize,
}

/// Deepest nesting of `[` an aggregate may have (a robtarget has 3 levels).
pub const MAX_NESTING: usize = 32;

/// A parsed aggregate value.
#[derive(Debug, Clone)]
enum Node {
    List {
        items: Vec<Node>,
        open: Token,
    },
    Num(NumLit),
    /// Anything else (a name, a string, `TRUE`, an expression): tokens `[from, to)`.
    Other {
        from: usize,
        to: usize,
    },
}

/// Parses one value starting at token `*pos` (not beyond `end`).
fn parse_node(
    src: &[u8],
    tokens: &[Token],
    pos: &mut usize,
    end: usize,
    file: &str,
    depth: usize,
) -> Result<Node> {
    let Some(t) = tokens.get(*pos).filter(|_| *pos < end).copied() else {
        let last = tokens[end.saturating_sub(1).min(tokens.len() - 1)];
        return Err(parse_error(file, last.line, last.col, "value expected"));
    };
    if t.is_punct(b'[') {
        if depth >= MAX_NESTING {
            return Err(parse_error(
                file,
                t.line,
                t.col,
                &format!("aggregate nested deeper than {MAX_NESTING} levels"),
            ));
        }
        *pos += 1;
        let mut items = Vec::new();
        if tokens.get(*pos).is_some_and(|t| t.is_punct(b']')) {
            *pos += 1;
            return Ok(Node::List { items, open: t });
        }
        loop {
            items.push(parse_node(src, tokens, pos, end, file, depth + 1)?);
            match tokens.get(*pos).filter(|_| *pos < end) {
                Some(c) if c.is_punct(b',') => *pos += 1,
                Some(c) if c.is_punct(b']') => {
                    *pos += 1;
                    return Ok(Node::List { items, open: t });
                }
                Some(c) => {
                    return Err(parse_error(
                        file,
                        c.line,
                        c.col,
                        &format!("`,` or `]` expected, found `{}`", text(src, c)),
                    ));
                }
                None => {
                    return Err(parse_error(
                        file,
                        t.line,
                        t.col,
                        "unbalanced bracket: `[` is never closed",
                    ));
                }
            }
        }
    }
    // A signed or unsigned number followed by `,` or `]` is a literal; anything else is an
    // expression kept as opaque tokens.
    let (num_tok, sign_tok) = if (t.is_punct(b'-') || t.is_punct(b'+'))
        && tokens
            .get(*pos + 1)
            .is_some_and(|n| n.kind == TokKind::Number)
    {
        (tokens[*pos + 1], Some(t))
    } else {
        (t, None)
    };
    let after = *pos + if sign_tok.is_some() { 2 } else { 1 };
    let is_literal = num_tok.kind == TokKind::Number
        && tokens
            .get(after)
            .is_none_or(|n| n.is_punct(b',') || n.is_punct(b']') || n.is_punct(b';'));
    if is_literal {
        let start = sign_tok.map_or(num_tok.start, |s| s.start);
        // Spaces between a sign and its digits would be lost in a rewrite; keep them inside
        // the span (the rewrite prints the new number in place of the whole span).
        let literal = std::str::from_utf8(&src[num_tok.start..num_tok.end]).unwrap_or("");
        let mut value: f64 = literal.parse().map_err(|_| {
            parse_error(
                file,
                num_tok.line,
                num_tok.col,
                &format!("malformed number `{literal}`"),
            )
        })?;
        if !value.is_finite() {
            return Err(parse_error(
                file,
                num_tok.line,
                num_tok.col,
                &format!("number `{literal}` is out of range"),
            ));
        }
        if sign_tok.is_some_and(|s| s.is_punct(b'-')) {
            value = -value;
        }
        *pos = after;
        let first = sign_tok.unwrap_or(num_tok);
        return Ok(Node::Num(NumLit {
            value,
            start,
            end: num_tok.end,
            line: first.line,
            col: first.col,
        }));
    }
    let from = *pos;
    let mut depth = 0i64;
    while *pos < end {
        let c = tokens[*pos];
        if depth == 0 && (c.is_punct(b',') || c.is_punct(b']')) {
            break;
        }
        match c.kind {
            TokKind::Punct(b'[' | b'(' | b'{') => depth += 1,
            TokKind::Punct(b']' | b')' | b'}') => depth -= 1,
            _ => {}
        }
        *pos += 1;
    }
    Ok(Node::Other { from, to: *pos })
}

/// A syntax error at `file:line:col`.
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

/// Digits after the decimal point of a printed number, less its exponent (`9E+09` has 0,
/// `1.5e-3` has 4), at most 12.
pub(crate) fn printed_decimals(text: &[u8]) -> u16 {
    let (mantissa, exp) = match text.iter().position(|c| *c == b'e' || *c == b'E') {
        Some(p) => (
            &text[..p],
            std::str::from_utf8(&text[p + 1..])
                .ok()
                .and_then(|s| s.parse::<i32>().ok())
                .unwrap_or(0),
        ),
        None => (text, 0),
    };
    let decimals = mantissa
        .iter()
        .position(|c| *c == b'.')
        .map_or(0, |p| mantissa.len() - p - 1) as i32;
    (decimals - exp).clamp(0, 12) as u16
}

// ---------------------------------------------------------------------------
// Data declarations
// ---------------------------------------------------------------------------

/// The RAPID data types this dialect reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum DataType {
    RobTarget,
    JointTarget,
    ToolData,
    WobjData,
    SpeedData,
}

impl DataType {
    fn from_name(name: &str) -> Option<DataType> {
        match name.to_ascii_lowercase().as_str() {
            "robtarget" => Some(DataType::RobTarget),
            "jointtarget" => Some(DataType::JointTarget),
            "tooldata" => Some(DataType::ToolData),
            "wobjdata" => Some(DataType::WobjData),
            "speeddata" => Some(DataType::SpeedData),
            _ => None,
        }
    }

    fn name(self) -> &'static str {
        match self {
            DataType::RobTarget => "robtarget",
            DataType::JointTarget => "jointtarget",
            DataType::ToolData => "tooldata",
            DataType::WobjData => "wobjdata",
            DataType::SpeedData => "speeddata",
        }
    }
}

/// What a declared name holds.
#[derive(Debug, Clone)]
enum Data {
    Rob(Box<CartesianTarget>),
    Joint(JointTarget),
    /// A tool: the index of its declaration in `tools`, or `None` when its value is not
    /// usable as a robot-held tool frame.
    Tool(Option<usize>),
    /// A work object: the index of its declaration in `frames`, or `None`.
    Wobj(Option<usize>),
    /// TCP speed, m/s.
    Speed(f64),
    /// Declared with a value that is not a literal (or no value, or an array).
    Opaque(DataType),
}

impl Data {
    fn type_name(&self) -> &'static str {
        match self {
            Data::Rob(_) => "robtarget",
            Data::Joint(_) => "jointtarget",
            Data::Tool(_) => "tooldata",
            Data::Wobj(_) => "wobjdata",
            Data::Speed(_) => "speeddata",
            Data::Opaque(t) => t.name(),
        }
    }
}

/// One file being read: its bytes, tokens and the index in the program.
struct Ctx<'a> {
    file: &'a SourceFile,
    index: usize,
    tokens: &'a [Token],
}

impl Ctx<'_> {
    fn src(&self) -> &[u8] {
        &self.file.bytes
    }

    fn tok_text(&self, t: &Token) -> &str {
        text(self.src(), t)
    }

    fn range_text(&self, from: usize, to: usize) -> String {
        if from >= to {
            return String::new();
        }
        let a = self.tokens[from].start;
        let b = self.tokens[to - 1].end;
        String::from_utf8_lossy(&self.src()[a..b]).into_owned()
    }

    fn field(&self, n: &NumLit) -> NumberField {
        NumberField {
            span: self.file.span(self.index, n.start, n.end),
            value: n.value,
            decimals: printed_decimals(&self.src()[n.start..n.end]),
        }
    }

    fn error_at(&self, t: &Token, reason: &str) -> ProgramError {
        parse_error(&self.file.name, t.line, t.col, reason)
    }

    fn not_understood(&self, line: usize) -> NotUnderstood {
        NotUnderstood {
            file: self.index,
            line,
            text: String::from_utf8_lossy(self.file.line_bytes(line))
                .trim()
                .to_string(),
        }
    }
}

/// The numbers of a list node of `n` numbers; `Ok(None)` when one of them is an expression.
fn numbers<'n>(ctx: &Ctx, node: &'n Node, n: usize, what: &str) -> Result<Option<Vec<&'n NumLit>>> {
    let Node::List { items, open } = node else {
        return Ok(None);
    };
    if items.len() != n {
        return Err(ctx.error_at(
            open,
            &format!("{what} has {} values, {n} expected", items.len()),
        ));
    }
    let mut out = Vec::with_capacity(n);
    for item in items {
        match item {
            Node::Num(v) => out.push(v),
            Node::Other { .. } => return Ok(None),
            Node::List { open, .. } => {
                return Err(ctx.error_at(open, &format!("{what} holds numbers, not a list")));
            }
        }
    }
    Ok(Some(out))
}

/// The items of a list node that must have `n` of them.
fn parts<'n>(ctx: &Ctx, node: &'n Node, n: usize, what: &str) -> Result<Option<&'n [Node]>> {
    match node {
        Node::List { items, open } => {
            if items.len() != n {
                Err(ctx.error_at(
                    open,
                    &format!("{what} has {} parts, {n} expected", items.len()),
                ))
            } else {
                Ok(Some(items))
            }
        }
        _ => Ok(None),
    }
}

/// A `pose` `[[x,y,z],[q1,q2,q3,q4]]` node: the pose (metres) and its seven fields.
fn pose_node(
    ctx: &Ctx,
    trans: &Node,
    rot: &Node,
    what: &str,
) -> Result<Option<(Isometry3<f64>, Vec<NumberField>)>> {
    let Some(p) = numbers(ctx, trans, 3, &format!("the position of {what}"))? else {
        return Ok(None);
    };
    let Some(q) = numbers(ctx, rot, 4, &format!("the quaternion of {what}"))? else {
        return Ok(None);
    };
    let quat = Quaternion::new(q[0].value, q[1].value, q[2].value, q[3].value);
    if quat.norm().is_nan() || quat.norm() <= 1e-9 {
        let first = q[0];
        return Err(parse_error(
            &ctx.file.name,
            first.line,
            first.col,
            &format!("the quaternion of {what} is zero"),
        ));
    }
    let pose = Isometry3::from_parts(
        Translation3::from(Vector3::new(p[0].value, p[1].value, p[2].value) * 1e-3),
        UnitQuaternion::from_quaternion(quat),
    );
    let fields = p.iter().chain(q.iter()).map(|n| ctx.field(n)).collect();
    Ok(Some((pose, fields)))
}

/// A `robtarget` value.
fn robtarget(
    ctx: &Ctx,
    node: &Node,
    name: Option<&str>,
    line: usize,
) -> Result<Option<CartesianTarget>> {
    let what = match name {
        Some(n) => format!("robtarget {n}"),
        None => "the robtarget".to_string(),
    };
    let Some(items) = parts(
        ctx,
        node,
        4,
        &format!("{what} [[x,y,z],[q1,q2,q3,q4],[cf1,cf4,cf6,cfx],[eax_a,..]]"),
    )?
    else {
        return Ok(None);
    };
    let Some((pose, fields)) = pose_node(ctx, &items[0], &items[1], &what)? else {
        return Ok(None);
    };
    let Some(cf) = numbers(ctx, &items[2], 4, &format!("the confdata of {what}"))? else {
        return Ok(None);
    };
    let mut values = [0i32; 4];
    let mut spans = [Span {
        file: 0,
        line: 0,
        col_start: 0,
        col_end: 0,
        byte_start: 0,
        byte_end: 0,
    }; 4];
    for (k, c) in cf.iter().enumerate() {
        if c.value.fract() != 0.0 || c.value.abs() > 1e6 {
            return Err(parse_error(
                &ctx.file.name,
                c.line,
                c.col,
                &format!(
                    "confdata of {what}: cf values are whole quarter turns, not {}",
                    c.value
                ),
            ));
        }
        values[k] = c.value as i32;
        spans[k] = ctx.file.span(ctx.index, c.start, c.end);
    }
    Ok(Some(CartesianTarget {
        pose,
        config: Configuration::Abb { cf: values, spans },
        encoding: RAPID_ENCODING,
        fields,
        name: name.map(str::to_string),
        decl_line: line,
        decl_file: ctx.index,
    }))
}

/// A `jointtarget` value: the robot axes up to the first unused (`9E9`) one, degrees.
fn jointtarget(
    ctx: &Ctx,
    node: &Node,
    name: Option<&str>,
    line: usize,
) -> Result<Option<JointTarget>> {
    let what = match name {
        Some(n) => format!("jointtarget {n}"),
        None => "the jointtarget".to_string(),
    };
    let Some(items) = parts(
        ctx,
        node,
        2,
        &format!("{what} [[rax_1,..,rax_6],[eax_a,..,eax_f]]"),
    )?
    else {
        return Ok(None);
    };
    let Some(axes) = numbers(ctx, &items[0], 6, &format!("the robot axes of {what}"))? else {
        return Ok(None);
    };
    let used: Vec<&NumLit> = axes
        .into_iter()
        .take_while(|a| a.value.abs() < 8.9e9)
        .collect();
    Ok(Some(JointTarget {
        joints: used.iter().map(|a| a.value.to_radians()).collect(),
        unit: AngleUnit::Deg,
        fields: used.iter().map(|a| ctx.field(a)).collect(),
        name: name.map(str::to_string),
        decl_line: line,
        decl_file: ctx.index,
    }))
}

/// Whether a pose node reads as the identity `[[0,0,0],[1,0,0,0]]`.
fn is_identity(pose: &Isometry3<f64>) -> bool {
    pose.translation.vector.norm() < 1e-12 && pose.rotation.angle() < 1e-12
}

/// `TRUE`/`FALSE` of an `Other` node.
fn bool_node(ctx: &Ctx, node: &Node) -> Option<bool> {
    let Node::Other { from, to } = node else {
        return None;
    };
    if to - from != 1 {
        return None;
    }
    let t = ctx.tok_text(&ctx.tokens[*from]).to_ascii_uppercase();
    match t.as_str() {
        "TRUE" => Some(true),
        "FALSE" => Some(false),
        _ => None,
    }
}

/// The string of an `Other` node that is one string literal (quotes removed).
fn string_node(ctx: &Ctx, node: &Node) -> Option<String> {
    let Node::Other { from, to } = node else {
        return None;
    };
    let t = &ctx.tokens[*from];
    (to - from == 1 && t.kind == TokKind::Str).then(|| {
        let s = ctx.tok_text(t);
        s.get(1..s.len().saturating_sub(1))
            .unwrap_or("")
            .to_string()
    })
}

/// Everything read from the files, before it becomes a [`Program`].
#[derive(Default)]
struct Collected {
    data: HashMap<String, Data>,
    motions: Vec<Motion>,
    frames: Vec<PoseDecl>,
    tools: Vec<PoseDecl>,
    not_understood: Vec<NotUnderstood>,
    /// The parameters of the routine being read (lower case name -> type name).
    params: HashMap<String, String>,
    /// Why the motions read now are displaced at run time (`PDispOn` at line n), if they are.
    displaced: Option<String>,
    /// The condition under which the motions read now run (see [`Motion::condition`]).
    condition: Option<String>,
    /// Motion targets to fill from declarations once every motion is read.
    pending: Vec<PendingTarget>,
}

/// Reads a declaration statement `[LOCAL|TASK] CONST|PERS|VAR type name [{..}] [:= value];`.
/// Returns `false` when the statement is not a declaration.
fn declaration(ctx: &Ctx, s: usize, e: usize, out: &mut Collected) -> Result<bool> {
    let src = ctx.src();
    let toks = ctx.tokens;
    let mut i = s;
    while i < e && (ident_is(src, &toks[i], "LOCAL") || ident_is(src, &toks[i], "TASK")) {
        i += 1;
    }
    if i >= e
        || !["CONST", "PERS", "VAR"]
            .iter()
            .any(|w| ident_is(src, &toks[i], w))
    {
        return Ok(false);
    }
    let line = toks[s].line;
    let (Some(ty_tok), Some(name_tok)) = (
        toks.get(i + 1).filter(|_| i + 1 < e),
        toks.get(i + 2).filter(|_| i + 2 < e),
    ) else {
        return Ok(true);
    };
    if ty_tok.kind != TokKind::Ident || name_tok.kind != TokKind::Ident {
        return Ok(true);
    }
    let Some(ty) = DataType::from_name(ctx.tok_text(ty_tok)) else {
        return Ok(true);
    };
    let name = ctx.tok_text(name_tok).to_string();
    let key = name.to_ascii_lowercase();
    let mut j = i + 3;
    let is_array = toks.get(j).is_some_and(|t| t.is_punct(b'{'));
    let value = if !is_array && toks.get(j).is_some_and(|t| t.kind == TokKind::Assign) {
        j += 1;
        let end = e - 1; // the `;`
        let mut pos = j;
        let node = parse_node(src, toks, &mut pos, end, &ctx.file.name, 0)?;
        if pos == end { Some(node) } else { None }
    } else {
        None
    };
    let opaque = |out: &mut Collected, why: bool| {
        if why && ty != DataType::SpeedData {
            out.not_understood.push(ctx.not_understood(line));
        }
        out.data.insert(key.clone(), Data::Opaque(ty));
    };
    let Some(node) = value else {
        // `VAR robtarget p;` (set at run time) or an array: nothing to read. An array is
        // listed; a plain runtime variable is listed only when a motion uses it.
        opaque(out, is_array);
        return Ok(true);
    };
    match ty {
        DataType::RobTarget => match robtarget(ctx, &node, Some(&name), line)? {
            Some(t) => {
                out.data.insert(key, Data::Rob(Box::new(t)));
            }
            None => opaque(out, true),
        },
        DataType::JointTarget => match jointtarget(ctx, &node, Some(&name), line)? {
            Some(t) => {
                out.data.insert(key, Data::Joint(t));
            }
            None => opaque(out, true),
        },
        DataType::ToolData => {
            let what = format!("tooldata {name} [robhold,[[x,y,z],[q1,q2,q3,q4]],[mass,..]]");
            let Some(items) = parts(ctx, &node, 3, &what)? else {
                opaque(out, true);
                return Ok(true);
            };
            let Some(tframe) = parts(ctx, &items[1], 2, &format!("the tframe of tooldata {name}"))?
            else {
                opaque(out, true);
                return Ok(true);
            };
            let robhold = bool_node(ctx, &items[0]);
            match (
                robhold,
                pose_node(ctx, &tframe[0], &tframe[1], &format!("tooldata {name}"))?,
            ) {
                (Some(true), Some((pose, fields))) => {
                    out.tools.push(PoseDecl {
                        name: name.clone(),
                        pose,
                        encoding: RAPID_ENCODING,
                        fields,
                        file: ctx.index,
                        line,
                    });
                    out.data.insert(key, Data::Tool(Some(out.tools.len() - 1)));
                }
                _ => {
                    // A stationary tool (robhold FALSE) is a frame in the room, not on the
                    // flange: not modelled.
                    out.not_understood.push(ctx.not_understood(line));
                    out.data.insert(key, Data::Tool(None));
                }
            }
        }
        DataType::WobjData => {
            let what = format!("wobjdata {name} [robhold,ufprog,ufmec,uframe,oframe]");
            let Some(items) = parts(ctx, &node, 5, &what)? else {
                opaque(out, true);
                return Ok(true);
            };
            let uframe = parts(ctx, &items[3], 2, &format!("the uframe of wobjdata {name}"))?;
            let oframe = parts(ctx, &items[4], 2, &format!("the oframe of wobjdata {name}"))?;
            let (Some(uframe), Some(oframe)) = (uframe, oframe) else {
                opaque(out, true);
                return Ok(true);
            };
            let u = pose_node(
                ctx,
                &uframe[0],
                &uframe[1],
                &format!("the uframe of wobjdata {name}"),
            )?;
            let o = pose_node(
                ctx,
                &oframe[0],
                &oframe[1],
                &format!("the oframe of wobjdata {name}"),
            )?;
            let fixed = bool_node(ctx, &items[0]) == Some(false)
                && bool_node(ctx, &items[1]) == Some(true)
                && string_node(ctx, &items[2]).is_some_and(|s| s.is_empty());
            match (fixed, u, o) {
                (true, Some((upose, ufields)), Some((opose, _))) if is_identity(&opose) => {
                    out.frames.push(PoseDecl {
                        name: name.clone(),
                        pose: upose,
                        encoding: RAPID_ENCODING,
                        fields: ufields,
                        file: ctx.index,
                        line,
                    });
                    out.data.insert(key, Data::Wobj(Some(out.frames.len() - 1)));
                }
                _ => {
                    // A work object held by the robot, moved by a mechanical unit, or with
                    // an object frame on top of its user frame is not modelled as one frame:
                    // its motions use it by name, without a value.
                    out.not_understood.push(ctx.not_understood(line));
                    out.data.insert(key, Data::Wobj(None));
                }
            }
        }
        DataType::SpeedData => {
            let speed = match &node {
                Node::List { items, .. } => match items.first() {
                    Some(Node::Num(v)) => Some(v.value * 1e-3),
                    _ => None,
                },
                _ => None,
            };
            match speed {
                Some(v) => {
                    out.data.insert(key, Data::Speed(v));
                }
                None => opaque(out, false),
            }
        }
    }
    Ok(true)
}

// ---------------------------------------------------------------------------
// Motions
// ---------------------------------------------------------------------------

/// An argument of an instruction: the main value's tokens and its `\Name[:=value]` options.
struct Arg {
    from: usize,
    to: usize,
    options: Vec<(String, usize, usize)>,
}

/// Splits `tokens[from..to]` into arguments at top-level commas; a group that starts with
/// `\` (`\Conc`, RoboDK's `,\WObj:=wobj`) adds options to the argument before it.
fn split_args(ctx: &Ctx, from: usize, to: usize) -> (Vec<Arg>, Vec<(String, usize, usize)>) {
    let toks = ctx.tokens;
    let mut groups = Vec::new();
    let mut depth = 0i64;
    let mut start = from;
    for (k, t) in toks.iter().enumerate().take(to).skip(from) {
        match t.kind {
            TokKind::Punct(b'[' | b'(' | b'{') => depth += 1,
            TokKind::Punct(b']' | b')' | b'}') => depth -= 1,
            TokKind::Punct(b',') if depth == 0 => {
                groups.push((start, k));
                start = k + 1;
            }
            _ => {}
        }
    }
    if start < to {
        groups.push((start, to));
    }
    let mut args: Vec<Arg> = Vec::new();
    let mut leading = Vec::new();
    for (a, b) in groups {
        // Cut the group at top-level backslashes: main part, then options.
        let mut cuts = vec![a];
        let mut depth = 0i64;
        for (k, t) in toks.iter().enumerate().take(b).skip(a) {
            match t.kind {
                TokKind::Punct(b'[' | b'(' | b'{') => depth += 1,
                TokKind::Punct(b']' | b')' | b'}') => depth -= 1,
                TokKind::Punct(b'\\') if depth == 0 => cuts.push(k),
                _ => {}
            }
        }
        cuts.push(b);
        let main_end = cuts[1];
        let mut options = Vec::new();
        for w in cuts[1..].windows(2) {
            let (o, oe) = (w[0] + 1, w[1]);
            if o >= oe {
                continue;
            }
            let name = ctx.tok_text(&toks[o]).to_ascii_lowercase();
            let value_from = if toks.get(o + 1).is_some_and(|t| t.kind == TokKind::Assign) {
                o + 2
            } else {
                oe
            };
            options.push((name, value_from, oe));
        }
        if main_end == a {
            match args.last_mut() {
                Some(prev) => prev.options.extend(options),
                None => leading.extend(options),
            }
        } else {
            args.push(Arg {
                from: a,
                to: main_end,
                options,
            });
        }
    }
    (args, leading)
}

/// What a motion instruction looks like.
#[derive(Debug, Clone, Copy)]
struct MoveShape {
    kind: MoveKind,
    /// `MoveAbsJ`: the target is a jointtarget.
    absolute: bool,
    /// Absolute, triggered, search or process.
    form: MotionForm,
    /// Index of the end point among the arguments (the via point is the one before).
    to_at: usize,
    /// The tool is the last argument (instructions other than `Move*`).
    tool_last: bool,
}

fn move_shape(name: &str) -> Option<MoveShape> {
    let n = name.to_ascii_lowercase();
    let kind = match n.as_str() {
        "movej" | "movejdo" | "movejsync" => MoveKind::Joint,
        "movel" | "moveldo" | "movelsync" => MoveKind::Linear,
        "movec" | "movecdo" | "movecsync" => MoveKind::Circular,
        "moveabsj" => {
            return Some(MoveShape {
                kind: MoveKind::Joint,
                absolute: true,
                form: MotionForm::Absolute,
                to_at: 0,
                tool_last: false,
            });
        }
        _ => {
            // Motions with triggers, searches and process motions: `TriggL ToPoint, Speed,
            // Trigg, Zone, Tool`, `SearchL Signal, SearchPoint, ToPoint, Speed, Tool`,
            // `ArcL ToPoint, Speed, Seam, Weld, Weave, Zone, Tool`, ...
            let (kind, form, first) = match n.as_str() {
                "triggl" | "triggldo" => (MoveKind::Linear, MotionForm::Triggered, 0),
                "triggj" => (MoveKind::Joint, MotionForm::Triggered, 0),
                "triggc" => (MoveKind::Circular, MotionForm::Triggered, 0),
                "searchl" => (MoveKind::Linear, MotionForm::Search, 2),
                "searchc" => (MoveKind::Circular, MotionForm::Search, 2),
                "arcl" | "arclstart" | "arclend" | "arcl1" | "arcl2" | "arcl1start"
                | "arcl2start" | "arcl1end" | "arcl2end" | "capl" | "spotl" | "paintl" => {
                    (MoveKind::Linear, MotionForm::Process, 0)
                }
                "spotj" => (MoveKind::Joint, MotionForm::Process, 0),
                "arcc" | "arccstart" | "arccend" | "arcc1" | "arcc2" | "capc" | "paintc" => {
                    (MoveKind::Circular, MotionForm::Process, 0)
                }
                _ => return None,
            };
            let to_at = if kind == MoveKind::Circular {
                first + 1
            } else {
                first
            };
            return Some(MoveShape {
                kind,
                absolute: false,
                form,
                to_at,
                tool_last: true,
            });
        }
    };
    let to_at = usize::from(kind == MoveKind::Circular);
    Some(MoveShape {
        kind,
        absolute: false,
        form: MotionForm::Absolute,
        to_at,
        tool_last: false,
    })
}

/// Whether an instruction moves the robot or shifts targets in a way this dialect does not
/// model (it is then listed, never rewritten).
fn is_unmodelled_motion(name: &str) -> bool {
    const PREFIXES: [&str; 15] = [
        "move", "trigg", "search", "arcl", "arcc", "capl", "capc", "pdisp", "eoffs", "spotl",
        "spotj", "paintl", "paintc", "displ", "dispc",
    ];
    let n = name.to_ascii_lowercase();
    PREFIXES.iter().any(|p| n.starts_with(p))
}

/// The outcome of reading a motion's target argument.
enum Resolved {
    Target(Target),
    /// A declared target, by its lower-case name: its value is put into the motion when every
    /// motion is read ([`fill_declared_targets`]).
    Declared(String),
    /// A declared target (lower-case name) shifted by a constant offset (`Offs`, `RelTool`).
    Shifted(String, TargetOffset),
    /// Not a literal or a declared name: kept as text, listed.
    Unknown(String),
}

fn resolve_target(
    ctx: &Ctx,
    arg: &Arg,
    absolute: bool,
    data: &HashMap<String, Data>,
    params: &HashMap<String, String>,
    line: usize,
) -> Result<Resolved> {
    let toks = ctx.tokens;
    let first = toks[arg.from];
    let want = if absolute { "jointtarget" } else { "robtarget" };
    if arg.to - arg.from == 1 && first.kind == TokKind::Ident {
        let name = ctx.tok_text(&first);
        if params.contains_key(&name.to_ascii_lowercase()) {
            // A routine parameter: whatever each call passes.
            return Ok(Resolved::Unknown(name.to_string()));
        }
        return match data.get(&name.to_ascii_lowercase()) {
            Some(Data::Rob(_)) if !absolute => Ok(Resolved::Declared(name.to_ascii_lowercase())),
            Some(Data::Joint(_)) if absolute => Ok(Resolved::Declared(name.to_ascii_lowercase())),
            Some(Data::Opaque(DataType::RobTarget)) if !absolute => {
                Ok(Resolved::Unknown(name.to_string()))
            }
            Some(Data::Opaque(DataType::JointTarget)) if absolute => {
                Ok(Resolved::Unknown(name.to_string()))
            }
            Some(other) => Err(ctx.error_at(
                &first,
                &format!(
                    "{name} is a {}, this instruction needs a {want}",
                    other.type_name()
                ),
            )),
            None => Err(ProgramError::Undeclared {
                at: Location {
                    file: ctx.file.name.clone(),
                    line: first.line,
                    column: first.col,
                },
                kind: "target",
                name: name.to_string(),
                hint: format!("; declare it as a {want} in this module"),
            }),
        };
    }
    if first.is_punct(b'[') {
        let mut pos = arg.from;
        let node = parse_node(ctx.src(), toks, &mut pos, arg.to, &ctx.file.name, 0)?;
        if pos == arg.to {
            let target = if absolute {
                jointtarget(ctx, &node, None, line)?.map(Target::Joints)
            } else {
                robtarget(ctx, &node, None, line)?.map(|t| Target::Cartesian(Box::new(t)))
            };
            if let Some(t) = target {
                return Ok(Resolved::Target(t));
            }
        }
    }
    // `Offs(p, dx, dy, dz)` and `RelTool(p, dx, dy, dz [\Rx:=..] ..)` of a declared
    // robtarget with constant shifts.
    if !absolute
        && first.kind == TokKind::Ident
        && arg.to - arg.from >= 10
        && toks[arg.from + 1].is_punct(b'(')
        && toks[arg.to - 1].is_punct(b')')
        && toks[arg.from + 2].kind == TokKind::Ident
        && toks[arg.from + 3].is_punct(b',')
    {
        let func = ctx.tok_text(&first).to_ascii_lowercase();
        let base = ctx.tok_text(&toks[arg.from + 2]).to_ascii_lowercase();
        if (func == "offs" || func == "reltool")
            && let Some(Data::Rob(_)) = data.get(&base)
            && let Some(d) = shift_numbers(ctx, arg.from + 4, arg.to - 1)
        {
            let offset = if func == "offs" {
                TargetOffset::InFrame(Vector3::new(d[0], d[1], d[2]) * 1e-3)
            } else {
                TargetOffset::InTool
            };
            return Ok(Resolved::Shifted(base, offset));
        }
    }
    Ok(Resolved::Unknown(ctx.range_text(arg.from, arg.to)))
}

/// Three constant numbers `dx, dy, dz` (mm) in `tokens[from..to]`, then only `\Rx:=n`-style
/// options of constants (for `RelTool`).
fn shift_numbers(ctx: &Ctx, from: usize, to: usize) -> Option<[f64; 3]> {
    let toks = ctx.tokens;
    let mut out = [0.0; 3];
    let mut k = from;
    for (n, slot) in out.iter_mut().enumerate() {
        let neg = toks.get(k).is_some_and(|t| t.is_punct(b'-'));
        if neg || toks.get(k).is_some_and(|t| t.is_punct(b'+')) {
            k += 1;
        }
        let t = toks.get(k).filter(|_| k < to)?;
        if t.kind != TokKind::Number {
            return None;
        }
        let v: f64 = ctx
            .tok_text(t)
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())?;
        *slot = if neg { -v } else { v };
        k += 1;
        if n < 2 {
            if !toks.get(k).is_some_and(|t| t.is_punct(b',')) || k >= to {
                return None;
            }
            k += 1;
        }
    }
    // RelTool's rotations: `\Rx:=number` (any sign), nothing else.
    while k < to {
        if !toks[k].is_punct(b'\\') {
            return None;
        }
        let name = toks.get(k + 1)?;
        if name.kind != TokKind::Ident
            || !["rx", "ry", "rz"].contains(&ctx.tok_text(name).to_ascii_lowercase().as_str())
            || !toks.get(k + 2).is_some_and(|t| t.kind == TokKind::Assign)
        {
            return None;
        }
        k += 3;
        if toks
            .get(k)
            .is_some_and(|t| t.is_punct(b'-') || t.is_punct(b'+'))
        {
            k += 1;
        }
        if !toks.get(k).is_some_and(|t| t.kind == TokKind::Number) {
            return None;
        }
        k += 1;
    }
    Some(out)
}

/// A frame or tool argument: `None` for the built-in identity (`tool0`, `wobj0`).
fn frame_ref(
    ctx: &Ctx,
    from: usize,
    to: usize,
    builtin: &str,
    data: &HashMap<String, Data>,
) -> Option<FrameRef> {
    let name = ctx.range_text(from, to);
    if name.eq_ignore_ascii_case(builtin) {
        return None;
    }
    let decl = match data.get(&name.to_ascii_lowercase()) {
        Some(Data::Tool(d)) | Some(Data::Wobj(d)) => *d,
        _ => None,
    };
    Some(FrameRef { name, decl })
}

/// TCP speed of a `speeddata` argument (`v500`, `vSlow`, `[500,500,5000,1000]`), m/s.
fn speed_of(ctx: &Ctx, arg: &Arg, data: &HashMap<String, Data>) -> Option<f64> {
    let toks = ctx.tokens;
    for (name, a, b) in &arg.options {
        if name == "v" && b - a == 1 && toks[*a].kind == TokKind::Number {
            return ctx
                .tok_text(&toks[*a])
                .parse::<f64>()
                .ok()
                .map(|v| v * 1e-3);
        }
        if name == "t" {
            return None;
        }
    }
    let first = toks[arg.from];
    if arg.to - arg.from == 1 && first.kind == TokKind::Ident {
        let name = ctx.tok_text(&first);
        if let Some(Data::Speed(v)) = data.get(&name.to_ascii_lowercase()) {
            return Some(*v);
        }
        let lower = name.to_ascii_lowercase();
        return lower
            .strip_prefix('v')
            .and_then(|d| d.parse::<f64>().ok())
            .map(|v| v * 1e-3);
    }
    if first.is_punct(b'[') {
        let t = toks.get(arg.from + 1)?;
        if t.kind == TokKind::Number {
            return ctx.tok_text(t).parse::<f64>().ok().map(|v| v * 1e-3);
        }
    }
    None
}

/// Reads a motion statement; `Ok(false)` when its arguments do not have the expected shape.
fn motion(ctx: &Ctx, s: usize, e: usize, shape: MoveShape, out: &mut Collected) -> Result<bool> {
    let line = ctx.tokens[s].line;
    let (args, leading) = split_args(ctx, s + 1, e - 1);
    let circular = shape.kind == MoveKind::Circular;
    // The end point, the speed and the tool at least (zone too for `Move*`).
    let needed = if shape.tool_last {
        shape.to_at + 3
    } else {
        shape.to_at + 4
    };
    if args.len() < needed {
        return Ok(false);
    }
    let mut unknown = false;
    // A declared target is named here and put in later (see `fill_declared_targets`); the
    // motion holds an empty placeholder until then.
    let placeholder = || Target::Unknown(String::new());
    let mut resolve = |arg: &Arg, out: &Collected| -> Result<Resolving> {
        Ok(
            match resolve_target(ctx, arg, shape.absolute, &out.data, &out.params, line)? {
                Resolved::Target(t) => (t, None, None),
                Resolved::Declared(key) => (placeholder(), None, Some(key)),
                Resolved::Shifted(key, o) => (placeholder(), Some(o), Some(key)),
                Resolved::Unknown(text) => {
                    unknown = true;
                    (Target::Unknown(text), None, None)
                }
            },
        )
    };
    // An offset of the via point is not modelled: only the end point's is kept.
    let (via, via_shifted, via_key) = if circular {
        let (v, o, key) = resolve(&args[shape.to_at - 1], out)?;
        (Some(v), o.is_some(), key)
    } else {
        (None, false, None)
    };
    let (target, offset, target_key) = resolve(&args[shape.to_at], out)?;
    let tool_arg = if shape.tool_last {
        &args[args.len() - 1]
    } else {
        &args[shape.to_at + 3]
    };
    let tool = frame_ref(ctx, tool_arg.from, tool_arg.to, "tool0", &out.data);
    let wobj = args
        .iter()
        .flat_map(|a| a.options.iter())
        .chain(leading.iter())
        .find(|(n, _, _)| n == "wobj")
        .and_then(|(_, a, b)| frame_ref(ctx, *a, *b, "wobj0", &out.data));
    let speed_m_s = speed_of(ctx, &args[shape.to_at + 1], &out.data);
    let mut issues = Vec::new();
    let mut frame_source = FrameSource::of(&wobj);
    if let Some(w) = &wobj
        && let Some(ty) = out.params.get(&w.name.to_ascii_lowercase())
    {
        frame_source = FrameSource::Parameter;
        issues.push(format!(
            "the work object '{}' is a {ty} parameter of the routine: each call passes its own, \
             and the frame per call is not resolved",
            w.name
        ));
    }
    if let Some(why) = &out.displaced {
        issues.push(why.clone());
    }
    let to = &args[shape.to_at];
    if to.to - to.from == 1
        && let Some(ty) = out
            .params
            .get(&ctx.tok_text(&ctx.tokens[to.from]).to_ascii_lowercase())
    {
        issues.push(format!(
            "the target '{}' is a {ty} parameter of the routine: each call passes its own, and \
             the target per call is not resolved",
            ctx.tok_text(&ctx.tokens[to.from])
        ));
    }
    if via_shifted || (circular && matches!(offset, Some(TargetOffset::InFrame(_)))) {
        issues.push("an Offs/RelTool point of a circular motion is not modelled".into());
    }
    if unknown || offset.is_some() || !issues.is_empty() {
        out.not_understood.push(ctx.not_understood(line));
    }
    let form = if offset.is_some() && shape.form == MotionForm::Absolute {
        MotionForm::Offset
    } else {
        shape.form
    };
    let mut m = Motion::new(shape.kind, target, ctx.index, line);
    m.via = via;
    m.frame = wobj;
    m.tool = tool;
    m.speed_m_s = speed_m_s;
    m.form = form;
    m.frame_source = frame_source;
    m.offset = offset;
    m.issues = issues;
    m.condition = out.condition.clone();
    crate::limits::check_motion_count(out.motions.len(), ctx.file, line)?;
    let motion = out.motions.len();
    for (key, via) in [(target_key, false), (via_key, true)] {
        if let Some(key) = key {
            out.pending.push(PendingTarget { motion, via, key });
        }
    }
    out.motions.push(m);
    Ok(true)
}

/// A target, its offset and the declaration to fill it from, as a motion argument reads.
type Resolving = (Target, Option<TargetOffset>, Option<String>);

/// A motion's target (or via point) to be filled from a declaration.
struct PendingTarget {
    /// Index in [`Collected::motions`].
    motion: usize,
    /// The via point, not the end point.
    via: bool,
    /// Lower-case name of the `robtarget` or `jointtarget`.
    key: String,
}

/// Puts each declared target into the motions that name it, once every motion is read: a
/// copy for each use but the last, which takes the declaration itself. A program whose
/// targets are each used once then holds every target once, not twice.
fn fill_declared_targets(out: &mut Collected) {
    let pending = std::mem::take(&mut out.pending);
    let mut uses: HashMap<&str, usize> = HashMap::with_capacity(pending.len());
    for p in &pending {
        *uses.entry(p.key.as_str()).or_insert(0) += 1;
    }
    for p in &pending {
        let Some(left) = uses.get_mut(p.key.as_str()) else {
            continue;
        };
        *left -= 1;
        let data = if *left == 0 {
            out.data.remove(&p.key)
        } else {
            out.data.get(&p.key).cloned()
        };
        let target = match data {
            Some(Data::Rob(t)) => Target::Cartesian(t),
            Some(Data::Joint(t)) => Target::Joints(t),
            _ => continue,
        };
        let Some(m) = out.motions.get_mut(p.motion) else {
            continue;
        };
        if p.via {
            m.via = Some(target);
        } else {
            m.target = target;
        }
    }
}

/// The lower-case name of the routine the statement `ctx.tokens[..end]` opens (`[LOCAL]
/// PROC name`), if it opens one.
fn routine_name(ctx: &Ctx, end: usize) -> Option<String> {
    let (src, tokens) = (ctx.src(), ctx.tokens);
    let mut h = 0;
    while h < end && (ident_is(src, &tokens[h], "LOCAL") || ident_is(src, &tokens[h], "TASK")) {
        h += 1;
    }
    (h + 1 < end && ["PROC", "FUNC", "TRAP"].iter().any(|w| ident_is(src, &tokens[h], w)))
        .then(|| text(src, &tokens[h + 1]).to_ascii_lowercase())
}

/// Where the instruction of a compact `IF cond instruction;` starts, `tokens[from..to]` being
/// what follows `IF`: the first identifier at bracket depth 0 that follows a complete operand
/// (a name, a number, a string, a closing bracket) and is not an operator word (`AND`, `OR`,
/// `XOR`, `NOT`, `DIV`, `MOD`). `None` when there is no such instruction.
fn compact_if_body(ctx: &Ctx, from: usize, to: usize) -> Option<usize> {
    const OPERATORS: [&str; 6] = ["AND", "OR", "XOR", "NOT", "DIV", "MOD"];
    let toks = ctx.tokens;
    let mut depth = 0i64;
    let mut after_operand = false;
    for (k, t) in toks.iter().enumerate().take(to).skip(from) {
        match t.kind {
            TokKind::Punct(b'[' | b'(' | b'{') => {
                depth += 1;
                after_operand = false;
            }
            TokKind::Punct(b']' | b')' | b'}') => {
                depth -= 1;
                after_operand = depth == 0;
            }
            _ if depth != 0 => {}
            TokKind::Ident => {
                let word = ctx.tok_text(t);
                if OPERATORS.iter().any(|o| o.eq_ignore_ascii_case(word)) {
                    after_operand = false;
                } else if after_operand {
                    return Some(k);
                } else {
                    after_operand = true;
                }
            }
            TokKind::Number | TokKind::Str => after_operand = true,
            _ => after_operand = false,
        }
    }
    None
}

/// Words that open or close blocks (statements of their own, nothing to read).
fn is_structural(word: &str) -> bool {
    const WORDS: [&str; 22] = [
        "MODULE",
        "ENDMODULE",
        "PROC",
        "ENDPROC",
        "FUNC",
        "ENDFUNC",
        "TRAP",
        "ENDTRAP",
        "IF",
        "ELSEIF",
        "ELSE",
        "ENDIF",
        "WHILE",
        "ENDWHILE",
        "FOR",
        "ENDFOR",
        "TEST",
        "CASE",
        "DEFAULT",
        "ENDTEST",
        "RECORD",
        "ENDRECORD",
    ];
    WORDS.iter().any(|w| w.eq_ignore_ascii_case(word))
        || ["ERROR", "UNDO", "BACKWARD"]
            .iter()
            .any(|w| w.eq_ignore_ascii_case(word))
}

fn parse_rapid(files: Vec<SourceFile>) -> Result<Program> {
    let mut out = Collected::default();
    // Declarations first: RAPID data may be declared after the routines that use it. The
    // same reading cuts the files into statements and collects the routines the program
    // defines (a statement naming one is a call that may move). An error of a declaration
    // is reported only once every file is lexed and cut, as lexing errors come first.
    let mut statements: Vec<Vec<Stmt>> = Vec::with_capacity(files.len());
    let mut routines: Vec<String> = Vec::new();
    let mut decl_error: Option<ProgramError> = None;
    for (index, file) in files.iter().enumerate() {
        let mut stmts = Vec::new();
        for_each_statement(file, |tokens, end| {
            let ctx = Ctx {
                file,
                index,
                tokens,
            };
            let decl = decl_error.is_none()
                && declaration(&ctx, 0, end, &mut out).unwrap_or_else(|e| {
                    decl_error = Some(e);
                    false
                });
            if let Some(name) = routine_name(&ctx, end) {
                routines.push(name);
            }
            stmts.push(Stmt {
                start: tokens[0].start,
                end: tokens[end - 1].end,
                decl,
            });
        })?;
        stmts.shrink_to_fit();
        statements.push(stmts);
    }
    if let Some(e) = decl_error {
        return Err(e);
    }
    // Per-routine state: its name, its parameters, the nesting of IF/WHILE/FOR/TEST in it and
    // whether a motion or a call has run in it yet (for assignments of work objects).
    let mut routine = String::new();
    // The open blocks of the routine (IF/WHILE/FOR/TEST), each with the condition its body
    // runs under, and the error, undo or backward handler being read.
    let mut blocks: Vec<Option<String>> = Vec::new();
    let mut handler: Option<String> = None;
    let mut moved_in_routine = false;
    let mut wobj_assigned: HashMap<String, usize> = HashMap::new();
    let mut wobj_runtime: HashMap<String, (usize, usize)> = HashMap::new();
    // What each routine does, in its order: the motions it reads and the calls it makes.
    let mut calls = CallGraph::default();
    let mut target_runtime: HashMap<String, (usize, usize)> = HashMap::new();
    let mut tokens: Vec<Token> = Vec::new();
    for (index, (file, stmts)) in files.iter().zip(&statements).enumerate() {
        for stmt in stmts {
            calls.take_motions(&routine, out.motions.len());
            if stmt.decl {
                continue;
            }
            tokens.clear();
            let mut lexer = Lexer::statement(file, stmt);
            while let Some(t) = lexer.next_token()? {
                tokens.push(t);
            }
            let tokens = &tokens[..];
            let ctx = Ctx {
                file,
                index,
                tokens,
            };
            let (s, e) = (0usize, tokens.len());
            // A compact `IF cond instruction;`: the instruction is read as a statement of its
            // own that runs only if `cond` holds.
            let mut s = s;
            let mut compact = None;
            if ident_is(ctx.src(), &tokens[s], "IF")
                && !tokens[s..e].iter().any(|t| ident_is(ctx.src(), t, "THEN"))
            {
                match compact_if_body(&ctx, s + 1, e) {
                    Some(body) => {
                        compact = Some(format!(
                            "IF {} (line {})",
                            ctx.range_text(s + 1, body),
                            tokens[s].line
                        ));
                        s = body;
                    }
                    None => {
                        out.not_understood.push(ctx.not_understood(tokens[s].line));
                        continue;
                    }
                }
            }
            let head = &tokens[s];
            if head.kind != TokKind::Ident {
                out.not_understood.push(ctx.not_understood(head.line));
                continue;
            }
            // `[LOCAL] PROC name(params)`: a new routine.
            let mut h = s;
            while h < e
                && (ident_is(ctx.src(), &tokens[h], "LOCAL")
                    || ident_is(ctx.src(), &tokens[h], "TASK"))
            {
                h += 1;
            }
            let first = tokens
                .get(h)
                .filter(|_| h < e)
                .map_or("", |t| ctx.tok_text(t));
            if ["PROC", "FUNC", "TRAP"]
                .iter()
                .any(|w| w.eq_ignore_ascii_case(first))
            {
                routine = tokens
                    .get(h + 1)
                    .filter(|_| h + 1 < e)
                    .map_or(String::new(), |t| ctx.tok_text(t).to_ascii_lowercase());
                out.params = routine_params(&ctx, h + 2, e);
                calls
                    .params
                    .insert(routine.clone(), positional_params(&ctx, h + 2, e));
                out.displaced = None;
                blocks.clear();
                handler = None;
                moved_in_routine = false;
                continue;
            }
            let word = ctx.tok_text(head);
            let upper = word.to_ascii_uppercase();
            let line = head.line;
            // The text between the keyword and the statement's last token (`THEN`, `DO`, `:`).
            let between = || ctx.range_text(s + 1, e.saturating_sub(1));
            match upper.as_str() {
                "IF" => blocks.push(Some(format!("IF {} (line {line})", between()))),
                "ELSEIF" => {
                    if let Some(top) = blocks.last_mut() {
                        *top = Some(format!(
                            "ELSEIF {} (line {line}), the conditions before it false",
                            between()
                        ));
                    }
                }
                "ELSE" => {
                    if let Some(top) = blocks.last_mut() {
                        *top = Some(format!(
                            "ELSE (line {line}), the conditions of its IF false"
                        ));
                    }
                }
                "WHILE" => blocks.push(Some(format!("WHILE {} (line {line})", between()))),
                "FOR" => blocks.push(None),
                "TEST" => blocks.push(Some(format!(
                    "TEST {} (line {line})",
                    ctx.range_text(s + 1, e)
                ))),
                "CASE" | "DEFAULT" => {
                    if let Some(top) = blocks.last_mut() {
                        *top = Some(format!(
                            "{} of a TEST (line {line})",
                            ctx.range_text(s, e.saturating_sub(1))
                        ));
                    }
                }
                "ENDIF" | "ENDWHILE" | "ENDFOR" | "ENDTEST" => {
                    blocks.pop();
                }
                "ERROR" | "UNDO" | "BACKWARD" if blocks.is_empty() => {
                    handler = Some(format!(
                        "the {} handler of routine {routine} (line {line}), run only when it \
                         is entered",
                        upper
                    ));
                }
                "ENDPROC" | "ENDFUNC" | "ENDTRAP" => {
                    out.params.clear();
                    out.displaced = None;
                    blocks.clear();
                    handler = None;
                }
                _ => {}
            }
            let depth = blocks.len() + usize::from(handler.is_some() || compact.is_some());
            let conditions: Vec<String> = handler
                .iter()
                .chain(blocks.iter().flatten())
                .chain(compact.iter())
                .cloned()
                .collect();
            out.condition = (!conditions.is_empty())
                .then(|| format!("runs only under {}", conditions.join(", inside ")));
            if is_structural(word)
                || ident_is(ctx.src(), head, "LOCAL")
                || ident_is(ctx.src(), head, "TASK")
            {
                continue;
            }
            // A label `name:`.
            if e - s == 2 && tokens[s + 1].is_punct(b':') {
                continue;
            }
            if let Some(shape) = move_shape(word)
                && tokens[e - 1].is_punct(b';')
                && motion(&ctx, s, e, shape, &mut out)?
            {
                moved_in_routine = true;
                continue;
            }
            // Program displacement and external axis offsets shift every motion after them.
            let lower = word.to_ascii_lowercase();
            if matches!(
                lower.as_str(),
                "pdispon" | "pdispset" | "eoffson" | "eoffsset"
            ) {
                out.displaced = Some(format!(
                    "{word} at line {} displaces the motions after it at run time; the \
                     correction does not include the displacement",
                    head.line
                ));
                out.not_understood.push(ctx.not_understood(head.line));
                continue;
            }
            if matches!(lower.as_str(), "pdispoff" | "eoffsoff") {
                out.displaced = None;
                continue;
            }
            // An assignment `name[.component..] := value;`.
            if let Some(a) = tokens[s..e].iter().position(|t| t.kind == TokKind::Assign) {
                let root = lower.clone();
                let lvalue: Vec<String> = tokens[s..s + a]
                    .iter()
                    .map(|t| ctx.tok_text(t).to_ascii_lowercase())
                    .collect();
                if !out.params.contains_key(&root) {
                    match out.data.get(&root) {
                        Some(Data::Wobj(d)) => {
                            let whole_uframe = lvalue.len() == 3 && lvalue[2] == "uframe";
                            let mut read = false;
                            if whole_uframe
                                && d.is_some()
                                && depth == 0
                                && routine == "main"
                                && !moved_in_routine
                                && !wobj_assigned.contains_key(&root)
                                && !wobj_runtime.contains_key(&root)
                            {
                                let mut pos = s + a + 1;
                                let node =
                                    parse_node(ctx.src(), tokens, &mut pos, e - 1, &file.name, 0)?;
                                if pos == e - 1
                                    && let Some(items) = parts(&ctx, &node, 2, "the uframe")?
                                    && let Some((pose, fields)) = pose_node(
                                        &ctx,
                                        &items[0],
                                        &items[1],
                                        &format!("the uframe of {word}"),
                                    )?
                                {
                                    out.frames.push(PoseDecl {
                                        name: word.to_string(),
                                        pose,
                                        encoding: RAPID_ENCODING,
                                        fields,
                                        file: index,
                                        line: head.line,
                                    });
                                    wobj_assigned.insert(root.clone(), out.frames.len() - 1);
                                    read = true;
                                }
                            }
                            if !read {
                                wobj_assigned.remove(&root);
                                wobj_runtime
                                    .entry(root.clone())
                                    .or_insert((index, head.line));
                                out.not_understood.push(ctx.not_understood(head.line));
                            }
                            continue;
                        }
                        Some(Data::Opaque(DataType::WobjData)) => {
                            wobj_runtime
                                .entry(root.clone())
                                .or_insert((index, head.line));
                            out.not_understood.push(ctx.not_understood(head.line));
                            continue;
                        }
                        Some(Data::Rob(_) | Data::Joint(_)) => {
                            target_runtime
                                .entry(root.clone())
                                .or_insert((index, head.line));
                            out.not_understood.push(ctx.not_understood(head.line));
                            continue;
                        }
                        _ => {}
                    }
                }
            }
            let uses_geometry = tokens[s..e].iter().any(|t| {
                t.kind == TokKind::Ident
                    && matches!(
                        out.data.get(&ctx.tok_text(t).to_ascii_lowercase()),
                        Some(
                            Data::Rob(_)
                                | Data::Joint(_)
                                | Data::Tool(_)
                                | Data::Wobj(_)
                                | Data::Opaque(_)
                        )
                    )
            });
            if is_unmodelled_motion(word) {
                // A motion instruction not read here: listed, and a motion whose target is
                // its text, so that it has a verdict.
                let mut m = Motion::new(
                    MoveKind::Linear,
                    Target::Unknown(ctx.range_text(s, e.saturating_sub(1))),
                    index,
                    head.line,
                );
                let (args, leading) = split_args(&ctx, s + 1, e.saturating_sub(1));
                m.frame = args
                    .iter()
                    .flat_map(|a| a.options.iter())
                    .chain(leading.iter())
                    .find(|(n, _, _)| n == "wobj")
                    .and_then(|(_, a, b)| frame_ref(&ctx, *a, *b, "wobj0", &out.data));
                m.frame_source = FrameSource::of(&m.frame);
                m.form = MotionForm::Process;
                m.issues
                    .push(format!("the motion instruction {word} is not modelled"));
                m.condition = out.condition.clone();
                crate::limits::check_motion_count(out.motions.len(), ctx.file, head.line)?;
                out.motions.push(m);
                out.not_understood.push(ctx.not_understood(head.line));
                moved_in_routine = true;
                continue;
            }
            if uses_geometry {
                out.not_understood.push(ctx.not_understood(head.line));
            }
            // A call of another routine of the program may move the robot.
            if routines.contains(&lower) {
                moved_in_routine = true;
                let (args, _) = split_args(&ctx, s + 1, e.saturating_sub(1));
                let args = args
                    .iter()
                    .map(|a| {
                        (a.to - a.from == 1 && tokens[a.from].kind == TokKind::Ident)
                            .then(|| ctx.tok_text(&tokens[a.from]).to_string())
                    })
                    .collect();
                calls
                    .events
                    .entry(routine.clone())
                    .or_default()
                    .push(Event::Call {
                        callee: lower.clone(),
                        args,
                        file: index,
                        line: head.line,
                    });
            }
        }
    }
    calls.take_motions(&routine, out.motions.len());
    fill_declared_targets(&mut out);
    follow_calls(&calls, &files, &mut out);
    // Work objects assigned once, unconditionally, at the start of `main`: the motions in
    // them use the assigned value.
    let file_name = |f: usize| files.get(f).map_or("", |x| x.name.as_str()).to_string();
    for m in &mut out.motions {
        let Some(f) = &mut m.frame else { continue };
        let key = f.name.to_ascii_lowercase();
        if let Some(&d) = wobj_assigned.get(&key) {
            f.decl = Some(d);
            m.frame_source = FrameSource::Assigned;
        } else if let Some((fi, l)) = wobj_runtime.get(&key) {
            m.issues.push(format!(
                "the work object {} is assigned at run time at {}:{l} (inside a block, after a \
                 motion or a call, or not a constant): its declared value is not the one every \
                 motion uses",
                f.name,
                file_name(*fi)
            ));
        }
    }
    for m in &mut out.motions {
        for t in std::iter::once(&m.target).chain(m.via.iter()) {
            let name = match t {
                Target::Cartesian(c) => c.name.clone(),
                Target::Joints(j) => j.name.clone(),
                Target::Unknown(_) => None,
            };
            if let Some(n) = name
                && let Some((fi, l)) = target_runtime.get(&n.to_ascii_lowercase())
            {
                m.issues.push(format!(
                    "{n} (or a component of it, such as {n}.trans.z) is assigned at {}:{l}: the \
                     robot goes where that assignment says, which the correction of its \
                     declaration does not change",
                    file_name(*fi)
                ));
            }
        }
    }
    let mut program = Program::new("rapid", files);
    program.motions = out.motions;
    program.frames = out.frames;
    program.tools = out.tools;
    out.not_understood.sort_by_key(|n| (n.file, n.line));
    out.not_understood.dedup();
    program.not_understood = out.not_understood;
    Ok(program)
}

/// One step of a routine, in its order.
#[derive(Debug, Clone)]
enum Event {
    /// The motion with this index in [`Collected::motions`].
    Motion(usize),
    /// A call of a routine of the program, with its positional arguments (the name when an
    /// argument is a plain name).
    Call {
        callee: String,
        args: Vec<Option<String>>,
        file: usize,
        line: usize,
    },
}

/// The routines of a program as steps, for following the calls from `main`.
#[derive(Debug, Default)]
struct CallGraph {
    /// Lower-case routine name -> its motions and calls in order.
    events: HashMap<String, Vec<Event>>,
    /// Lower-case routine name -> its positional (non-optional) parameter names, lower case.
    params: HashMap<String, Vec<String>>,
    /// Motions already assigned to a routine.
    taken: usize,
}

impl CallGraph {
    /// The motions read since the last call belong to `routine`.
    fn take_motions(&mut self, routine: &str, n_motions: usize) {
        let list = match self.events.get_mut(routine) {
            Some(list) => list,
            None => self.events.entry(routine.to_string()).or_default(),
        };
        list.extend((self.taken..n_motions).map(Event::Motion));
        self.taken = n_motions.max(self.taken);
    }
}

/// Deepest chain of procedure calls followed from `main`.
pub const MAX_CALL_DEPTH: usize = 32;

/// The positional parameters of a routine header `(PERS wobjdata w, robtarget p, \num n)` in
/// `tokens[from..to]`, in order: the last name of each top-level group that does not start
/// with `\` (optional parameters are passed by name).
fn positional_params(ctx: &Ctx, from: usize, to: usize) -> Vec<String> {
    let toks = ctx.tokens;
    let mut out = Vec::new();
    let mut depth = 0i64;
    let mut group_start = true;
    let mut optional = false;
    let mut last: Option<String> = None;
    for t in toks.iter().take(to).skip(from) {
        match t.kind {
            TokKind::Punct(b'(') if depth == 0 => {
                depth = 1;
                group_start = true;
                continue;
            }
            TokKind::Punct(b'(' | b'[' | b'{') => depth += 1,
            TokKind::Punct(b')' | b']' | b'}') => {
                depth -= 1;
                if depth == 0 {
                    break;
                }
            }
            TokKind::Punct(b',') if depth == 1 => {
                if let (false, Some(n)) = (optional, last.take()) {
                    out.push(n);
                }
                group_start = true;
                optional = false;
                continue;
            }
            TokKind::Punct(b'\\') if group_start => optional = true,
            TokKind::Ident if depth == 1 => last = Some(ctx.tok_text(t).to_ascii_lowercase()),
            _ => {}
        }
        group_start = false;
    }
    if let (false, Some(n)) = (optional, last) {
        out.push(n);
    }
    out
}

/// Follows the procedure calls from `main`: each motion gets its rank in execution order,
/// and a motion whose work object is a routine parameter gets the work object each call
/// passes (through chains of calls). A routine that calls itself, directly or through
/// others, and calls deeper than [`MAX_CALL_DEPTH`] are not followed and are listed.
fn follow_calls(calls: &CallGraph, files: &[SourceFile], out: &mut Collected) {
    if !calls.events.contains_key("main") {
        return;
    }
    struct Walk<'a> {
        calls: &'a CallGraph,
        order: Vec<usize>,
        seen: Vec<bool>,
        /// Per motion: the work object each call passes, and the call's place.
        passed: HashMap<usize, Vec<(Option<String>, usize, usize)>>,
        stopped: Vec<(usize, usize)>,
        stack: Vec<String>,
        steps: usize,
    }
    const MAX_STEPS: usize = 1_000_000;
    fn walk(
        w: &mut Walk,
        routine: &str,
        bindings: &HashMap<String, Option<String>>,
        site: Option<(usize, usize)>,
        motions: &[Motion],
    ) {
        let Some(events) = w.calls.events.get(routine) else {
            return;
        };
        w.stack.push(routine.to_string());
        for ev in events {
            w.steps += 1;
            if w.steps > MAX_STEPS {
                break;
            }
            match ev {
                Event::Motion(i) => {
                    if let Some(seen) = w.seen.get_mut(*i)
                        && !*seen
                    {
                        *seen = true;
                        w.order.push(*i);
                    }
                    let Some(m) = motions.get(*i) else { continue };
                    if m.frame_source == FrameSource::Parameter
                        && let Some(f) = &m.frame
                        && let Some((file, line)) = site
                    {
                        let passed = bindings
                            .get(&f.name.to_ascii_lowercase())
                            .cloned()
                            .flatten();
                        w.passed.entry(*i).or_default().push((passed, file, line));
                    }
                }
                Event::Call {
                    callee,
                    args,
                    file,
                    line,
                } => {
                    // A recursive call, or one nested too deep, is not followed: its line is
                    // listed as not understood.
                    if w.stack.contains(callee) || w.stack.len() >= MAX_CALL_DEPTH {
                        w.stopped.push((*file, *line));
                        continue;
                    }
                    let names = w.calls.params.get(callee).cloned().unwrap_or_default();
                    let inner: HashMap<String, Option<String>> = names
                        .iter()
                        .zip(args.iter())
                        .map(|(p, a)| {
                            let actual = a.as_ref().and_then(|a| {
                                let key = a.to_ascii_lowercase();
                                match bindings.get(&key) {
                                    Some(bound) => bound.clone(),
                                    None => Some(a.clone()),
                                }
                            });
                            (p.clone(), actual)
                        })
                        .collect();
                    walk(w, callee, &inner, Some((*file, *line)), motions);
                }
            }
        }
        w.stack.pop();
    }
    let mut w = Walk {
        calls,
        order: Vec::new(),
        seen: vec![false; out.motions.len()],
        passed: HashMap::new(),
        stopped: Vec::new(),
        stack: Vec::new(),
        steps: 0,
    };
    walk(&mut w, "main", &HashMap::new(), None, &out.motions);
    for (rank, &i) in w.order.iter().enumerate() {
        out.motions[i].execution = Some(rank);
    }
    let file_name = |f: usize| files.get(f).map_or("", |x| x.name.as_str());
    for (i, passed) in w.passed {
        let m = &mut out.motions[i];
        let Some(param) = m.frame.as_ref().map(|f| f.name.clone()) else {
            continue;
        };
        let mut names: Vec<Option<String>> = Vec::new();
        for (p, _, _) in &passed {
            let key = p.as_ref().map(|n| n.to_ascii_lowercase());
            if !names
                .iter()
                .any(|n| n.as_ref().map(|x| x.to_ascii_lowercase()) == key)
            {
                names.push(p.clone());
            }
        }
        let sites = passed
            .iter()
            .map(|(p, f, l)| {
                format!(
                    "{} at {}:{l}",
                    p.as_deref().unwrap_or("an expression"),
                    file_name(*f)
                )
            })
            .collect::<Vec<_>>()
            .join(", ");
        m.issues
            .retain(|x| !x.starts_with(&format!("the work object '{param}' is a ")));
        match names.as_slice() {
            [Some(name)] => {
                m.frame = if name.eq_ignore_ascii_case("wobj0") {
                    None
                } else {
                    let decl = match out.data.get(&name.to_ascii_lowercase()) {
                        Some(Data::Wobj(d)) => *d,
                        _ => None,
                    };
                    Some(FrameRef {
                        name: name.clone(),
                        decl,
                    })
                };
                m.frame_source = FrameSource::of(&m.frame);
            }
            _ => m.issues.push(format!(
                "the work object '{param}' is a routine parameter and the calls pass different \
                 frames or an expression ({sites}): one target cannot be right in each"
            )),
        }
    }
    for (file, line) in w.stopped {
        if let Some(f) = files.get(file) {
            out.not_understood.push(NotUnderstood {
                file,
                line,
                text: String::from_utf8_lossy(f.line_bytes(line))
                    .trim()
                    .to_string(),
            });
        }
    }
}

/// The parameters of a routine header `(PERS wobjdata w, robtarget p, \num n)` in
/// `tokens[from..to]`: lower-case name -> type name.
fn routine_params(ctx: &Ctx, from: usize, to: usize) -> HashMap<String, String> {
    let mut out = HashMap::new();
    let toks = ctx.tokens;
    let mut k = from;
    while k + 1 < to {
        let (a, b) = (&toks[k], &toks[k + 1]);
        if a.kind == TokKind::Ident && b.kind == TokKind::Ident {
            let ty = ctx.tok_text(a).to_ascii_lowercase();
            if !["var", "pers", "inout"].contains(&ty.as_str()) {
                out.insert(ctx.tok_text(b).to_ascii_lowercase(), ty);
                k += 2;
                continue;
            }
        }
        k += 1;
    }
    out
}
