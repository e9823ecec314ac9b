//! The `/MN` section: motion instructions, frame and tool selections.

use super::*;

/// A reference `P[n]`, `P[n:comment]` or `PR[n]` in a motion line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum PosRef {
    /// `P[n]`: a position of the `/POS` section.
    Local(u32),
    /// `PR[n]`: a position register, held by the controller, not in the file.
    Register(u32),
}

/// Reads a `P[..]`/`PR[..]` at `s[i..]` (after optional spaces); returns the reference, the
/// byte index (in `s`) where it starts, and the index after its `]`.
pub(super) fn read_pos_ref(s: &[u8], mut i: usize) -> Option<(PosRef, usize, usize)> {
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

/// TCP speed of a motion's speed word (`500mm/sec`, `240cm/min`, `20inch/min`), m/s.
pub(super) fn speed_of(rest: &str) -> Option<f64> {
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

pub(super) fn frame_name(uf: Option<u32>) -> Option<FrameRef> {
    match uf {
        None | Some(0) => None,
        Some(n) => Some(FrameRef {
            name: format!("UF{n}"),
            decl: None,
        }),
    }
}

pub(super) fn tool_name(ut: Option<u32>) -> Option<FrameRef> {
    ut.map(|n| FrameRef {
        name: format!("UT{n}"),
        decl: None,
    })
}

/// A `name=number` selection (`UFRAME_NUM=1`): `Some(Some(n))`, `Some(None)` when the value
/// is not a number (a register), `None` when the line is not that selection.
pub(super) fn selection(body: &str, word: &str) -> Option<Option<u32>> {
    let rest = body.strip_prefix(word)?.trim_start().strip_prefix('=')?;
    let value = rest.trim_end().trim_end_matches(';').trim();
    Some(value.parse::<u32>().ok())
}

pub(super) fn read_file(
    file: &SourceFile,
    index: usize,
    motions: &mut Vec<Motion>,
    not_understood: &mut Vec<NotUnderstood>,
) -> Result<()> {
    let n_lines = file.line_count();
    let (mn, pos, end) = section_lines(file);
    let Some(mn) = mn else {
        return Err(syntax(
            file,
            0,
            "no /MN section: this is not a Fanuc LS program",
        ));
    };
    let (positions, multi_group) = match pos {
        Some(p) => read_positions(file, index, p, end)?,
        None => (HashMap::new(), Vec::new()),
    };
    not_understood.extend(multi_group.iter().map(|&l| listed_line(file, index, l)));
    let mn_end = pos.or(end).unwrap_or(n_lines + 1);
    let mut reader = MnReader {
        file,
        index,
        positions,
        multi_group,
        pending: Vec::new(),
        uframe: Some(0),
        utool: None,
    };
    // A motion is at least one line of `/MN`: room for that many at once (a list grown by
    // doubling is copied as it grows; `Program::shrink_to_fit` gives back the rest).
    motions.reserve(mn_end.saturating_sub(mn).min(crate::limits::MAX_MOTIONS));
    for g in instructions(file, mn, mn_end) {
        reader.instruction(&g, motions, not_understood)?;
    }
    fill_positions(motions, reader.pending, reader.positions);
    Ok(())
}

/// The lines of the last `/MN`, `/POS` and `/END` section headers.
pub(super) fn section_lines(file: &SourceFile) -> (Option<usize>, Option<usize>, Option<usize>) {
    let mut mn = None;
    let mut pos = None;
    let mut end = None;
    for l in 1..=file.line_count() {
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
    (mn, pos, end)
}

/// Line `line` of `file` as a not-understood entry.
pub(super) fn listed_line(file: &SourceFile, index: usize, line: usize) -> NotUnderstood {
    NotUnderstood {
        file: index,
        line,
        text: String::from_utf8_lossy(file.line_bytes(line))
            .trim()
            .to_string(),
    }
}

/// The `/POS` section whose header is line `p` (up to the `/END` line `end`, or the end of the
/// file): the entries by number and the lines of entries with a second motion group.
pub(super) fn read_positions(
    file: &SourceFile,
    index: usize,
    p: usize,
    end: Option<usize>,
) -> Result<(HashMap<u32, PosEntry>, Vec<usize>)> {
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
    parse_positions(file, index, lexer)
}

/// One instruction of `/MN`: its physical lines, each as (line, body byte start, body byte
/// end); `n:` starts one, `:` continues it.
pub(super) type Instruction = Vec<(usize, usize, usize)>;

/// The instructions of the `/MN` lines after `mn` and before `mn_end`.
pub(super) fn instructions(file: &SourceFile, mn: usize, mn_end: usize) -> Vec<Instruction> {
    let mut instr: Instruction = Vec::new();
    let mut groups: Vec<Instruction> = Vec::new();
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
    groups
}

/// The `/MN` section of one file being read: its positions, the targets still to fill from
/// them, and the user frame and tool selected last.
pub(super) struct MnReader<'a> {
    pub(super) file: &'a SourceFile,
    pub(super) index: usize,
    pub(super) positions: HashMap<u32, PosEntry>,
    /// Lines of positions with a second motion group.
    pub(super) multi_group: Vec<usize>,
    pub(super) pending: Vec<PendingPos>,
    pub(super) uframe: Option<u32>,
    pub(super) utool: Option<u32>,
}

/// The points a motion instruction names, resolved (see [`MnReader::points`]).
pub(super) struct Points {
    /// The end point (a placeholder when it is a `/POS` position) and its position number.
    pub(super) target: Target,
    pub(super) target_pos: Option<u32>,
    /// The via point of a circular motion, likewise.
    pub(super) via: Option<Target>,
    pub(super) via_pos: Option<u32>,
    pub(super) frame: Option<FrameRef>,
    pub(super) tool: Option<FrameRef>,
    /// The references as printed, end point's first (the via point's first for `C`).
    pub(super) refs: Vec<PosRef>,
    /// The byte range after the last reference (speed and termination).
    pub(super) rest: std::ops::Range<usize>,
}

impl MnReader<'_> {
    /// Reads one instruction: a frame or tool selection, a motion, or a line passed through
    /// (listed when it uses positions).
    fn instruction(
        &mut self,
        g: &[(usize, usize, usize)],
        motions: &mut Vec<Motion>,
        not_understood: &mut Vec<NotUnderstood>,
    ) -> Result<()> {
        let (line, b0, e0) = g[0];
        let nu = |line: usize| listed_line(self.file, self.index, line);
        let body_bytes = &self.file.bytes[b0..e0];
        let body = String::from_utf8_lossy(body_bytes);
        let body = body.trim();
        if body.starts_with("//") || body.starts_with('!') {
            return Ok(());
        }
        for (word, slot) in [
            ("UFRAME_NUM", &mut self.uframe),
            ("UTOOL_NUM", &mut self.utool),
        ] {
            if let Some(sel) = selection(body, word) {
                *slot = sel;
                if sel.is_none() {
                    not_understood.push(nu(line));
                }
                return Ok(());
            }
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
            return Ok(());
        }
        // Byte offset of the motion letter in the file.
        let lead = body_bytes
            .iter()
            .take_while(|c| c.is_ascii_whitespace())
            .count();
        let Some(points) = self.points(g, b0 + lead, letter)? else {
            not_understood.push(nu(line));
            return Ok(());
        };
        self.motion(g, letter, points, motions, not_understood)
    }

    /// A reference `P[n]`/`PR[n]` read at byte `at`: the target (an empty placeholder for a
    /// `/POS` position, filled by [`fill_positions`]), the position's number, frame and tool.
    fn resolve(&self, r: PosRef, at: usize) -> Result<Resolved> {
        match r {
            PosRef::Local(n) => match self.positions.get(&n) {
                Some(p) => Ok((
                    Target::Unknown(String::new()),
                    Some(n),
                    frame_name(p.uf),
                    tool_name(p.ut),
                )),
                None => Err(ProgramError::Undeclared {
                    at: self.file.location(at),
                    kind: "target",
                    name: format!("P[{n}]"),
                    hint: "; the /POS section has no entry for it".into(),
                }),
            },
            PosRef::Register(n) => Ok((
                Target::Unknown(format!("PR[{n}]")),
                None,
                frame_name(self.uframe),
                tool_name(self.utool),
            )),
        }
    }

    /// The points of the motion instruction `g` whose letter is at byte `letter_at`; `None`
    /// when they cannot be read (the line is then listed).
    fn points(
        &self,
        g: &[(usize, usize, usize)],
        letter_at: usize,
        letter: Option<u8>,
    ) -> Result<Option<Points>> {
        let (_, _, e0) = g[0];
        let Some((first, first_at, first_end)) =
            read_pos_ref(&self.file.bytes[..e0], letter_at + 1)
        else {
            return Ok(None);
        };
        let (target, target_pos, frame, tool) = self.resolve(first, first_at)?;
        let mut p = Points {
            target,
            target_pos,
            via: None,
            via_pos: None,
            frame,
            tool,
            refs: vec![first],
            rest: first_end..e0,
        };
        if letter == Some(b'C') {
            // The end point is the first thing on the continuation line.
            let second = g
                .get(1)
                .and_then(|&(_, b, e)| read_pos_ref(&self.file.bytes[..e], b).map(|r| (r, e)));
            let Some(((second, second_at, second_end), e1)) = second else {
                return Ok(None);
            };
            let (t2, p2, f2, tl2) = self.resolve(second, second_at)?;
            p.refs.push(second);
            p.via = Some(std::mem::replace(&mut p.target, t2));
            p.via_pos = std::mem::replace(&mut p.target_pos, p2);
            p.frame = f2.or(p.frame);
            p.tool = tl2.or(p.tool);
            p.rest = second_end..e1;
        }
        Ok(Some(p))
    }

    /// Builds the motion of instruction `g` to `points`, with its form and issues, and lists
    /// its line when the motion is not fully understood.
    fn motion(
        &mut self,
        g: &[(usize, usize, usize)],
        letter: Option<u8>,
        points: Points,
        motions: &mut Vec<Motion>,
        not_understood: &mut Vec<NotUnderstood>,
    ) -> Result<()> {
        let (line, _, _) = g[0];
        let kind = match letter {
            Some(b'J') => MoveKind::Joint,
            Some(b'L') => MoveKind::Linear,
            _ => MoveKind::Circular,
        };
        let position = |n: u32| self.positions.get(&n).map(|p| &p.target);
        let target_ref = points
            .target_pos
            .and_then(position)
            .unwrap_or(&points.target);
        let via_ref = points.via_pos.and_then(position).or(points.via.as_ref());
        let words = instruction_words(self.file, g);
        let (form, issues, increment) =
            self.issues(&points.refs, letter, target_ref, via_ref, &words);
        let list = letter == Some(b'A')
            || matches!(points.refs[0], PosRef::Register(_))
            || matches!(target_ref, Target::Unknown(_))
            || !issues.is_empty();
        if list {
            not_understood.push(listed_line(self.file, self.index, line));
        }
        let speed_m_s = speed_of(&String::from_utf8_lossy(&self.file.bytes[points.rest]));
        crate::limits::check_motion_count(motions.len(), self.file, line)?;
        for (n, via) in [(points.target_pos, false), (points.via_pos, true)] {
            if let Some(number) = n {
                self.pending.push(PendingPos {
                    motion: motions.len(),
                    via,
                    number,
                });
            }
        }
        motions.push(Motion {
            kind,
            target: points.target,
            via: points.via,
            frame: points.frame.clone(),
            tool: points.tool,
            speed_m_s,
            file: self.index,
            line,
            form,
            frame_source: crate::model::FrameSource::of(&points.frame),
            offset: None,
            issues,
            condition: None,
            execution: None,
            increment: increment.map(Box::new),
        });
        Ok(())
    }

    /// The form, the issues and the increment of a motion with references `refs` to
    /// `target` (and `via`), the instruction's upper-case words being `words`.
    fn issues(
        &self,
        refs: &[PosRef],
        letter: Option<u8>,
        target: &Target,
        via: Option<&Target>,
        words: &[String],
    ) -> (MotionForm, Vec<String>, Option<Increment>) {
        let has = |w: &str| words.iter().any(|x| x == w);
        let mut form = MotionForm::Absolute;
        let mut issues = Vec::new();
        for r in refs {
            if let PosRef::Local(n) = r
                && let Some(p) = self.positions.get(n)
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
            increment = increment_of(target, letter);
            if increment.is_none() {
                issues.push(
                    "incremental motion (INC) that turns the tool or moves the joints: the \
                     position is an increment from where the robot is, not a point in the \
                     user frame, and is not corrected"
                        .into(),
                );
            }
        }
        if let Some(why) = offset_issue(&has) {
            form = MotionForm::Offset;
            issues.push(why.into());
        }
        if has("COORD") {
            issues.push(
                "coordinated motion (COORD): the user frame moves with the leader group, the \
                 correction assumes a fixed frame"
                    .into(),
            );
        }
        let decl_lines = [Some(target), via]
            .into_iter()
            .flatten()
            .filter_map(|t| match t {
                Target::Cartesian(c) => Some(c.decl_line),
                Target::Joints(j) => Some(j.decl_line),
                Target::Unknown(_) => None,
            })
            .collect::<Vec<_>>();
        if decl_lines.iter().any(|l| self.multi_group.contains(l)) {
            issues.push(
                "the position also drives a second motion group (a rail or positioner, kept as \
                 printed): the correction assumes that the robot base and the user frame do not \
                 move with it"
                    .into(),
            );
        }
        (form, issues, increment)
    }
}

/// The upper-case words (letters, digits, `_`) of every line of an instruction.
pub(super) fn instruction_words(file: &SourceFile, g: &[(usize, usize, usize)]) -> Vec<String> {
    let mut all_text = String::new();
    for &(_, b, e) in g {
        all_text.push_str(&String::from_utf8_lossy(&file.bytes[b..e]));
        all_text.push(' ');
    }
    all_text
        .to_ascii_uppercase()
        .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .filter(|w| !w.is_empty())
        .map(str::to_string)
        .collect()
}

/// The increment of an `INC` motion to `target`: a Cartesian increment along the user
/// frame's axes that does not turn the tool (corrected by turning it); `None` for anything
/// else (flagged).
pub(super) fn increment_of(target: &Target, letter: Option<u8>) -> Option<Increment> {
    match (target, letter) {
        (Target::Cartesian(t), Some(b'J' | b'L'))
            if t.fields.len() == 6 && t.fields[3..].iter().all(|f| f.value == 0.0) =>
        {
            Some(Increment {
                frame: IncrementFrame::Frame,
                translation: [Some(t.fields[0]), Some(t.fields[1]), Some(t.fields[2])],
                metres_per_unit: 1e-3,
                rotates: false,
            })
        }
        _ => None,
    }
}

/// Why a motion with `Tool_Offset`, `VOFFSET` or `Offset` (the first of them it has) is not
/// corrected; `None` without one.
pub(super) fn offset_issue(has: &dyn Fn(&str) -> bool) -> Option<&'static str> {
    if has("TOOL_OFFSET") {
        Some(
            "Tool_Offset: the target is shifted by a tool-frame offset the controller holds \
             (a register or the TOOL_OFFSET CONDITION); its value is not in the program",
        )
    } else if has("VOFFSET") {
        Some("VOFFSET: the target is shifted by a vision offset measured at run time")
    } else if has("OFFSET") {
        Some(
            "Offset: the target is shifted by a position register offset (in the user \
             frame's axes) that the correction does not turn; its value is not in the program",
        )
    } else {
        None
    }
}

/// A target and where it comes from, as a motion line names it: the target (an empty
/// placeholder for a `/POS` position), the position's number, its user frame and tool.
pub(super) type Resolved = (Target, Option<u32>, Option<FrameRef>, Option<FrameRef>);

/// A motion's target (or via point) to be filled from a `/POS` position.
pub(super) struct PendingPos {
    /// Index in the program's motions.
    pub(super) motion: usize,
    /// The via point, not the end point.
    pub(super) via: bool,
    /// The position number.
    pub(super) number: u32,
}

/// Puts each `/POS` position into the motions that name it, once the file is read: a copy
/// for each use but the last, which takes the position itself (a position used once is then
/// held once, not twice).
pub(super) fn fill_positions(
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
