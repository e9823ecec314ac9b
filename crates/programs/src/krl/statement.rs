//! The statements of a KRL program: motions, relative motions and the assignments that set
//! frames, tools, targets and speeds.

use super::aggregate::{aggregate, cartesian, relative_increment};
use super::{Decl, Parser};
use crate::error::Result;
use crate::lex::Cursor;
use crate::model::{FrameRef, FrameSource, Motion, MotionForm, MoveKind, PoseDecl, Target};

/// The kind and form of a motion keyword (`PTP`, `LIN`, `CIRC` and the spline forms
/// `SPTP`, `SLIN`/`SPL`, `SCIRC`); `None` for any other word.
fn motion_word(word: &str) -> Option<(MoveKind, MotionForm)> {
    let (kind, spline) = match word {
        "PTP" => (MoveKind::Joint, false),
        "LIN" => (MoveKind::Linear, false),
        "CIRC" => (MoveKind::Circular, false),
        "SPTP" => (MoveKind::Joint, true),
        "SLIN" | "SPL" => (MoveKind::Linear, true),
        "SCIRC" => (MoveKind::Circular, true),
        _ => return None,
    };
    let form = if spline {
        MotionForm::Spline
    } else {
        MotionForm::Absolute
    };
    Some((kind, form))
}

/// The kind of a relative motion keyword (`PTP_REL`, `LIN_REL`, `CIRC_REL` and the spline
/// forms); `None` for any other word.
fn relative_word(word: &str) -> Option<MoveKind> {
    match word {
        "PTP_REL" | "SPTP_REL" => Some(MoveKind::Joint),
        "LIN_REL" | "SLIN_REL" => Some(MoveKind::Linear),
        "CIRC_REL" | "SCIRC_REL" => Some(MoveKind::Circular),
        _ => None,
    }
}

impl<'a> Parser<'a> {
    /// One statement (the code part of a line, `start..end`): a declaration, a control-block
    /// keyword, a motion or an assignment the reader follows; anything else passes.
    pub(super) fn statement(
        &mut self,
        fi: usize,
        line: usize,
        start: usize,
        end: usize,
    ) -> Result<()> {
        let file = &self.files[fi];
        let text = &file.bytes[start..end];
        if text.first() == Some(&b'&') {
            return Ok(());
        }
        let mut c = Cursor::new(file, fi, start, end);
        if self.declaration(&mut c, fi, line)? {
            if !c.at_end() {
                return Err(c.error("unexpected text after the declaration"));
            }
            return Ok(());
        }
        let word = c.ident().map(str::to_ascii_uppercase).unwrap_or_default();
        if self.block(&word, line) {
            return Ok(());
        }
        if let Some((kind, form)) = motion_word(&word) {
            return self.motion(&mut c, kind, form, fi, line, end);
        }
        if let Some(kind) = relative_word(&word) {
            return self.relative_motion(&mut c, kind, fi, line, end);
        }
        // `BASE_DATA[n] = {..}` / `TOOL_DATA[n] = {..}` in the code.
        if (word == "BASE_DATA" || word == "TOOL_DATA") && c.eat(b'[') {
            return self.data_assignment(&mut c, &word, fi, line);
        }
        if self.target_assignment(c, &word, fi, line) {
            return Ok(());
        }
        if word == "$BASE" || word == "$TOOL" {
            return self.frame_assignment(&mut c, &word, fi, line);
        }
        if word == "$VEL.CP" {
            if c.eat(b'=') {
                let n = c.number()?;
                self.vel_cp = Some(n.value);
            }
            return Ok(());
        }
        if word == "FDAT_ACT" && c.eat(b'=') {
            return self.fdat_act(&mut c, fi, line);
        }
        if word == "BAS" && c.eat(b'(') {
            return self.bas(&mut c);
        }
        Ok(())
    }

    /// A motion of `kind` (the cursor after its keyword): its via point (circular) and
    /// target, its frame and tool from the state, added to the program; a target not read is
    /// an [`Parser::unread_motion`].
    fn motion(
        &mut self,
        c: &mut Cursor,
        kind: MoveKind,
        form: MotionForm,
        fi: usize,
        line: usize,
        end: usize,
    ) -> Result<()> {
        let mut via = None;
        let arg_start = c.pos;
        if kind == MoveKind::Circular {
            match self.target(c, fi, line)? {
                Some(t) => via = Some(t),
                None => {
                    return self.unread_motion(kind, form, fi, line, arg_start, end);
                }
            }
            if !c.eat(b',') {
                return Err(
                    c.error("CIRC needs an auxiliary point and an end point separated by ','")
                );
            }
        }
        let Some(target) = self.target(c, fi, line)? else {
            return self.unread_motion(kind, form, fi, line, arg_start, end);
        };
        if matches!(target, Target::Unknown(_)) {
            self.not_understood(fi, line);
        }
        // The rest: `C_PTP`, `C_DIS`, `, CA 90`, ... is left as it is.
        let frame = if matches!(target, Target::Cartesian(_)) {
            self.base.clone()
        } else {
            None
        };
        let frame_source = match &frame {
            Some(FrameRef { decl: Some(d), .. }) if self.assigned.contains(d) => {
                FrameSource::Assigned
            }
            f => FrameSource::of(f),
        };
        let issues = if matches!(target, Target::Cartesian(_)) {
            self.state_issues()
        } else {
            Vec::new()
        };
        if !issues.is_empty() {
            self.not_understood(fi, line);
        }
        let mut m = Motion::new(kind, target, fi, line);
        m.via = via;
        m.frame = frame;
        m.tool = self.tool.clone();
        m.speed_m_s = if kind == MoveKind::Joint {
            None
        } else {
            self.vel_cp
        };
        m.form = form;
        m.frame_source = frame_source;
        m.issues = issues;
        crate::limits::check_motion_count(self.program.motions.len(), &self.files[fi], line)?;
        self.program.motions.push(m);
        Ok(())
    }

    /// A relative motion `LIN_REL`/`PTP_REL` (the cursor after its keyword): a Cartesian
    /// increment read is a [`MotionForm::Relative`] motion with it; anything else (and every
    /// `CIRC_REL`) an [`Parser::unread_motion`].
    fn relative_motion(
        &mut self,
        c: &mut Cursor,
        kind: MoveKind,
        fi: usize,
        line: usize,
        end: usize,
    ) -> Result<()> {
        let arg_start = c.pos;
        if kind != MoveKind::Circular
            && let Some(increment) = relative_increment(c)?
        {
            let text = String::from_utf8_lossy(&self.files[fi].bytes[arg_start..end])
                .trim()
                .to_string();
            let mut m = Motion::new(kind, Target::Unknown(text), fi, line);
            m.frame = self.base.clone();
            m.frame_source = FrameSource::of(&m.frame);
            m.tool = self.tool.clone();
            m.form = MotionForm::Relative;
            m.increment = Some(Box::new(increment));
            crate::limits::check_motion_count(self.program.motions.len(), &self.files[fi], line)?;
            self.program.motions.push(m);
            return Ok(());
        }
        self.unread_motion(kind, MotionForm::Relative, fi, line, arg_start, end)
    }

    /// `BASE_DATA[n] = {..}` / `TOOL_DATA[n] = {..}` (`word` is `BASE_DATA` or `TOOL_DATA`,
    /// the cursor after its `[`): a constant assigned outside any control block is the frame's
    /// (or tool's) declaration; one assigned in a block, or not a constant, makes its value
    /// depend on the run.
    fn data_assignment(
        &mut self,
        c: &mut Cursor,
        word: &str,
        fi: usize,
        line: usize,
    ) -> Result<()> {
        let kind = &word[..4];
        let n = c.number()?;
        c.expect(b']', "']'")?;
        let name = format!("{word}[{}]", n.value);
        if c.eat(b'=') {
            let conditional = !self.blocks.is_empty();
            c.skip_ws();
            let mut read = false;
            if !conditional && c.peek() == Some(b'{') {
                let agg = aggregate(c, 0)?;
                if let Some(t) = cartesian(&agg, None, fi, line)
                    && c.at_end()
                {
                    let decl = PoseDecl {
                        name: name.clone(),
                        pose: t.pose,
                        encoding: super::KRL_ENCODING,
                        fields: t.fields,
                        file: fi,
                        line,
                    };
                    if kind == "BASE" {
                        self.program.frames.push(decl);
                        let i = self.program.frames.len() - 1;
                        self.assigned.push(i);
                        self.data_decls.insert(name.clone(), i);
                    } else {
                        self.program.tools.push(decl);
                        self.data_decls
                            .insert(name.clone(), self.program.tools.len() - 1);
                    }
                    self.data_conditional.remove(&name);
                    read = true;
                }
            }
            if !read {
                // Conditional or not a constant: the value depends on the run.
                self.data_conditional.insert(name.clone(), line);
                self.data_decls.remove(&name);
                self.not_understood(fi, line);
            }
        } else {
            self.not_understood(fi, line);
        }
        Ok(())
    }

    /// An assignment to a declared target or one of its components (`XP1.X = 700`,
    /// `XP1 = XP2`; `c` after the statement's first word): the robot goes where the
    /// assignment says, so the target is marked as assigned and the line listed. `true` when
    /// the statement was one.
    fn target_assignment(&mut self, mut c: Cursor, word: &str, fi: usize, line: usize) -> bool {
        let root = word.split('.').next().unwrap_or("");
        if !root.is_empty()
            && matches!(
                self.decls.get(root),
                Some(Decl::Pose(_) | Decl::Axis(_) | Decl::NoValue)
            )
            && c.eat(b'=')
        {
            self.target_assigned
                .entry(root.to_string())
                .or_insert((fi, line));
            self.not_understood(fi, line);
            return true;
        }
        false
    }

    /// `$BASE = ..` / `$TOOL = ..` (`word` is `$BASE` or `$TOOL`): the frame (or tool) of
    /// the motions after it; a value not read makes it unknown from here on.
    fn frame_assignment(
        &mut self,
        c: &mut Cursor,
        word: &str,
        fi: usize,
        line: usize,
    ) -> Result<()> {
        let kind = &word[1..];
        if c.eat(b'=') {
            let top = self.blocks.is_empty();
            match self.frame_value(c, fi, line, kind)? {
                Some(f) if c.at_end() => {
                    if kind == "BASE" {
                        self.base = f;
                        if top {
                            self.base_ambiguous = None;
                        }
                    } else {
                        self.tool = f;
                        if top {
                            self.tool_ambiguous = None;
                        }
                    }
                }
                _ => {
                    self.not_understood(fi, line);
                    let why = Some(format!(
                        "{word} is assigned a value not read here at line {line}"
                    ));
                    if kind == "BASE" {
                        self.base_ambiguous = why;
                    } else {
                        self.tool_ambiguous = why;
                    }
                }
            }
        } else {
            self.not_understood(fi, line);
        }
        Ok(())
    }

    /// `FDAT_ACT = NAME` (the cursor after `=`): the inline form's `FDAT` sets the base and
    /// tool numbers.
    fn fdat_act(&mut self, c: &mut Cursor, fi: usize, line: usize) -> Result<()> {
        let at = c.pos;
        if let Some(n) = c.ident().map(str::to_ascii_uppercase) {
            match self.decls.get(&n) {
                Some(Decl::Fdat { tool, base }) => {
                    if let Some(b) = base {
                        self.base = self.indexed("BASE", *b);
                    }
                    if let Some(t) = tool {
                        self.tool = self.indexed("TOOL", *t);
                    }
                }
                _ if self.dat_missing.is_some() => return Err(self.undeclared(c, at, &n)),
                _ => self.not_understood(fi, line),
            }
        }
        Ok(())
    }

    /// `BAS(#BASE, n)` / `BAS(#TOOL, n)` (the cursor after `(`): selects `BASE_DATA[n]` or
    /// `TOOL_DATA[n]`.
    fn bas(&mut self, c: &mut Cursor) -> Result<()> {
        if let Some(what) = c.ident().map(str::to_ascii_uppercase)
            && (what == "#BASE" || what == "#TOOL")
            && c.eat(b',')
        {
            let n = c.number()?;
            if n.value >= 0.0 && n.value.fract() == 0.0 && n.value <= 1024.0 {
                if what == "#BASE" {
                    self.base = self.indexed("BASE", n.value as u32);
                } else {
                    self.tool = self.indexed("TOOL", n.value as u32);
                }
            }
        }
        Ok(())
    }

    /// A motion whose target is not read (`LIN_REL {X 10}`, `LIN XP1:{X 5}`, `LIN {Z 500}`,
    /// `PTP XP[3]`): listed, with its text as the target and the reason.
    fn unread_motion(
        &mut self,
        kind: MoveKind,
        form: MotionForm,
        fi: usize,
        line: usize,
        start: usize,
        end: usize,
    ) -> Result<()> {
        self.not_understood(fi, line);
        let text = String::from_utf8_lossy(&self.files[fi].bytes[start..end])
            .trim()
            .to_string();
        let reason = if form == MotionForm::Relative {
            "relative motion (_REL): the aggregate is an increment from where the robot is, not \
             a point in the frame"
                .to_string()
        } else if text.contains(':') {
            "geometric operator ':' in the target: the target is computed at run time".to_string()
        } else if text.starts_with('{') {
            "partial aggregate: the components not written are taken from the robot's position \
             at run time"
                .to_string()
        } else {
            "the target is not a form read here (an array element or an expression)".to_string()
        };
        let mut m = Motion::new(kind, Target::Unknown(text), fi, line);
        m.frame = self.base.clone();
        m.frame_source = FrameSource::of(&m.frame);
        m.tool = self.tool.clone();
        m.form = if form == MotionForm::Absolute {
            MotionForm::Offset
        } else {
            form
        };
        m.issues.push(reason);
        crate::limits::check_motion_count(self.program.motions.len(), &self.files[fi], line)?;
        self.program.motions.push(m);
        Ok(())
    }
}
