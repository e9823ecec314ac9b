//! Reading a `.JBI` job into the [`Program`] model (see the module docs of
//! [`crate::inform`] for the format and its sources).

use std::collections::HashMap;

use robocal_kinematics::pose::pose_from_vector;

use super::INFORM_ENCODING;
use crate::error::{Location, ProgramError, Result};
use crate::lex::Cursor;
use crate::model::{
    CartesianTarget, Configuration, FrameRef, FrameSource, Motion, MoveKind, NotUnderstood,
    NumberField, Program, SourceFile, Span, Target,
};

/// The coordinate system of the positions that follow a `///POSTYPE`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PosType {
    Pulse,
    Base,
    Robot,
    User,
    Tool,
    MTool,
}

impl PosType {
    fn from_word(word: &str) -> Option<PosType> {
        Some(match word {
            "PULSE" => PosType::Pulse,
            "BASE" => PosType::Base,
            "ROBOT" => PosType::Robot,
            "USER" => PosType::User,
            "TOOL" => PosType::Tool,
            "MTOOL" => PosType::MTool,
            _ => return None,
        })
    }

    fn word(self) -> &'static str {
        match self {
            PosType::Pulse => "PULSE",
            PosType::Base => "BASE",
            PosType::Robot => "ROBOT",
            PosType::User => "USER",
            PosType::Tool => "TOOL",
            PosType::MTool => "MTOOL",
        }
    }
}

/// Whether the positions that follow are pulses or Cartesian.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum DataKind {
    Pulse,
    Rectan,
}

/// The pseudo-instruction state of `//POS` while reading it.
#[derive(Debug, Default)]
struct PosState {
    tool: Option<u32>,
    user: Option<u32>,
    postype: Option<PosType>,
    kind: Option<DataKind>,
    /// The `///RCONF` values as printed, and where.
    rconf: Option<(String, Span)>,
    /// Number of base-axis positions from `///NPOS` (second count).
    base_axis_positions: u32,
}

/// A `C` position of `//POS`.
#[derive(Debug, Clone)]
enum Position {
    /// Encoder pulses: kept as printed.
    Pulse { line: usize, values: usize },
    /// A Cartesian target with its frame and tool.
    Cartesian {
        target: Box<CartesianTarget>,
        frame: Option<FrameRef>,
        tool: Option<FrameRef>,
    },
}

fn syntax_at(file: &SourceFile, byte: usize, reason: impl Into<String>) -> ProgramError {
    ProgramError::Syntax {
        at: file.location(byte.min(file.bytes.len())),
        reason: reason.into(),
    }
}

/// The line without leading and trailing blanks, and the byte offset where it starts.
fn trimmed(file: &SourceFile, line: usize) -> (usize, &[u8]) {
    let r = file.line_range(line);
    let bytes = &file.bytes[r.clone()];
    let lead = bytes.len() - bytes.trim_ascii_start().len();
    (r.start + lead, bytes.trim_ascii())
}

/// `Cnnnnn` (a robot-axis teaching position) at the start of `text`: its number and length.
fn c_name(text: &[u8]) -> Option<(u32, usize)> {
    if text.first() != Some(&b'C') {
        return None;
    }
    let digits = text[1..].iter().take_while(|c| c.is_ascii_digit()).count();
    if digits == 0 || digits > 6 {
        return None;
    }
    let n = std::str::from_utf8(&text[1..=digits]).ok()?.parse().ok()?;
    Some((n, 1 + digits))
}

/// A small unsigned number after a pseudo instruction (`///TOOL 3`).
fn small_number(file: &SourceFile, start: usize, text: &[u8], what: &str) -> Result<u32> {
    let s = std::str::from_utf8(text).unwrap_or("").trim();
    s.parse::<u32>().ok().filter(|n| *n <= 63).ok_or_else(|| {
        syntax_at(
            file,
            start,
            format!("{what}: expected a number 0..63, found `{s}`"),
        )
    })
}

/// The comma-separated numbers of `file[start..end]`.
fn numbers(file: &SourceFile, index: usize, start: usize, end: usize) -> Result<Vec<NumberField>> {
    let mut c = Cursor::new(file, index, start, end);
    let mut out = vec![c.number()?];
    while c.eat(b',') {
        out.push(c.number()?);
    }
    if !c.at_end() {
        return Err(c.error("expected `,` or the end of the line"));
    }
    Ok(out)
}

fn frame_ref(prefix: &str, n: u32) -> FrameRef {
    FrameRef {
        name: format!("{prefix}{n}"),
        decl: None,
    }
}

/// Reads one `//POS` line into `state` / `positions`.
fn pos_line(
    file: &SourceFile,
    index: usize,
    line: usize,
    state: &mut PosState,
    positions: &mut HashMap<u32, Position>,
) -> Result<()> {
    let (start, t) = trimmed(file, line);
    if t.is_empty() {
        return Ok(());
    }
    if t.starts_with(b"///") {
        return pseudo_instruction(file, index, start, t, state);
    }
    if let Some((n, len)) = c_name(t).filter(|(_, len)| t.get(*len) == Some(&b'=')) {
        let fields = numbers(file, index, start + len + 1, start + t.len())?;
        let at = At {
            file,
            index,
            line,
            start,
        };
        let position = position(at, n, fields, state)?;
        if positions.insert(n, position).is_some() {
            return Err(syntax_at(
                file,
                start,
                format!("C{n:05} is defined twice in //POS"),
            ));
        }
    } else if !is_other_position(t) {
        return Err(syntax_at(
            file,
            start,
            format!(
                "not a position or pseudo instruction of //POS: `{}`",
                String::from_utf8_lossy(t)
            ),
        ));
    }
    Ok(())
}

/// Reads a `//POS` pseudo instruction (`///TOOL 1`) into `state`; `t` is the line's text,
/// starting at byte `start`.
fn pseudo_instruction(
    file: &SourceFile,
    index: usize,
    start: usize,
    t: &[u8],
    state: &mut PosState,
) -> Result<()> {
    let after = |word: &[u8]| -> Option<(usize, &[u8])> {
        let rest = t.strip_prefix(word)?;
        (rest.is_empty() || rest[0].is_ascii_whitespace()).then_some((start + word.len(), rest))
    };
    if let Some((at, _)) = after(b"///NPOS") {
        let fields = numbers(file, index, at, start + t.len())?;
        state.base_axis_positions = fields.get(1).map_or(0, |f| f.value.max(0.0) as u32);
    } else if let Some((at, rest)) = after(b"///TOOL") {
        state.tool = Some(small_number(file, at, rest, "///TOOL")?);
    } else if let Some((at, rest)) = after(b"///USER") {
        state.user = Some(small_number(file, at, rest, "///USER")?);
    } else if let Some((at, rest)) = after(b"///POSTYPE") {
        let word = std::str::from_utf8(rest).unwrap_or("").trim();
        let postype = PosType::from_word(word).ok_or_else(|| {
            syntax_at(
                file,
                at,
                format!(
                    "///POSTYPE: unknown position type `{word}` \
                     (known: PULSE, BASE, ROBOT, USER, TOOL, MTOOL)"
                ),
            )
        })?;
        state.postype = Some(postype);
        if postype == PosType::Pulse {
            state.kind = Some(DataKind::Pulse);
        }
    } else if after(b"///PULSE").is_some() {
        state.kind = Some(DataKind::Pulse);
    } else if after(b"///RECTAN").is_some() {
        state.kind = Some(DataKind::Rectan);
    } else if let Some((at, _)) = after(b"///RCONF") {
        let fields = numbers(file, index, at, start + t.len())?;
        let (first, last) = (fields[0].span, fields[fields.len() - 1].span);
        let span = file.span(index, first.byte_start(), last.byte_end());
        let text =
            String::from_utf8_lossy(&file.bytes[span.byte_start()..span.byte_end()]).into_owned();
        state.rconf = Some((text, span));
    } else {
        let word = t.split(|c| c.is_ascii_whitespace()).next().unwrap_or(t);
        return Err(syntax_at(
            file,
            start,
            format!(
                "unknown pseudo instruction `{}` in //POS; nothing is guessed about the positions \
                 after it",
                String::from_utf8_lossy(word)
            ),
        ));
    }
    Ok(())
}

/// Base-axis, station-axis and position-variable data (`BC00000=`, `EC00000=`, `P0001=`,
/// `BP0001=`, `EX0001=`): passed through, never used by a modelled motion.
fn is_other_position(t: &[u8]) -> bool {
    ["BC", "EC", "BP", "EX", "P"].iter().any(|p| {
        t.strip_prefix(p.as_bytes()).is_some_and(|rest| {
            let d = rest.iter().take_while(|c| c.is_ascii_digit()).count();
            d > 0 && rest.get(d) == Some(&b'=')
        })
    })
}

/// Where a `C` line is: file, index, 1-based line and the byte where the line's text starts.
#[derive(Clone, Copy)]
struct At<'a> {
    file: &'a SourceFile,
    index: usize,
    line: usize,
    start: usize,
}

impl At<'_> {
    fn error(&self, reason: impl Into<String>) -> ProgramError {
        syntax_at(self.file, self.start, reason)
    }
}

fn position(at: At<'_>, n: u32, fields: Vec<NumberField>, state: &PosState) -> Result<Position> {
    let name = format!("C{n:05}");
    match state.kind {
        None => Err(at.error(format!(
            "{name} comes before ///PULSE or ///RECTAN: its kind of data is not stated"
        ))),
        Some(DataKind::Pulse) => Ok(Position::Pulse {
            line: at.line,
            values: fields.len(),
        }),
        Some(DataKind::Rectan) => cartesian(at, name, fields, state),
    }
}

/// The frame of a Cartesian position from its `///POSTYPE` (and `///USER`).
fn frame_of(at: At<'_>, name: &str, state: &PosState) -> Result<Option<FrameRef>> {
    let postype = state.postype.unwrap_or(PosType::Robot);
    match postype {
        PosType::Base if state.base_axis_positions > 0 => Err(at.error(format!(
            "{name} is in BASE coordinates of a job with base-axis positions: base coordinates \
             move with the base axis, which is not modelled"
        ))),
        PosType::Base | PosType::Robot => Ok(None),
        PosType::User => match state.user {
            Some(u) => Ok(Some(frame_ref("USER", u))),
            None => Err(at.error(format!(
                "{name} is in USER coordinates but no ///USER precedes it"
            ))),
        },
        PosType::Pulse | PosType::Tool | PosType::MTool => Err(at.error(format!(
            "{name}: Cartesian data in {} coordinates is not supported (only ROBOT, BASE and \
             USER)",
            postype.word()
        ))),
    }
}

fn cartesian(
    at: At<'_>,
    name: String,
    fields: Vec<NumberField>,
    state: &PosState,
) -> Result<Position> {
    let frame = frame_of(at, &name, state)?;
    if fields.len() != 6 {
        let re = if fields.len() == 7 {
            "; the seventh (Re) of a seven-axis arm is not supported"
        } else {
            ""
        };
        return Err(at.error(format!(
            "{name} has {} numbers; a Cartesian position has six (X, Y, Z in mm, Rx, Ry, Rz in \
             deg){re}",
            fields.len()
        )));
    }
    let si: Vec<f64> = fields
        .iter()
        .enumerate()
        .map(|(i, f)| {
            if i < 3 {
                f.value * 1e-3
            } else {
                f.value.to_radians()
            }
        })
        .collect();
    let pose = pose_from_vector(INFORM_ENCODING.convention, &si)
        .map_err(|e| at.error(format!("{name}: {e}")))?;
    let config = match &state.rconf {
        Some((text, span)) => Configuration::Stated {
            text: text.clone(),
            span: *span,
        },
        None => Configuration::None,
    };
    Ok(Position::Cartesian {
        target: Box::new(CartesianTarget {
            pose,
            config,
            encoding: INFORM_ENCODING,
            fields,
            name: Some(name),
            decl_line: at.line,
            decl_file: at.index,
        }),
        frame,
        tool: state.tool.map(|t| frame_ref("TOOL", t)),
    })
}

/// One motion instruction of `//INST`, before `MOVC` runs are assembled.
#[derive(Debug)]
struct MoveLine {
    word: &'static str,
    line: usize,
    /// The `C` position it moves to, and where its name is.
    c: Option<(u32, usize)>,
    fpt: bool,
    /// The line also moves a station axis (kept as printed, listed).
    station: bool,
}

const MOVES: [&str; 4] = ["MOVJ", "MOVL", "MOVC", "MOVS"];

/// Reads an `//INST` line: a modelled motion, or `None` (passed through; listed when it is a
/// motion that is not modelled).
fn inst_line(
    file: &SourceFile,
    index: usize,
    line: usize,
    not_understood: &mut Vec<NotUnderstood>,
) -> Result<Option<MoveLine>> {
    let (start, t) = trimmed(file, line);
    let mut words = t
        .split(|c| c.is_ascii_whitespace())
        .filter(|w| !w.is_empty());
    let Some(first) = words.next() else {
        return Ok(None);
    };
    let listed = |nu: &mut Vec<NotUnderstood>| {
        nu.push(NotUnderstood {
            file: index,
            line,
            text: String::from_utf8_lossy(t).into_owned(),
        })
    };
    let Some(word) = MOVES.iter().find(|w| w.as_bytes() == first) else {
        if first == b"IMOV" || first.starts_with(b"SMOV") || first.starts_with(b"+MOV") {
            listed(not_understood);
        }
        return Ok(None);
    };
    let rest: Vec<&[u8]> = words.collect();
    let axis_word = |prefixes: &[&str]| {
        rest.iter().copied().find(|w| {
            prefixes.iter().any(|p| {
                w.strip_prefix(p.as_bytes())
                    .is_some_and(|d| !d.is_empty() && d.iter().all(u8::is_ascii_digit))
            })
        })
    };
    if let Some(w) = axis_word(&["BC", "BP"]) {
        return Err(syntax_at(
            file,
            start,
            format!(
                "{word} with a base axis (`{}`) is not supported: the base axis carries the \
                 robot, so its targets cannot be corrected without the axis's kinematics",
                String::from_utf8_lossy(w)
            ),
        ));
    }
    // A station axis (`EC`, `EX`) moves the workpiece, not the robot: the robot's target is
    // read and corrected in its frame, the station's pulses are kept, and the line is listed.
    let station = axis_word(&["EC", "EX"]).is_some() || rest.iter().any(|w| w.starts_with(b"+MOV"));
    let c = rest
        .first()
        .and_then(|w| c_name(w).filter(|(_, len)| *len == w.len()))
        .map(|(n, _)| {
            let off = t
                .windows(rest[0].len())
                .position(|x| x == rest[0])
                .unwrap_or(0);
            (n, start + off)
        });
    let fpt = rest.iter().any(|w| *w == b"FPT");
    Ok(Some(MoveLine {
        word,
        line,
        c,
        fpt,
        station,
    }))
}

fn location(file: &SourceFile, line: usize) -> Location {
    Location {
        file: file.name.clone(),
        line,
        column: 1,
    }
}

/// The `//POS` positions of a job, with the number of motion lines left that name each: a
/// position is copied into each motion that names it but the last, which takes it.
struct Positions {
    by_number: HashMap<u32, Position>,
    uses_left: HashMap<u32, usize>,
}

impl Positions {
    /// The positions and the motion lines that will name them.
    fn new(by_number: HashMap<u32, Position>, lines: &[MoveLine]) -> Positions {
        let mut uses_left = HashMap::with_capacity(by_number.len());
        for (n, _) in lines.iter().filter_map(|l| l.c) {
            *uses_left.entry(n).or_insert(0usize) += 1;
        }
        Positions {
            by_number,
            uses_left,
        }
    }

    /// The position numbered `n` for a motion that names it: a copy, or the position itself
    /// when no later motion line names it.
    fn take(&mut self, n: u32) -> Option<Position> {
        let left = self.uses_left.get_mut(&n)?;
        *left = left.saturating_sub(1);
        if *left == 0 {
            self.by_number.remove(&n)
        } else {
            self.by_number.get(&n).cloned()
        }
    }
}

/// The target of a motion line: the position it names.
fn target_of(
    file: &SourceFile,
    m: &MoveLine,
    positions: &mut Positions,
) -> Result<(Target, Option<FrameRef>, Option<FrameRef>)> {
    let Some((n, at)) = m.c else {
        let (_, t) = trimmed(file, m.line);
        let text = String::from_utf8_lossy(t).into_owned();
        return Ok((
            Target::Unknown(format!(
                "{text} (a position variable or the controller's current position, not in the job)"
            )),
            None,
            None,
        ));
    };
    match positions.take(n) {
        None => Err(ProgramError::Undeclared {
            at: file.location(at),
            kind: "target",
            name: format!("C{n:05}"),
            hint: "; //POS has no such position".into(),
        }),
        Some(Position::Pulse { line, values }) => Ok((
            Target::Unknown(format!(
                "C{n:05}: a pulse position ({values} axis values in encoder pulses, line {line}); \
                 joint angles need the robot's pulses per degree, which the job does not state"
            )),
            None,
            None,
        )),
        Some(Position::Cartesian {
            target,
            frame,
            tool,
        }) => Ok((Target::Cartesian(target), frame, tool)),
    }
}

/// A run of `MOVC` lines: exactly three (start, via, end) make a linear motion to the start
/// and the arc.
fn arc(
    file: &SourceFile,
    index: usize,
    run: &[MoveLine],
    positions: &mut Positions,
    not_understood: &mut Vec<NotUnderstood>,
) -> Result<[Motion; 2]> {
    let refuse = |line: usize, reason: String| ProgramError::Syntax {
        at: location(file, line),
        reason,
    };
    if let Some(f) = run.iter().find(|l| l.fpt) {
        return Err(refuse(
            f.line,
            "MOVC with FPT (arcs that share points) is not supported".into(),
        ));
    }
    let [a, b, c] = run else {
        return Err(refuse(
            run.first().map_or(1, |l| l.line),
            format!(
                "a run of {} MOVC lines; only single arcs of three (start, via, end) are \
                 supported",
                run.len()
            ),
        ));
    };
    let mut point = |l: &MoveLine| -> Result<(Target, Option<FrameRef>, Option<FrameRef>)> {
        let (t, frame, tool) = target_of(file, l, positions)?;
        if !matches!(t, Target::Cartesian(_)) {
            return Err(refuse(
                l.line,
                "an arc (MOVC) through a point that is not a Cartesian position is not supported"
                    .into(),
            ));
        }
        if l.station {
            let (_, text) = trimmed(file, l.line);
            not_understood.push(NotUnderstood {
                file: index,
                line: l.line,
                text: String::from_utf8_lossy(text).into_owned(),
            });
        }
        Ok((t, frame, tool))
    };
    let (start, f0, t0) = point(a)?;
    let (via, _, _) = point(b)?;
    let (end, f2, t2) = point(c)?;
    Ok([
        motion(MoveKind::Linear, start, None, f0, t0, index, a.line),
        motion(MoveKind::Circular, end, Some(via), f2, t2, index, c.line),
    ])
}

/// Turns the motion lines into motions; three consecutive `MOVC` lines make one arc.
fn assemble(
    file: &SourceFile,
    index: usize,
    lines: Vec<MoveLine>,
    positions: &mut Positions,
    not_understood: &mut Vec<NotUnderstood>,
) -> Result<Vec<Motion>> {
    // A motion is at least one motion line: room for all at once, not grown by doubling.
    let mut motions = Vec::with_capacity(lines.len());
    let mut i = 0;
    while i < lines.len() {
        let m = &lines[i];
        if m.word == "MOVC" {
            let run = lines[i..].iter().take_while(|l| l.word == "MOVC").count();
            motions.extend(arc(
                file,
                index,
                &lines[i..i + run],
                positions,
                not_understood,
            )?);
            i += run;
            continue;
        }
        let kind = if m.word == "MOVJ" {
            MoveKind::Joint
        } else {
            MoveKind::Linear
        };
        let (t, frame, tool) = target_of(file, m, positions)?;
        if matches!(t, Target::Unknown(_)) || m.word == "MOVS" || m.station {
            let (_, text) = trimmed(file, m.line);
            not_understood.push(NotUnderstood {
                file: index,
                line: m.line,
                text: String::from_utf8_lossy(text).into_owned(),
            });
        }
        crate::limits::check_motion_count(motions.len(), file, m.line)?;
        motions.push(motion(kind, t, None, frame, tool, index, m.line));
        i += 1;
    }
    Ok(motions)
}

fn motion(
    kind: MoveKind,
    target: Target,
    via: Option<Target>,
    frame: Option<FrameRef>,
    tool: Option<FrameRef>,
    file: usize,
    line: usize,
) -> Motion {
    let frame_source = FrameSource::of(&frame);
    Motion {
        via,
        frame,
        tool,
        frame_source,
        ..Motion::new(kind, target, file, line)
    }
}

/// The sections of a job: the first line of `//POS` and the line after its last, and the
/// line of `//INST` (other sections, such as `//ARGINFO`, are passed through).
struct Sections {
    pos: Option<(usize, usize)>,
    inst: usize,
}

fn sections(file: &SourceFile) -> Result<Sections> {
    let mut job = false;
    let mut pos: Option<(usize, usize)> = None;
    let mut pos_open = false;
    let mut inst = None;
    for l in 1..=file.line_count() {
        let (start, t) = trimmed(file, l);
        if t.is_empty() {
            continue;
        }
        if !job {
            if t != b"/JOB" {
                return Err(syntax_at(
                    file,
                    start,
                    "an INFORM job starts with /JOB: this is not a .JBI job file",
                ));
            }
            job = true;
        } else if t == b"//POS" && pos.is_none() && inst.is_none() {
            pos = Some((l, l + 1));
            pos_open = true;
        } else if t.starts_with(b"//") && !t.starts_with(b"///") && inst.is_none() {
            // Any other section header ends //POS.
            pos_open = false;
            if t == b"//INST" {
                inst = Some(l);
            }
        } else if pos_open && let Some((_, end)) = pos.as_mut() {
            *end = l + 1;
        }
    }
    if !job {
        return Err(syntax_at(
            file,
            0,
            "the file is empty: an INFORM job starts with /JOB",
        ));
    }
    let inst = inst.ok_or_else(|| syntax_at(file, 0, "the job has no //INST section"))?;
    Ok(Sections { pos, inst })
}

/// Parse the files of an INFORM program (one `.JBI` job per file).
///
/// # Errors
/// See the module docs of [`crate::inform`].
pub(crate) fn parse_inform(files: Vec<SourceFile>) -> Result<Program> {
    let mut motions = Vec::new();
    let mut not_understood = Vec::new();
    for (index, file) in files.iter().enumerate() {
        let s = sections(file)?;
        let mut state = PosState::default();
        let mut positions = HashMap::new();
        if let Some((p, end)) = s.pos {
            for l in p + 1..end {
                pos_line(file, index, l, &mut state, &mut positions)?;
            }
        }
        let mut lines = Vec::new();
        for l in s.inst + 1..=file.line_count() {
            let (_, t) = trimmed(file, l);
            if t == b"END" {
                break;
            }
            if let Some(m) = inst_line(file, index, l, &mut not_understood)? {
                lines.push(m);
            }
        }
        let mut positions = Positions::new(positions, &lines);
        let read = assemble(file, index, lines, &mut positions, &mut not_understood)?;
        if motions.is_empty() {
            motions = read;
        } else {
            motions.extend(read);
        }
    }
    not_understood.sort_by_key(|n| (n.file, n.line));
    let mut program = Program::new(crate::DialectRef::new(&super::Inform), files);
    program.motions = motions;
    program.not_understood = not_understood;
    Ok(program)
}
