//! KUKA KRL: a `.src` alone or a `.src` with its `.dat`.
//!
//! Read: `PTP`/`LIN`/`CIRC` (and the spline forms `SPTP`/`SLIN`/`SCIRC`) with an inline
//! aggregate `{X .., Y .., Z .., A .., B .., C ..[, S .., T ..]}` (mm, degrees, `A, B, C` =
//! rotations about Z, Y, X: `R = Rz(A) Ry(B) Rx(C)`), an axis aggregate `{A1 .., .., A6 ..}`
//! (degrees; the type prefix `POS:`, `E6POS:`, `AXIS:`, `E6AXIS:`, `FRAME:` is optional), or
//! the name of a `DECL E6POS/POS/E6AXIS/AXIS/FRAME` declared in the `.dat` or the `.src`,
//! including the names inside inline-form FOLDs (`PTP XP1`). Frames: `$BASE = {..}`,
//! `$BASE = NAME` (a declared `FRAME`), `$BASE = BASE_DATA[n]`, `BAS(#BASE, n)`, and the
//! `BASE_NO` of the `FDAT` an inline form activates (`FDAT_ACT = FP1`); tools likewise with
//! `$TOOL`, `TOOL_DATA[n]`, `BAS(#TOOL, n)`, `TOOL_NO`. `BASE_DATA[0]` / `$NULLFRAME` = the
//! robot's world frame (no frame). `$VEL.CP` (m/s) is the speed of the linear motions after it.
//!
//! Names are case-insensitive, as in KRL. `PTP $AXIS_ACT`, `$POS_ACT` and the `HOME` positions
//! of `$config.dat` (`XHOME`, `XHOME1`..) are targets the program does not state (listed in
//! `not_understood`); partial aggregates and other motion shapes pass through and are listed.
//! `LIN_REL`/`PTP_REL` with an aggregate of constant `X, Y, Z[, A, B, C]` is an increment
//! ([`crate::model::Increment`]) in the base's axes (`#BASE`, the default) or the tool's
//! (`#TOOL`); axis increments and other forms are listed. The `.dat` is read from beside the `.src` (same stem, `.dat` in any
//! case); if it is missing, the first name the `.src` needs from it is an error there. Data
//! lists of other modules given with the program contribute their `DECL GLOBAL` declarations
//! (a target, frame or tool declared there is rewritten there); the program's own
//! declarations take precedence.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::Isometry3;
use robocal_kinematics::pose::{AngleUnit, LengthUnit, PoseConvention, vector_from_pose};

mod aggregate;
mod statement;

use crate::dialect::{Dialect, DialectRef, read_file};
use crate::error::{ProgramError, Result};
use crate::lex::{Cursor, starts_with_word};
use crate::model::{
    CartesianTarget, FrameRef, JointTarget, NotUnderstood, PoseDecl, PoseEncoding, Program,
    SourceFile, Target,
};
use aggregate::{aggregate, axis, cartesian};

/// The KUKA KRL dialect.
#[derive(Debug, Clone, Copy, Default)]
pub struct Krl;

/// How KRL prints a pose: `X Y Z A B C`, mm, degrees.
pub const KRL_ENCODING: PoseEncoding = PoseEncoding {
    convention: PoseConvention::KukaAbc,
    length: LengthUnit::Mm,
    angle: AngleUnit::Deg,
};

#[derive(Debug, Clone)]
enum Decl {
    Pose(Box<CartesianTarget>),
    Axis(JointTarget),
    Frame(usize),
    Fdat {
        tool: Option<u32>,
        base: Option<u32>,
    },
    /// Declared without a value (`DECL E6POS XP1`): set at run time.
    NoValue,
}

/// An open control block (`IF`, `SWITCH`, a loop) and what `$BASE`/`$TOOL` were before it.
#[derive(Debug, Clone)]
struct Block {
    line: usize,
    base_before: Option<FrameRef>,
    tool_before: Option<FrameRef>,
    /// `$BASE` / `$TOOL` set in some branch.
    base_changed: bool,
    tool_changed: bool,
}

struct Parser<'a> {
    files: &'a [SourceFile],
    program: Program,
    decls: HashMap<String, Decl>,
    base: Option<FrameRef>,
    tool: Option<FrameRef>,
    vel_cp: Option<f64>,
    dat_missing: Option<String>,
    /// Open control blocks.
    blocks: Vec<Block>,
    /// Why `$BASE` is not known here (it depends on the branch taken, or its value is not
    /// read).
    base_ambiguous: Option<String>,
    /// Likewise `$TOOL`.
    tool_ambiguous: Option<String>,
    /// `BASE_DATA[n]` / `TOOL_DATA[n]` assigned unconditionally in the code: the declaration.
    data_decls: HashMap<String, usize>,
    /// Frames assigned inside a control block: name -> line.
    data_conditional: HashMap<String, usize>,
    /// Frame declarations that are run-time assignments (`$BASE = {..}`, `BASE_DATA[1] = ..`).
    assigned: Vec<usize>,
    /// Targets (or their components) assigned in the code: name -> first such line.
    target_assigned: HashMap<String, (usize, usize)>,
}

/// The statement part of a line: from the first non-blank byte to a `;` comment.
fn code_range(file: &SourceFile, line: usize) -> (usize, usize) {
    let r = file.line_range(line);
    let b = &file.bytes;
    let mut s = r.start;
    while s < r.end && (b[s] == b' ' || b[s] == b'\t') {
        s += 1;
    }
    let mut e = s;
    let mut in_str = false;
    while e < r.end {
        match b[e] {
            b'"' => in_str = !in_str,
            b';' if !in_str => break,
            _ => {}
        }
        e += 1;
    }
    while e > s && (b[e - 1] == b' ' || b[e - 1] == b'\t') {
        e -= 1;
    }
    (s, e)
}

fn is_home(name: &str) -> bool {
    let n = name.strip_prefix('X').unwrap_or(name);
    n.strip_prefix("HOME")
        .is_some_and(|d| d.bytes().all(|b| b.is_ascii_digit()))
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

    fn indexed(&self, kind: &str, n: u32) -> Option<FrameRef> {
        (n != 0).then(|| {
            let name = format!("{kind}_DATA[{n}]");
            let decl = self.data_decls.get(&name).copied();
            FrameRef { name, decl }
        })
    }

    /// A control-block keyword: keeps `$BASE`/`$TOOL` per branch. `true` when it was one.
    fn block(&mut self, word: &str, line: usize) -> bool {
        match word {
            "IF" | "SWITCH" | "FOR" | "WHILE" | "LOOP" | "REPEAT" => {
                self.blocks.push(Block {
                    line,
                    base_before: self.base.clone(),
                    tool_before: self.tool.clone(),
                    base_changed: false,
                    tool_changed: false,
                });
                true
            }
            "ELSE" | "CASE" | "DEFAULT" => {
                if let Some(b) = self.blocks.last_mut() {
                    // The next branch starts from the values before the block.
                    if self.base != b.base_before {
                        b.base_changed = true;
                    }
                    if self.tool != b.tool_before {
                        b.tool_changed = true;
                    }
                    self.base = b.base_before.clone();
                    self.tool = b.tool_before.clone();
                }
                true
            }
            "ENDIF" | "ENDSWITCH" | "ENDFOR" | "ENDWHILE" | "ENDLOOP" | "UNTIL" => {
                if let Some(b) = self.blocks.pop() {
                    if b.base_changed || self.base != b.base_before {
                        self.base_ambiguous = Some(format!(
                            "$BASE is set differently in the branches (or iterations) of the \
                             block at line {}: which frame this motion is in depends on \
                             control flow",
                            b.line
                        ));
                    }
                    if b.tool_changed || self.tool != b.tool_before {
                        self.tool_ambiguous = Some(format!(
                            "$TOOL is set differently in the branches (or iterations) of the \
                             block at line {}",
                            b.line
                        ));
                    }
                }
                true
            }
            _ => false,
        }
    }

    /// The issues of a motion from the frame and tool state.
    fn state_issues(&self) -> Vec<String> {
        let mut out = Vec::new();
        out.extend(self.base_ambiguous.iter().cloned());
        out.extend(self.tool_ambiguous.iter().cloned());
        if let Some(f) = &self.base
            && let Some(l) = self.data_conditional.get(&f.name)
        {
            out.push(format!(
                "{} is assigned inside a control block at line {l}: its value depends on \
                 control flow",
                f.name
            ));
        }
        out
    }

    /// `DECL [GLOBAL] TYPE NAME = {...}` or `TYPE NAME = {...}`; `Ok(false)` if not one.
    fn declaration(&mut self, c: &mut Cursor, fi: usize, line: usize) -> Result<bool> {
        let save = *c;
        let mut word = c.ident().map(str::to_ascii_uppercase);
        if word.as_deref() == Some("DECL") {
            word = c.ident().map(str::to_ascii_uppercase);
        }
        if word.as_deref() == Some("GLOBAL") {
            word = c.ident().map(str::to_ascii_uppercase);
        }
        let ty = match word.as_deref() {
            Some(t @ ("E6POS" | "POS" | "E6AXIS" | "AXIS" | "FRAME" | "FDAT")) => t.to_string(),
            _ => {
                *c = save;
                return Ok(false);
            }
        };
        let Some(name) = c.ident().map(str::to_ascii_uppercase) else {
            *c = save;
            return Ok(false);
        };
        if !c.eat(b'=') {
            // `DECL E6POS P1` without a value, or an array: set at run time.
            if c.peek() == Some(b'[') {
                self.not_understood(fi, line);
            } else if ty != "FDAT" {
                self.decls.entry(name).or_insert(Decl::NoValue);
            }
            return Ok(true);
        }
        c.skip_ws();
        if c.peek() != Some(b'{') {
            self.not_understood(fi, line);
            return Ok(true);
        }
        let agg = aggregate(c, 0)?;
        let decl = match ty.as_str() {
            "E6POS" | "POS" => {
                cartesian(&agg, Some(name.clone()), fi, line).map(|t| Decl::Pose(Box::new(t)))
            }
            "E6AXIS" | "AXIS" => axis(&agg, Some(name.clone()), fi, line).map(Decl::Axis),
            "FRAME" => cartesian(&agg, Some(name.clone()), fi, line).map(|t| {
                self.program.frames.push(PoseDecl {
                    name: name.clone(),
                    pose: t.pose,
                    encoding: KRL_ENCODING,
                    fields: t.fields,
                    file: fi,
                    line,
                });
                Decl::Frame(self.program.frames.len() - 1)
            }),
            _ => Some(Decl::Fdat {
                tool: agg.int("TOOL_NO").map(|x| x.0),
                base: agg.int("BASE_NO").map(|x| x.0),
            }),
        };
        match decl {
            Some(d) => {
                self.decls.insert(name, d);
            }
            None => self.not_understood(fi, line),
        }
        Ok(true)
    }

    fn undeclared(&self, c: &Cursor, at: usize, name: &str) -> ProgramError {
        match &self.dat_missing {
            Some(dat) => ProgramError::MissingFile {
                at: c.file.location(at),
                reason: format!(
                    "'{name}' is not declared in the .src and its data list {dat} is missing"
                ),
            },
            None => ProgramError::Undeclared {
                at: c.file.location(at),
                kind: "target",
                name: name.to_string(),
                hint: String::new(),
            },
        }
    }

    /// A target: aggregate or name. `Ok(None)` = a shape not read.
    fn target(&mut self, c: &mut Cursor, fi: usize, line: usize) -> Result<Option<Target>> {
        c.skip_ws();
        if c.peek() == Some(b'{') {
            let agg = aggregate(c, 0)?;
            let is_axis =
                matches!(agg.kind.as_deref(), Some("AXIS" | "E6AXIS")) || agg.num("A1").is_some();
            return Ok(if is_axis {
                axis(&agg, None, fi, line).map(|j| Target::Joints(Box::new(j)))
            } else {
                cartesian(&agg, None, fi, line).map(|t| Target::Cartesian(Box::new(t)))
            });
        }
        let at = c.pos;
        let Some(name) = c.ident() else {
            return Ok(None);
        };
        let upper = name.to_ascii_uppercase();
        if upper.starts_with('$') {
            return Ok(Some(Target::Unknown(name.to_string())));
        }
        c.skip_ws();
        if c.peek() == Some(b'[') || c.peek() == Some(b':') {
            return Ok(None);
        }
        match self.decls.get(&upper) {
            Some(Decl::Pose(t)) => Ok(Some(Target::Cartesian(t.clone()))),
            Some(Decl::Axis(j)) => Ok(Some(Target::Joints(Box::new(j.clone())))),
            Some(Decl::NoValue) => Ok(Some(Target::Unknown(name.to_string()))),
            Some(_) => Ok(None),
            None if is_home(&upper) => Ok(Some(Target::Unknown(name.to_string()))),
            None => Err(self.undeclared(c, at, name)),
        }
    }

    fn frame_value(
        &mut self,
        c: &mut Cursor,
        fi: usize,
        line: usize,
        kind: &str,
    ) -> Result<Option<Option<FrameRef>>> {
        c.skip_ws();
        if c.peek() == Some(b'{') {
            let agg = aggregate(c, 0)?;
            let Some(t) = cartesian(&agg, None, fi, line) else {
                return Ok(None);
            };
            let decl = PoseDecl {
                name: format!("${kind}"),
                pose: t.pose,
                encoding: KRL_ENCODING,
                fields: t.fields,
                file: fi,
                line,
            };
            let list = if kind == "BASE" {
                &mut self.program.frames
            } else {
                &mut self.program.tools
            };
            list.push(decl);
            if kind == "BASE" {
                self.assigned.push(list.len() - 1);
            }
            return Ok(Some(Some(FrameRef {
                name: format!("${kind}"),
                decl: Some(list.len() - 1),
            })));
        }
        let at = c.pos;
        let Some(name) = c.ident().map(str::to_ascii_uppercase) else {
            return Ok(None);
        };
        if name == "$NULLFRAME" {
            return Ok(Some(None));
        }
        if name == format!("{kind}_DATA") && c.eat(b'[') {
            let n = c.number()?;
            c.expect(b']', "']'")?;
            if n.value < 0.0 || n.value.fract() != 0.0 || n.value > 1024.0 {
                return Err(ProgramError::Syntax {
                    at: c.file.location(n.span.byte_start()),
                    reason: format!("{kind}_DATA index must be a whole number"),
                });
            }
            return Ok(Some(self.indexed(kind, n.value as u32)));
        }
        match self.decls.get(&name) {
            Some(Decl::Frame(i)) if kind == "BASE" => Ok(Some(Some(FrameRef {
                name,
                decl: Some(*i),
            }))),
            Some(_) => Ok(None),
            None if kind == "TOOL" => {
                // A tool declared as FRAME in the .dat.
                Err(self.undeclared(c, at, &name))
            }
            None => Err(self.undeclared(c, at, &name)),
        }
    }

    /// Another module's data list: only its `DECL GLOBAL` declarations are visible here (the
    /// rest of it belongs to its own program and is passed over).
    fn globals(&mut self, fi: usize) -> Result<()> {
        let file = &self.files[fi];
        for line in 1..=file.line_count() {
            let (s, e) = code_range(file, line);
            if s >= e {
                continue;
            }
            let text = &file.bytes[s..e];
            let after_decl = if starts_with_word(text, "DECL") {
                text[4..].trim_ascii_start()
            } else {
                text
            };
            if starts_with_word(after_decl, "GLOBAL") {
                check_brackets(file, s, e)?;
                let mut c = Cursor::new(file, fi, s, e);
                if self.declaration(&mut c, fi, line)? && !c.at_end() {
                    return Err(c.error("unexpected text after the declaration"));
                }
            }
        }
        Ok(())
    }

    fn file(&mut self, fi: usize) -> Result<()> {
        let file = &self.files[fi];
        for line in 1..=file.line_count() {
            let (s, e) = code_range(file, line);
            if s < e {
                check_brackets(file, s, e)?;
                self.statement(fi, line, s, e)?;
            }
        }
        Ok(())
    }
}

/// Brackets `{}`, `[]`, `()` balance on a statement (outside strings).
fn check_brackets(file: &SourceFile, start: usize, end: usize) -> Result<()> {
    let mut stack: Vec<(u8, usize)> = Vec::new();
    let mut quote: Option<u8> = None;
    for i in start..end {
        let b = file.bytes[i];
        if let Some(q) = quote {
            if b == q {
                quote = None;
            }
            continue;
        }
        match b {
            b'"' | b'\'' => quote = Some(b),
            b'{' | b'[' | b'(' => stack.push((b, i)),
            b'}' | b']' | b')' => {
                let want = match b {
                    b'}' => b'{',
                    b']' => b'[',
                    _ => b'(',
                };
                if stack.pop().map(|x| x.0) != Some(want) {
                    return Err(ProgramError::Syntax {
                        at: file.location(i),
                        reason: format!("unbalanced bracket '{}'", b as char),
                    });
                }
            }
            _ => {}
        }
    }
    match stack.pop() {
        Some((b, i)) => Err(ProgramError::Syntax {
            at: file.location(i),
            reason: format!("unbalanced bracket '{}' is never closed", b as char),
        }),
        None => Ok(()),
    }
}

/// The `.dat` beside a `.src` (same stem, extension `dat` in any case), if it exists.
fn companion(main: &Path, want: &str) -> Option<PathBuf> {
    let stem = main.file_stem()?.to_str()?;
    let dir = main
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    for ext in [want.to_string(), want.to_ascii_uppercase()] {
        let p = dir.join(format!("{stem}.{ext}"));
        if p.is_file() {
            return Some(p);
        }
    }
    let entries = std::fs::read_dir(dir).ok()?;
    for e in entries.flatten().take(100_000) {
        let p = e.path();
        if p.file_stem()
            .and_then(|s| s.to_str())
            .is_some_and(|s| s.eq_ignore_ascii_case(stem))
            && p.extension()
                .and_then(|s| s.to_str())
                .is_some_and(|s| s.eq_ignore_ascii_case(want))
        {
            return Some(p);
        }
    }
    None
}

impl Dialect for Krl {
    fn notation_label(&self) -> (&'static str, &'static str) {
        (
            "KUKA (BASE_DATA frame)",
            "mm, deg (A about Z, B about Y, C about X)",
        )
    }

    fn name(&self) -> &'static str {
        "krl"
    }

    fn extensions(&self) -> &'static [&'static str] {
        &["src", "dat"]
    }

    fn detect(&self, text: &[u8]) -> bool {
        let head = &text[..text.len().min(1 << 20)];
        head.split(|b| *b == b'\n').take(200).any(|l| {
            let l = l.trim_ascii_start();
            starts_with_word(l, "DEF")
                || starts_with_word(l, "DEFDAT")
                || starts_with_word(l, "&ACCESS")
                || l.starts_with(b"&ACCESS")
        })
    }

    /// The `.src` first, then its `.dat` when there is one. Given a `.dat`, its `.src` is
    /// read first.
    fn load(&self, main: &Path) -> Result<Vec<SourceFile>> {
        let is_dat = main
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("dat"));
        if is_dat {
            let dat = read_file(main)?;
            return match companion(main, "src") {
                Some(src) => Ok(vec![read_file(&src)?, dat]),
                None => Ok(vec![dat]),
            };
        }
        let src = read_file(main)?;
        let mut out = vec![src];
        if let Some(dat) = companion(main, "dat") {
            out.push(read_file(&dat)?);
        }
        Ok(out)
    }

    /// Files: the `.src` (or a lone `.dat`) first, then its `.dat` (the file with the same
    /// stem, else the second file), then the data lists of other modules, whose `DECL GLOBAL`
    /// declarations the program may use (its own declarations take precedence). A single
    /// `.src` whose name ends in `.src` is taken to have no `.dat` beside it.
    fn parse(&self, files: Vec<SourceFile>) -> Result<Program> {
        let main_is_src = files
            .first()
            .is_some_and(|f| !f.name.to_ascii_lowercase().ends_with(".dat"));
        let stem = |n: &str| {
            let base = n.rsplit(['/', '\\']).next().unwrap_or(n);
            base.rsplit_once('.')
                .map_or(base, |x| x.0)
                .to_ascii_lowercase()
        };
        let own_dat = if files.len() < 2 {
            None
        } else {
            let main_stem = stem(&files[0].name);
            Some(
                (1..files.len())
                    .find(|&i| {
                        let n = files[i].name.to_ascii_lowercase();
                        n.ends_with(".dat") && stem(&n) == main_stem
                    })
                    .unwrap_or(1),
            )
        };
        let dat_missing = (files.len() == 1 && main_is_src).then(|| {
            let n = &files[0].name;
            let stem = n.rsplit_once('.').map(|x| x.0).unwrap_or(n);
            format!("{stem}.dat")
        });
        let mut p = Parser {
            files: &files,
            program: Program::new(DialectRef::new(&Krl), Vec::new()),
            decls: HashMap::new(),
            base: None,
            tool: None,
            vel_cp: None,
            dat_missing,
            blocks: Vec::new(),
            base_ambiguous: None,
            tool_ambiguous: None,
            data_decls: HashMap::new(),
            data_conditional: HashMap::new(),
            assigned: Vec::new(),
            target_assigned: HashMap::new(),
        };
        // Other modules' global declarations first, then the .dat, then the .src in order.
        for fi in 1..files.len() {
            if Some(fi) != own_dat {
                p.globals(fi)?;
            }
        }
        if let Some(fi) = own_dat {
            p.file(fi)?;
        }
        if let Some(main) = files.first() {
            // A motion is at least one line of the main file: room for that many at once (a
            // list grown by doubling is copied as it grows; `Program::shrink_to_fit` gives back
            // the rest).
            p.program
                .motions
                .reserve(main.line_count().min(crate::limits::MAX_MOTIONS));
            p.file(0)?;
        }
        // Targets assigned in the code: every motion to them.
        for m in &mut p.program.motions {
            let name = m.target_name().to_ascii_uppercase();
            if let Some((f, l)) = p.target_assigned.get(&name) {
                let file = files.get(*f).map_or("", |x| x.name.as_str());
                m.issues.push(format!(
                    "{name} (or a component of it) is assigned at {file}:{l}: the robot goes \
                     where that assignment says, which the correction of its declaration does \
                     not change"
                ));
            }
        }
        let mut program = p.program;
        program.files = files;
        program.not_understood.sort_by_key(|n| (n.file, n.line));
        program.not_understood.dedup();
        Ok(program)
    }

    fn notation(&self, pose: &Isometry3<f64>) -> String {
        let v = vector_from_pose(PoseConvention::KukaAbc, pose);
        format!(
            "{{X {:.3}, Y {:.3}, Z {:.3}, A {:.4}, B {:.4}, C {:.4}}}",
            v[0] * 1000.0,
            v[1] * 1000.0,
            v[2] * 1000.0,
            v[3].to_degrees(),
            v[4].to_degrees(),
            v[5].to_degrees()
        )
    }

    fn aliases(&self) -> &'static [&'static str] {
        &["kuka", "kuka-krl"]
    }

    fn export(
        &self,
        motions: &[crate::path::PathMotion],
        tool: Option<&Isometry3<f64>>,
        source: &str,
    ) -> Result<crate::export::Export> {
        crate::export::to_krl(motions, tool, source)
    }
}
