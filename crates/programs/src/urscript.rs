//! Universal Robots URScript.
//!
//! Read: `movej`/`movel`/`movep`/`movec` with a pose literal `p[x, y, z, rx, ry, rz]`
//! (metres, rotation vector in radians), a joint list `[q1, .., q6]` (radians), a pose or
//! joint variable assigned from a literal (`p1 = p[...]`, `global home = [...]`), or
//! `pose_trans(Feature, p[...])` (a target in the feature frame `Feature`, as PolyScope writes
//! feature-relative waypoints). `set_tcp(p[...])` declares the tool; `set_reference(p[...])`
//! declares the frame of the Cartesian targets that follow; a pose variable used as the first
//! argument of `pose_trans` is a frame declaration.
//!
//! `v=` of `movel`/`movep`/`movec` is the TCP speed (m/s). Statements that are not motions
//! (I/O, control flow, `textmsg`, ...) pass through untouched; a motion, `set_tcp` or
//! `set_reference` whose arguments cannot be read as above is listed in `not_understood`.
//! A variable reassigned from an expression is no longer a declaration: motions to it are
//! unknown targets. URScript has no configuration data.
//!
//! A statement continues on the next lines while a bracket it opens is still open (a pose or
//! a call written over several lines, with `#` comments between); the motion is listed at
//! its first line, each number at its own.

use std::collections::HashMap;

use nalgebra::Isometry3;
use robocal_kinematics::pose::{AngleUnit, LengthUnit, PoseConvention, vector_from_pose};

use crate::dialect::{Dialect, DialectRef};
use crate::error::{ProgramError, Result};
use crate::lex::Cursor;
use crate::model::{
    CartesianTarget, Configuration, FrameRef, JointTarget, Motion, MoveKind, NotUnderstood,
    NumberField, PoseDecl, PoseEncoding, Program, SourceFile, Target,
};

/// The URScript dialect.
#[derive(Debug, Clone, Copy, Default)]
pub struct UrScript;

/// How URScript prints a pose: rotation vector, metres, radians.
pub const UR_ENCODING: PoseEncoding = PoseEncoding {
    convention: PoseConvention::RotationVector,
    length: LengthUnit::M,
    angle: AngleUnit::Rad,
};

#[derive(Debug, Clone)]
enum Var {
    Pose(Box<CartesianTarget>, Option<usize>),
    Joints(JointTarget),
    Computed,
}

/// One argument of a call, as far as this dialect reads it.
enum Arg {
    Pose(Vec<NumberField>),
    List(Vec<NumberField>),
    Name(String, usize),
    PoseTrans(String, Box<Arg>),
    Keyword(String, Option<NumberField>),
    Other(String),
}

fn pose_from_fields(fields: &[NumberField]) -> Isometry3<f64> {
    let v: Vec<f64> = fields.iter().map(|f| f.value).collect();
    // Six finite numbers always make a pose (rotation vector of any length).
    robocal_kinematics::pose::pose_from_vector(PoseConvention::RotationVector, &v)
        .unwrap_or_else(|_| Isometry3::identity())
}

struct Parser<'a> {
    files: &'a [SourceFile],
    program: Program,
    vars: HashMap<String, Var>,
    tool: Option<FrameRef>,
    reference: Option<FrameRef>,
}

/// The statement text of a line: without leading whitespace and without a `#` comment
/// (outside strings).
fn code_range(line: &[u8], start: usize) -> (usize, usize) {
    let mut s = 0;
    while s < line.len() && (line[s] == b' ' || line[s] == b'\t') {
        s += 1;
    }
    let mut in_str = false;
    let mut e = line.len();
    for (i, &c) in line.iter().enumerate().skip(s) {
        if c == b'"' {
            in_str = !in_str;
        } else if c == b'#' && !in_str {
            e = i;
            break;
        }
    }
    while e > s && (line[e - 1] == b' ' || line[e - 1] == b'\t') {
        e -= 1;
    }
    (start + s, start + e)
}

/// Check that brackets balance on `start..end`; error at the first offending one. The range
/// may span several lines: `#` comments and line ends close nothing but a string.
fn check_brackets(file: &SourceFile, start: usize, end: usize) -> Result<()> {
    let mut stack: Vec<(u8, usize)> = Vec::new();
    let mut in_str = false;
    let mut i = start;
    while i < end {
        let c = file.bytes[i];
        if c == b'\n' {
            in_str = false;
        } else if c == b'"' {
            in_str = !in_str;
        } else if c == b'#' && !in_str {
            while i < end && file.bytes[i] != b'\n' {
                i += 1;
            }
            continue;
        }
        i += 1;
        if in_str {
            continue;
        }
        match c {
            b'(' | b'[' | b'{' => stack.push((c, i - 1)),
            b')' | b']' | b'}' => {
                let open = match c {
                    b')' => b'(',
                    b']' => b'[',
                    _ => b'{',
                };
                match stack.pop() {
                    Some((o, _)) if o == open => {}
                    Some((o, at)) => {
                        let opened = file.location(at);
                        return Err(ProgramError::Syntax {
                            at: file.location(i - 1),
                            reason: format!(
                                "unbalanced bracket '{}': it closes the '{}' opened at line {}, \
                                 column {}",
                                c as char, o as char, opened.line, opened.column
                            ),
                        });
                    }
                    None => {
                        return Err(ProgramError::Syntax {
                            at: file.location(i - 1),
                            reason: format!(
                                "unbalanced bracket '{}': nothing open to close",
                                c as char
                            ),
                        });
                    }
                }
            }
            _ => {}
        }
    }
    if let Some((c, i)) = stack.pop() {
        return Err(ProgramError::Syntax {
            at: file.location(i),
            reason: format!("unbalanced bracket '{}' is never closed", c as char),
        });
    }
    Ok(())
}

/// Most lines one statement may span (a call or a pose continued while a bracket is open).
pub const MAX_STATEMENT_LINES: usize = 1000;

/// Net bracket depth of one line's code (strings skipped; the comment is already cut off).
fn depth_change(code: &[u8]) -> i64 {
    let mut in_str = false;
    let mut depth = 0i64;
    for &c in code {
        match c {
            b'"' => in_str = !in_str,
            b'(' | b'[' | b'{' if !in_str => depth += 1,
            b')' | b']' | b'}' if !in_str => depth -= 1,
            _ => {}
        }
    }
    depth
}

/// The statement that starts on `first` (whose code is `start..end`): while a bracket stays
/// open at the end of a line, the statement continues on the next line with code. Returns
/// the last line and the end of the statement's code.
fn statement_extent(
    file: &SourceFile,
    first: usize,
    end: usize,
    depth: i64,
) -> Result<(usize, usize)> {
    let mut depth = depth;
    let mut last = first;
    let mut stop = end;
    let mut line = first;
    while depth > 0 {
        line += 1;
        if line > file.line_count() {
            // Runs to the end of the file: `check_brackets` names the bracket never closed.
            break;
        }
        if line - first >= MAX_STATEMENT_LINES {
            return Err(ProgramError::Syntax {
                at: file.location(file.line_range(first).start),
                reason: format!(
                    "a bracket opened on this line is still open {MAX_STATEMENT_LINES} lines \
                     later; a statement may span at most {MAX_STATEMENT_LINES} lines"
                ),
            });
        }
        let r = file.line_range(line);
        let (s, e) = code_range(&file.bytes[r.clone()], r.start);
        if s < e {
            depth += depth_change(&file.bytes[s..e]);
            last = line;
            stop = e;
        }
    }
    Ok((last, stop))
}

/// Numbers in `[...]` (the cursor is on `[`); an element may be a constant expression
/// (`pi`, `-pi/2`, `d2r(90)`, `0.1+0.05`), read as its value with the expression's span.
/// `Ok(None)` when an element is not constant (a variable, a call): the list is then an
/// expression, not a literal.
fn number_list(c: &mut Cursor) -> Result<Option<Vec<NumberField>>> {
    c.expect(b'[', "'['")?;
    let mut out = Vec::new();
    if c.eat(b']') {
        return Ok(Some(out));
    }
    loop {
        c.skip_ws();
        let save = *c;
        let literal = match c.peek() {
            Some(b) if b.is_ascii_digit() || b == b'.' || b == b'-' || b == b'+' => {
                match c.number() {
                    Ok(n) => {
                        c.skip_ws();
                        if matches!(c.peek(), Some(b',' | b']')) {
                            Some(Ok(n))
                        } else {
                            None
                        }
                    }
                    Err(e) => Some(Err(e)),
                }
            }
            _ => None,
        };
        let field = match literal {
            Some(Ok(n)) => n,
            other => {
                *c = save;
                let value = const_expr(c, 0);
                let mut end = c.pos;
                match value {
                    Some(value)
                        if value.is_finite() && {
                            c.skip_ws();
                            matches!(c.peek(), Some(b',' | b']'))
                        } =>
                    {
                        while end > save.pos && c.file.bytes[end - 1].is_ascii_whitespace() {
                            end -= 1;
                        }
                        if c.file.bytes[save.pos..end].contains(&b'\n') {
                            // An expression broken over lines is not one number to rewrite.
                            return Ok(None);
                        }
                        NumberField {
                            span: c.file.span(c.index, save.pos, end),
                            value,
                            decimals: 0,
                        }
                    }
                    _ => match other {
                        // A malformed number stays the error it was.
                        Some(Err(e)) => return Err(e),
                        _ => return Ok(None),
                    },
                }
            }
        };
        out.push(field);
        if c.eat(b']') {
            return Ok(Some(out));
        }
        c.expect(b',', "',' or ']'")?;
        if out.len() > 64 {
            return Err(c.error("list too long"));
        }
    }
}

/// The value of a constant expression of numbers, `pi`, `d2r(..)`, `r2d(..)`, `+ - * /` and
/// parentheses, up to a top-level `,`, `]` or `)`; `None` when it is anything else.
fn const_expr(c: &mut Cursor, depth: usize) -> Option<f64> {
    if depth > MAX_NESTING {
        return None;
    }
    let mut value = const_term(c, depth)?;
    loop {
        c.skip_ws();
        if c.eat(b'+') {
            value += const_term(c, depth)?;
        } else if c.peek() == Some(b'-') {
            c.pos += 1;
            value -= const_term(c, depth)?;
        } else {
            return Some(value);
        }
    }
}

fn const_term(c: &mut Cursor, depth: usize) -> Option<f64> {
    let mut value = const_factor(c, depth)?;
    loop {
        c.skip_ws();
        if c.eat(b'*') {
            value *= const_factor(c, depth)?;
        } else if c.eat(b'/') {
            value /= const_factor(c, depth)?;
        } else {
            return Some(value);
        }
    }
}

fn const_factor(c: &mut Cursor, depth: usize) -> Option<f64> {
    c.skip_ws();
    match c.peek()? {
        b'-' => {
            c.pos += 1;
            Some(-const_factor(c, depth + 1)?)
        }
        b'+' => {
            c.pos += 1;
            const_factor(c, depth + 1)
        }
        b'(' => {
            c.pos += 1;
            let v = const_expr(c, depth + 1)?;
            c.eat(b')').then_some(v)
        }
        b if b.is_ascii_digit() || b == b'.' => c.number().ok().map(|n| n.value),
        _ => {
            let name = c.ident()?;
            match name {
                "pi" => Some(std::f64::consts::PI),
                "d2r" | "r2d" => {
                    if !c.eat(b'(') {
                        return None;
                    }
                    let v = const_expr(c, depth + 1)?;
                    if !c.eat(b')') {
                        return None;
                    }
                    Some(if name == "d2r" {
                        v.to_radians()
                    } else {
                        v.to_degrees()
                    })
                }
                _ => None,
            }
        }
    }
}

/// Skip a balanced expression up to a top-level ',' or ')'.
fn skip_expr(c: &mut Cursor) -> String {
    let start = c.pos;
    let mut depth = 0i32;
    let mut in_str = false;
    while let Some(b) = c.peek() {
        if b == b'\n' {
            in_str = false;
        } else if b == b'"' {
            in_str = !in_str;
        } else if !in_str && Some(b) == c.comment {
            while !matches!(c.peek(), None | Some(b'\n')) {
                c.pos += 1;
            }
            continue;
        } else if !in_str {
            match b {
                b'(' | b'[' | b'{' => depth += 1,
                b')' | b']' | b'}' => {
                    if depth == 0 {
                        break;
                    }
                    depth -= 1;
                }
                b',' if depth == 0 => break,
                _ => {}
            }
        }
        c.pos += 1;
    }
    String::from_utf8_lossy(&c.file.bytes[start..c.pos])
        .trim()
        .to_string()
}

/// Deepest nesting of `pose_trans(..)` read in one argument.
pub const MAX_NESTING: usize = 32;

fn arg(c: &mut Cursor) -> Result<Arg> {
    arg_at(c, 0)
}

fn arg_at(c: &mut Cursor, depth: usize) -> Result<Arg> {
    c.skip_ws();
    let save = *c;
    if c.peek() == Some(b'[') {
        if let Some(list) = number_list(c)? {
            return Ok(Arg::List(list));
        }
        *c = save;
        return Ok(Arg::Other(skip_expr(c)));
    }
    let name_at = c.pos;
    if let Some(name) = c.ident() {
        if name == "p" && {
            c.skip_ws();
            c.peek() == Some(b'[')
        } {
            if let Some(list) = number_list(c)? {
                return Ok(Arg::Pose(list));
            }
            *c = save;
            return Ok(Arg::Other(skip_expr(c)));
        }
        if c.eat(b'=') {
            let before = *c;
            let v = c.number().ok();
            c.skip_ws();
            if v.is_none() || !matches!(c.peek(), Some(b',' | b')') | None) {
                *c = before;
                skip_expr(c);
                return Ok(Arg::Keyword(name.to_string(), None));
            }
            return Ok(Arg::Keyword(name.to_string(), v));
        }
        if name == "pose_trans" && c.eat(b'(') {
            if depth >= MAX_NESTING {
                return Err(c.error(format!(
                    "pose_trans(..) nested deeper than {MAX_NESTING} levels"
                )));
            }
            let inner = *c;
            if let Some(frame) = c.ident()
                && c.eat(b',')
            {
                let second = arg_at(c, depth + 1)?;
                if c.eat(b')') {
                    c.skip_ws();
                    if matches!(c.peek(), Some(b',' | b')') | None) {
                        return Ok(Arg::PoseTrans(frame.to_string(), Box::new(second)));
                    }
                }
            }
            *c = inner;
            *c = save;
            return Ok(Arg::Other(skip_expr(c)));
        }
        c.skip_ws();
        if matches!(c.peek(), Some(b',' | b')') | None) {
            return Ok(Arg::Name(name.to_string(), name_at));
        }
    }
    *c = save;
    Ok(Arg::Other(skip_expr(c)))
}

/// Arguments of a call; the cursor is just after `(`.
fn args(c: &mut Cursor) -> Result<Vec<Arg>> {
    let mut out = Vec::new();
    if c.eat(b')') {
        return Ok(out);
    }
    loop {
        out.push(arg(c)?);
        if c.eat(b')') {
            return Ok(out);
        }
        c.expect(b',', "',' or ')'")?;
        if out.len() > 32 {
            return Err(c.error("too many arguments"));
        }
    }
}

impl<'a> Parser<'a> {
    fn not_understood(&mut self, file: usize, line: usize) {
        let text = String::from_utf8_lossy(self.files[file].line_bytes(line))
            .trim()
            .to_string();
        self.program
            .not_understood
            .push(NotUnderstood { file, line, text });
    }

    fn cartesian(
        &self,
        fields: Vec<NumberField>,
        name: Option<String>,
        file: usize,
        line: usize,
    ) -> CartesianTarget {
        CartesianTarget {
            pose: pose_from_fields(&fields),
            config: Configuration::None,
            encoding: UR_ENCODING,
            fields,
            name,
            decl_line: line,
            decl_file: file,
        }
    }

    fn joints(
        fields: Vec<NumberField>,
        name: Option<String>,
        file: usize,
        line: usize,
    ) -> JointTarget {
        JointTarget {
            joints: fields.iter().map(|f| f.value).collect(),
            unit: AngleUnit::Rad,
            fields,
            name,
            decl_line: line,
            decl_file: file,
        }
    }

    /// A target argument and the frame it is in (`None` for "the current reference").
    /// `Ok(None)` = not readable.
    fn target(
        &mut self,
        a: &Arg,
        c: &Cursor,
        file: usize,
        line: usize,
    ) -> Result<Option<(Target, Option<FrameRef>)>> {
        Ok(match a {
            Arg::Pose(f) if f.len() == 6 => Some((
                Target::Cartesian(Box::new(self.cartesian(f.clone(), None, file, line))),
                self.reference.clone(),
            )),
            Arg::List(f) if !f.is_empty() => Some((
                Target::Joints(Box::new(Self::joints(f.clone(), None, file, line))),
                None,
            )),
            Arg::Name(n, at) => match self.vars.get(n) {
                Some(Var::Pose(t, _)) => {
                    Some((Target::Cartesian(t.clone()), self.reference.clone()))
                }
                Some(Var::Joints(j)) => Some((Target::Joints(Box::new(j.clone())), None)),
                Some(Var::Computed) => Some((Target::Unknown(n.clone()), None)),
                None => {
                    return Err(ProgramError::Undeclared {
                        at: c.file.location(*at),
                        kind: "target",
                        name: n.clone(),
                        hint: String::new(),
                    });
                }
            },
            Arg::PoseTrans(frame, inner) => {
                let fref = match self.vars.get(frame) {
                    Some(Var::Pose(t, decl)) => {
                        let idx = match decl {
                            Some(i) => *i,
                            None => {
                                self.program.frames.push(PoseDecl {
                                    name: frame.clone(),
                                    pose: t.pose,
                                    encoding: UR_ENCODING,
                                    fields: t.fields.clone(),
                                    file: t.decl_file,
                                    line: t.decl_line,
                                });
                                let i = self.program.frames.len() - 1;
                                self.vars
                                    .insert(frame.clone(), Var::Pose(t.clone(), Some(i)));
                                i
                            }
                        };
                        FrameRef {
                            name: frame.clone(),
                            decl: Some(idx),
                        }
                    }
                    Some(_) => return Ok(None),
                    None => {
                        return Err(ProgramError::Undeclared {
                            at: c.file.location(c.pos),
                            kind: "frame",
                            name: frame.clone(),
                            hint: String::new(),
                        });
                    }
                };
                match self.target(inner, c, file, line)? {
                    Some((t @ Target::Cartesian(_), _)) => Some((t, Some(fref))),
                    _ => None,
                }
            }
            _ => None,
        })
    }

    /// One statement (`start..end`, possibly over several lines): an assignment, a motion,
    /// `set_tcp` or `set_reference`; anything else passes.
    fn statement(&mut self, fi: usize, line: usize, start: usize, end: usize) -> Result<()> {
        let file = &self.files[fi];
        check_brackets(file, start, end)?;
        let mut c = Cursor::multiline(file, fi, start, end, b'#');
        let text = &file.bytes[start..end];
        let mut word = c.ident().unwrap_or("");
        if word == "global" || word == "local" {
            word = c.ident().unwrap_or("");
        }
        let word = word.to_string();
        if word.is_empty() {
            return Ok(());
        }
        // Assignment `name = ...`
        let after_name = c;
        if c.eat(b'=') && c.peek() != Some(b'=') {
            return self.assignment(c, word, fi, line);
        }
        c = after_name;
        let kind = match word.as_str() {
            "movej" => Some(MoveKind::Joint),
            "movel" | "movep" => Some(MoveKind::Linear),
            "movec" => Some(MoveKind::Circular),
            _ => None,
        };
        let is_tcp = word == "set_tcp";
        let is_ref = word == "set_reference";
        if kind.is_none() && !is_tcp && !is_ref {
            return Ok(());
        }
        if !c.eat(b'(') {
            self.not_understood(fi, line);
            return Ok(());
        }
        let a = args(&mut c)?;
        if !c.at_end() {
            self.not_understood(fi, line);
            return Ok(());
        }
        if is_tcp || is_ref {
            return self.set_pose(&a, is_tcp, fi, line);
        }
        let Some(kind) = kind else { return Ok(()) };
        self.motion(kind, &a, &c, text, fi, line)
    }

    /// `name = value` (the cursor after `=`): a pose or joint list of constants is a
    /// variable the motions may use; anything else is computed at run time.
    fn assignment(&mut self, mut v: Cursor, word: String, fi: usize, line: usize) -> Result<()> {
        let value = arg(&mut v)?;
        let tail_ok = v.at_end();
        let var = match value {
            Arg::Pose(f) if f.len() == 6 && tail_ok => Var::Pose(
                Box::new(self.cartesian(f, Some(word.clone()), fi, line)),
                None,
            ),
            Arg::List(f) if !f.is_empty() && tail_ok => {
                Var::Joints(Self::joints(f, Some(word.clone()), fi, line))
            }
            _ => Var::Computed,
        };
        self.vars.insert(word, var);
        Ok(())
    }

    /// `set_tcp(pose)` (`is_tcp`) or `set_reference(pose)` with its arguments `a`: the tool
    /// or frame of the motions after it, declared where its numbers are printed.
    fn set_pose(&mut self, a: &[Arg], is_tcp: bool, fi: usize, line: usize) -> Result<()> {
        let file = &self.files[fi];
        let decl = match a.first() {
            Some(Arg::Pose(f)) if f.len() == 6 => Some((
                if is_tcp { "tcp" } else { "reference" }.to_string(),
                f.clone(),
            )),
            Some(Arg::Name(n, at)) => match self.vars.get(n) {
                Some(Var::Pose(t, _)) => Some((n.clone(), t.fields.clone())),
                Some(_) => None,
                None => {
                    return Err(ProgramError::Undeclared {
                        at: file.location(*at),
                        kind: if is_tcp { "tool" } else { "frame" },
                        name: n.clone(),
                        hint: String::new(),
                    });
                }
            },
            _ => None,
        };
        let Some((name, fields)) = decl else {
            self.not_understood(fi, line);
            return Ok(());
        };
        let (df, dl) = (fields[0].span.file(), fields[0].span.line());
        let d = PoseDecl {
            name: name.clone(),
            pose: pose_from_fields(&fields),
            encoding: UR_ENCODING,
            fields,
            file: df,
            line: dl,
        };
        if is_tcp {
            self.program.tools.push(d);
            self.tool = Some(FrameRef {
                name,
                decl: Some(self.program.tools.len() - 1),
            });
        } else {
            self.program.frames.push(d);
            self.reference = Some(FrameRef {
                name,
                decl: Some(self.program.frames.len() - 1),
            });
        }
        Ok(())
    }

    /// A motion of `kind` with its arguments `a` (`text`: the statement, the target of a
    /// motion whose target is not read): its target, via point (circular) and speed, added
    /// to the program.
    fn motion(
        &mut self,
        kind: MoveKind,
        a: &[Arg],
        c: &Cursor,
        text: &[u8],
        fi: usize,
        line: usize,
    ) -> Result<()> {
        let positional: Vec<&Arg> = a
            .iter()
            .filter(|x| !matches!(x, Arg::Keyword(..)))
            .collect();
        let speed = move_speed(kind, a, &positional);
        let (via_arg, to_arg) = match kind {
            MoveKind::Circular if positional.len() >= 2 => (Some(positional[0]), positional[1]),
            MoveKind::Circular => {
                self.not_understood(fi, line);
                return Ok(());
            }
            _ => match positional.first() {
                Some(t) => (None, *t),
                None => {
                    self.not_understood(fi, line);
                    return Ok(());
                }
            },
        };
        let Some((target, frame)) = self.target(to_arg, c, fi, line)? else {
            return self.unread_target(kind, to_arg, text, fi, line);
        };
        let via = match via_arg {
            Some(v) => match self.target(v, c, fi, line)? {
                Some((t, _)) => Some(t),
                None => {
                    self.not_understood(fi, line);
                    Some(Target::Unknown("via".into()))
                }
            },
            None => None,
        };
        let frame = if matches!(target, Target::Joints(_)) {
            None
        } else {
            frame
        };
        crate::limits::check_motion_count(self.program.motions.len(), &self.files[fi], line)?;
        self.program.motions.push(Motion {
            kind,
            target,
            via,
            frame: frame.clone(),
            tool: self.tool.clone(),
            speed_m_s: if kind == MoveKind::Joint { None } else { speed },
            file: fi,
            line,
            form: crate::model::MotionForm::Absolute,
            frame_source: crate::model::FrameSource::of(&frame),
            offset: None,
            issues: Vec::new(),
            condition: None,
            execution: None,
            increment: None,
        });
        Ok(())
    }

    /// A motion whose target argument `to_arg` is not read: listed, with the argument (or
    /// the statement `text`) as its target.
    fn unread_target(
        &mut self,
        kind: MoveKind,
        to_arg: &Arg,
        text: &[u8],
        fi: usize,
        line: usize,
    ) -> Result<()> {
        let text = match to_arg {
            Arg::Other(s) => s.clone(),
            _ => String::from_utf8_lossy(text).to_string(),
        };
        self.not_understood(fi, line);
        crate::limits::check_motion_count(self.program.motions.len(), &self.files[fi], line)?;
        self.program.motions.push(Motion {
            kind,
            target: Target::Unknown(text),
            via: None,
            frame: None,
            tool: self.tool.clone(),
            speed_m_s: None,
            file: fi,
            line,
            form: crate::model::MotionForm::Absolute,
            frame_source: crate::model::FrameSource::Base,
            offset: None,
            issues: Vec::new(),
            condition: None,
            execution: None,
            increment: None,
        });
        Ok(())
    }
}

/// The speed of a motion, m/s: its `v=` argument, else the fourth positional argument of a
/// `movec` when it is a plain number.
fn move_speed(kind: MoveKind, a: &[Arg], positional: &[&Arg]) -> Option<f64> {
    a.iter()
        .filter_map(|x| match x {
            Arg::Keyword(k, Some(v)) if k == "v" => Some(v.value),
            _ => None,
        })
        .next()
        .or_else(|| match (kind, positional.len()) {
            (MoveKind::Circular, n) if n >= 4 => match positional[3] {
                Arg::Other(s) => s.parse().ok(),
                _ => None,
            },
            _ => None,
        })
}

impl Dialect for UrScript {
    fn notation_label(&self) -> (&'static str, &'static str) {
        (
            "Universal Robots (feature / pose)",
            "m, rotation vector in rad",
        )
    }

    fn name(&self) -> &'static str {
        "urscript"
    }

    fn extensions(&self) -> &'static [&'static str] {
        &["script", "urscript"]
    }

    fn detect(&self, text: &[u8]) -> bool {
        let head = &text[..text.len().min(1 << 20)];
        ["movej(", "movel(", "movep(", "movec(", "set_tcp("]
            .iter()
            .any(|w| head.windows(w.len()).any(|x| x == w.as_bytes()))
    }

    fn parse(&self, files: Vec<SourceFile>) -> Result<Program> {
        let mut p = Parser {
            files: &files,
            program: Program::new(DialectRef::new(&UrScript), Vec::new()),
            vars: HashMap::new(),
            tool: None,
            reference: None,
        };
        for (fi, file) in files.iter().enumerate() {
            let mut line = 1;
            while line <= file.line_count() {
                let r = file.line_range(line);
                let (s, e) = code_range(&file.bytes[r.clone()], r.start);
                if s < e {
                    let depth = depth_change(&file.bytes[s..e]);
                    let (last, end) = statement_extent(file, line, e, depth)?;
                    p.statement(fi, line, s, end)?;
                    line = last;
                }
                line += 1;
            }
        }
        let mut program = p.program;
        program.files = files;
        Ok(program)
    }

    fn notation(&self, pose: &Isometry3<f64>) -> String {
        let v = vector_from_pose(PoseConvention::RotationVector, pose);
        format!(
            "p[{:.6}, {:.6}, {:.6}, {:.6}, {:.6}, {:.6}]",
            v[0], v[1], v[2], v[3], v[4], v[5]
        )
    }

    fn aliases(&self) -> &'static [&'static str] {
        &["ur", "script"]
    }

    fn export(
        &self,
        motions: &[crate::path::PathMotion],
        tool: Option<&Isometry3<f64>>,
        source: &str,
    ) -> Result<crate::export::Export> {
        crate::export::to_urscript(motions, tool, source)
    }
}
