//! Motion instructions: their arguments, targets, frame, tool and speed.

use super::*;

/// An argument of an instruction: the main value's tokens and its `\Name[:=value]` options.
pub(super) struct Arg {
    pub(super) from: usize,
    pub(super) to: usize,
    pub(super) options: Vec<(String, usize, usize)>,
}

/// Splits `tokens[from..to]` into arguments at top-level commas; a group that starts with
/// `\` (`\Conc`, RoboDK's `,\WObj:=wobj`) adds options to the argument before it.
pub(super) fn split_args(
    ctx: &Ctx,
    from: usize,
    to: usize,
) -> (Vec<Arg>, Vec<(String, usize, usize)>) {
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
pub(super) struct MoveShape {
    pub(super) kind: MoveKind,
    /// `MoveAbsJ`: the target is a jointtarget.
    pub(super) absolute: bool,
    /// Absolute, triggered, search or process.
    pub(super) form: MotionForm,
    /// Index of the end point among the arguments (the via point is the one before).
    pub(super) to_at: usize,
    /// The tool is the last argument (instructions other than `Move*`).
    pub(super) tool_last: bool,
}

pub(super) fn move_shape(name: &str) -> Option<MoveShape> {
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
pub(super) fn is_unmodelled_motion(name: &str) -> bool {
    const PREFIXES: [&str; 15] = [
        "move", "trigg", "search", "arcl", "arcc", "capl", "capc", "pdisp", "eoffs", "spotl",
        "spotj", "paintl", "paintc", "displ", "dispc",
    ];
    let n = name.to_ascii_lowercase();
    PREFIXES.iter().any(|p| n.starts_with(p))
}

/// The outcome of reading a motion's target argument.
pub(super) enum Resolved {
    Target(Target),
    /// A declared target, by its lower-case name: its value is put into the motion when every
    /// motion is read ([`fill_declared_targets`]).
    Declared(String),
    /// A declared target (lower-case name) shifted by a constant offset (`Offs`, `RelTool`).
    Shifted(String, TargetOffset),
    /// Not a literal or a declared name: kept as text, listed.
    Unknown(String),
}

pub(super) fn resolve_target(
    ctx: &Ctx,
    arg: &Arg,
    absolute: bool,
    data: &HashMap<String, Data>,
    params: &HashMap<String, String>,
    line: usize,
) -> Result<Resolved> {
    let toks = ctx.tokens;
    let first = toks[arg.from];
    if arg.to - arg.from == 1 && first.kind == TokKind::Ident {
        return named_target(ctx, first, absolute, data, params);
    }
    if first.is_punct(b'[') {
        let mut pos = arg.from;
        let node = parse_node(ctx.src(), toks, &mut pos, arg.to, &ctx.file.name, 0)?;
        if pos == arg.to {
            let target = if absolute {
                jointtarget(ctx, &node, None, line)?.map(|j| Target::Joints(Box::new(j)))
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

/// A target argument that is one name `first`: a routine parameter, a declared target (by
/// its lower-case name) or one set at run time; an error for a name of another type or an
/// undeclared one.
fn named_target(
    ctx: &Ctx,
    first: Token,
    absolute: bool,
    data: &HashMap<String, Data>,
    params: &HashMap<String, String>,
) -> Result<Resolved> {
    let want = if absolute { "jointtarget" } else { "robtarget" };
    let name = ctx.tok_text(&first);
    if params.contains_key(&name.to_ascii_lowercase()) {
        // A routine parameter: whatever each call passes.
        return Ok(Resolved::Unknown(name.to_string()));
    }
    match data.get(&name.to_ascii_lowercase()) {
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
    }
}

/// Three constant numbers `dx, dy, dz` (mm) in `tokens[from..to]`, then only `\Rx:=n`-style
/// options of constants (for `RelTool`).
pub(super) fn shift_numbers(ctx: &Ctx, from: usize, to: usize) -> Option<[f64; 3]> {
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
pub(super) fn frame_ref(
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
pub(super) fn speed_of(ctx: &Ctx, arg: &Arg, data: &HashMap<String, Data>) -> Option<f64> {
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
pub(super) fn motion(
    ctx: &Ctx,
    s: usize,
    e: usize,
    shape: MoveShape,
    out: &mut Collected,
) -> Result<bool> {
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
    let (tool, wobj) = tool_and_wobj(ctx, &args, &leading, shape, &out.data);
    let speed_m_s = speed_of(ctx, &args[shape.to_at + 1], &out.data);
    let (frame_source, mut issues) = routine_issues(ctx, &args[shape.to_at], &wobj, out);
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
    note_target_parameter(out, motion, &m.target);
    for (key, via) in [(target_key, false), (via_key, true)] {
        if let Some(key) = key {
            out.pending.push(PendingTarget { motion, via, key });
        }
    }
    out.motions.push(m);
    Ok(true)
}

/// Records motion `motion` for the calls to resolve when its end point `target` is a
/// parameter of the routine being read.
fn note_target_parameter(out: &mut Collected, motion: usize, target: &Target) {
    if let Target::Unknown(text) = target
        && let Some(ty) = out.params.get(&text.to_ascii_lowercase())
    {
        out.target_params
            .insert(motion, (text.to_ascii_lowercase(), ty.clone()));
    }
}

/// The tool argument and the `\WObj` option of a motion instruction (`None` for `tool0`
/// and `wobj0` or no work object).
fn tool_and_wobj(
    ctx: &Ctx,
    args: &[Arg],
    leading: &[(String, usize, usize)],
    shape: MoveShape,
    data: &HashMap<String, Data>,
) -> (Option<FrameRef>, Option<FrameRef>) {
    let tool_arg = if shape.tool_last {
        &args[args.len() - 1]
    } else {
        &args[shape.to_at + 3]
    };
    let tool = frame_ref(ctx, tool_arg.from, tool_arg.to, "tool0", data);
    let wobj = args
        .iter()
        .flat_map(|a| a.options.iter())
        .chain(leading.iter())
        .find(|(n, _, _)| n == "wobj")
        .and_then(|(_, a, b)| frame_ref(ctx, *a, *b, "wobj0", data));
    (tool, wobj)
}

/// The frame source of a motion in work object `wobj` to the target argument `to`, and the
/// issues of the routine it is in: a work object or target that is a routine parameter, a
/// program displacement in force.
fn routine_issues(
    ctx: &Ctx,
    to: &Arg,
    wobj: &Option<FrameRef>,
    out: &Collected,
) -> (FrameSource, Vec<String>) {
    let mut issues = Vec::new();
    let mut frame_source = FrameSource::of(wobj);
    if let Some(w) = wobj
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
    if to.to - to.from == 1
        && let Some(ty) = out
            .params
            .get(&ctx.tok_text(&ctx.tokens[to.from]).to_ascii_lowercase())
    {
        issues.push(target_parameter_issue(
            ctx.tok_text(&ctx.tokens[to.from]),
            ty,
        ));
    }
    (frame_source, issues)
}

/// The reader's issue for a motion whose end point is the routine's parameter `name` of type
/// `ty`, until the calls resolve it ([`super::calls`]).
pub(super) fn target_parameter_issue(name: &str, ty: &str) -> String {
    format!(
        "the target '{name}' is a {ty} parameter of the routine: each call passes its own, and \
         the target per call is not resolved"
    )
}

/// A target, its offset and the declaration to fill it from, as a motion argument reads.
pub(super) type Resolving = (Target, Option<TargetOffset>, Option<String>);

/// A motion's target (or via point) to be filled from a declaration.
pub(super) struct PendingTarget {
    /// Index in [`Collected::motions`].
    pub(super) motion: usize,
    /// The via point, not the end point.
    pub(super) via: bool,
    /// Lower-case name of the `robtarget` or `jointtarget`.
    pub(super) key: String,
}

/// Puts each declared target into the motions that name it, once every motion is read: a
/// copy for each use but the last, which takes the declaration itself. A program whose
/// targets are each used once then holds every target once, not twice.
pub(super) fn fill_declared_targets(out: &mut Collected) {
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
            Some(Data::Joint(t)) => Target::Joints(Box::new(t)),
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

/// Where the instruction of a compact `IF cond instruction;` starts, `tokens[from..to]` being
/// what follows `IF`: the first identifier at bracket depth 0 that follows a complete operand
/// (a name, a number, a string, a closing bracket) and is not an operator word (`AND`, `OR`,
/// `XOR`, `NOT`, `DIV`, `MOD`). `None` when there is no such instruction.
pub(super) fn compact_if_body(ctx: &Ctx, from: usize, to: usize) -> Option<usize> {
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
pub(super) fn is_structural(word: &str) -> bool {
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
