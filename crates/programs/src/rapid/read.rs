//! Reading a RAPID program: declarations first (they may follow the routines that use them),
//! then every other statement in order, with the routine, the blocks and the handler it is
//! in; then the procedure calls from `main` and the run-time assignments of work objects
//! and targets.

use super::*;

/// Parse the files of a RAPID program (see the module docs of [`super`]).
pub(super) fn parse_rapid(files: Vec<SourceFile>) -> Result<Program> {
    let (statements, routines, out) = first_reading(&files)?;
    let mut r = Reader {
        out,
        routines,
        routine: String::new(),
        blocks: Vec::new(),
        handler: None,
        moved_in_routine: false,
        wobj_assigned: HashMap::new(),
        wobj_runtime: HashMap::new(),
        target_runtime: HashMap::new(),
        calls: CallGraph::default(),
    };
    // A motion is a statement that is not a declaration: room for that many at once (a list
    // grown by doubling is copied as it grows; `Program::shrink_to_fit` gives back the rest).
    let instructions = statements.iter().flatten().filter(|s| !s.decl).count();
    r.out
        .motions
        .reserve(instructions.min(crate::limits::MAX_MOTIONS));
    let mut tokens: Vec<Token> = Vec::new();
    for (index, (file, stmts)) in files.iter().zip(&statements).enumerate() {
        for stmt in stmts {
            r.calls.take_motions(&r.routine, r.out.motions.len());
            if stmt.decl {
                continue;
            }
            tokens.clear();
            let mut lexer = Lexer::statement(file, stmt);
            while let Some(t) = lexer.next_token()? {
                tokens.push(t);
            }
            let ctx = Ctx {
                file,
                index,
                tokens: &tokens,
            };
            r.statement(&ctx)?;
        }
    }
    r.calls.take_motions(&r.routine, r.out.motions.len());
    // The calls first: a target parameter the calls resolve is filled with the others.
    follow_calls(&r.calls, &files, &mut r.out);
    fill_declared_targets(&mut r.out);
    r.flag_run_time_assignments(&files);
    let mut out = r.out;
    let mut program = Program::new(crate::DialectRef::new(&super::Rapid), files);
    program.motions = out.motions;
    program.frames = out.frames;
    program.tools = out.tools;
    out.not_understood.sort_by_key(|n| (n.file, n.line));
    out.not_understood.dedup();
    program.not_understood = out.not_understood;
    out.parameter_frames.sort_by_key(|p| p.motion);
    program.parameter_frames = out.parameter_frames;
    Ok(program)
}

/// The statements of each file.
type Statements = Vec<Vec<Stmt>>;

/// The first reading of every file: its statements, the routines the program defines (a
/// statement naming one is a call that may move) and the declarations. An error of a
/// declaration is reported only once every file is lexed and cut, as lexing errors come
/// first.
fn first_reading(files: &[SourceFile]) -> Result<(Statements, Vec<String>, Collected)> {
    let mut out = Collected::default();
    let mut statements: Statements = Vec::with_capacity(files.len());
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
    match decl_error {
        Some(e) => Err(e),
        None => Ok((statements, routines, out)),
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
    (h + 1 < end
        && ["PROC", "FUNC", "TRAP"]
            .iter()
            .any(|w| ident_is(src, &tokens[h], w)))
    .then(|| text(src, &tokens[h + 1]).to_ascii_lowercase())
}

/// The second reading of a program, statement by statement: what is read so far, the
/// routine being read and what is open in it, and what the program assigns at run time.
struct Reader {
    out: Collected,
    /// The routines the program defines (lower case).
    routines: Vec<String>,
    /// The routine being read (lower case).
    routine: String,
    /// The open blocks of the routine (IF/WHILE/FOR/TEST), each with the condition its body
    /// runs under.
    blocks: Vec<Option<String>>,
    /// The error, undo or backward handler being read.
    handler: Option<String>,
    /// Whether a motion or a call has run in the routine yet (for assignments of work
    /// objects).
    moved_in_routine: bool,
    /// Work objects whose `uframe` `main` assigns once, at its start, to the frame index.
    wobj_assigned: HashMap<String, usize>,
    /// Work objects assigned otherwise, to the first such assignment's file and line.
    wobj_runtime: HashMap<String, (usize, usize)>,
    /// Targets assigned (or a component of them), likewise.
    target_runtime: HashMap<String, (usize, usize)>,
    /// What each routine does, in its order: the motions it reads and the calls it makes.
    calls: CallGraph,
}

impl Reader {
    /// Reads one statement that is not a declaration (its tokens are all of `ctx.tokens`).
    fn statement(&mut self, ctx: &Ctx) -> Result<()> {
        let tokens = ctx.tokens;
        let e = tokens.len();
        let Some((s, compact)) = self.compact_if(ctx) else {
            return Ok(());
        };
        let head = &tokens[s];
        if head.kind != TokKind::Ident {
            self.out.not_understood.push(ctx.not_understood(head.line));
            return Ok(());
        }
        if self.routine_head(ctx, s) {
            return Ok(());
        }
        let word = ctx.tok_text(head);
        self.track_blocks(ctx, s, &word.to_ascii_uppercase());
        let depth = self.blocks.len() + usize::from(self.handler.is_some() || compact.is_some());
        let conditions: Vec<String> = self
            .handler
            .iter()
            .chain(self.blocks.iter().flatten())
            .chain(compact.iter())
            .cloned()
            .collect();
        self.out.condition = (!conditions.is_empty())
            .then(|| format!("runs only under {}", conditions.join(", inside ")));
        if is_structural(word)
            || ident_is(ctx.src(), head, "LOCAL")
            || ident_is(ctx.src(), head, "TASK")
        {
            return Ok(());
        }
        // A label `name:`.
        if e - s == 2 && tokens[s + 1].is_punct(b':') {
            return Ok(());
        }
        if let Some(shape) = move_shape(word)
            && tokens[e - 1].is_punct(b';')
            && motion(ctx, s, e, shape, &mut self.out)?
        {
            self.moved_in_routine = true;
            return Ok(());
        }
        let lower = word.to_ascii_lowercase();
        if self.displacement(ctx, s, &lower) || self.assignment(ctx, s, &lower, depth)? {
            return Ok(());
        }
        // A routine of the program named like a motion instruction (`MoveToHome`) is a call.
        if is_unmodelled_motion(word) && !self.routines.contains(&lower) {
            return self.unmodelled_motion(ctx, s);
        }
        // A call of a program routine whose arguments are plain names is followed: the
        // motions it reaches carry what each call passes. Any other statement that names a
        // target, tool or work object is listed.
        let followed = self.call(ctx, s, &lower);
        if self.uses_geometry(ctx, s) && !followed {
            self.out.not_understood.push(ctx.not_understood(head.line));
        }
        Ok(())
    }

    /// A compact `IF cond instruction;` is read as its instruction, which runs only if `cond`
    /// holds: the token where the statement to read starts and, for a compact `IF`, its
    /// condition. `None` (the line listed) for a compact `IF` whose instruction is not found.
    fn compact_if(&mut self, ctx: &Ctx) -> Option<(usize, Option<String>)> {
        let tokens = ctx.tokens;
        let e = tokens.len();
        if !ident_is(ctx.src(), &tokens[0], "IF")
            || tokens.iter().any(|t| ident_is(ctx.src(), t, "THEN"))
        {
            return Some((0, None));
        }
        match compact_if_body(ctx, 1, e) {
            Some(body) => Some((
                body,
                Some(format!(
                    "IF {} (line {})",
                    ctx.range_text(1, body),
                    tokens[0].line
                )),
            )),
            None => {
                self.out
                    .not_understood
                    .push(ctx.not_understood(tokens[0].line));
                None
            }
        }
    }

    /// `[LOCAL] PROC name(params)` at token `s`: a new routine, its parameters recorded.
    /// Returns whether the statement is one.
    fn routine_head(&mut self, ctx: &Ctx, s: usize) -> bool {
        let tokens = ctx.tokens;
        let e = tokens.len();
        let mut h = s;
        while h < e
            && (ident_is(ctx.src(), &tokens[h], "LOCAL") || ident_is(ctx.src(), &tokens[h], "TASK"))
        {
            h += 1;
        }
        let first = tokens
            .get(h)
            .filter(|_| h < e)
            .map_or("", |t| ctx.tok_text(t));
        if !["PROC", "FUNC", "TRAP"]
            .iter()
            .any(|w| w.eq_ignore_ascii_case(first))
        {
            return false;
        }
        self.routine = tokens
            .get(h + 1)
            .filter(|_| h + 1 < e)
            .map_or(String::new(), |t| ctx.tok_text(t).to_ascii_lowercase());
        self.out.params = routine_params(ctx, h + 2, e);
        self.calls
            .params
            .insert(self.routine.clone(), positional_params(ctx, h + 2, e));
        self.out.displaced = None;
        self.blocks.clear();
        self.handler = None;
        self.moved_in_routine = false;
        true
    }

    /// Opens, changes or closes the block or handler a statement with the keyword `upper`
    /// (at token `s`) starts or ends, with the condition its body runs under.
    fn track_blocks(&mut self, ctx: &Ctx, s: usize, upper: &str) {
        let e = ctx.tokens.len();
        let line = ctx.tokens[s].line;
        // The text between the keyword and the statement's last token (`THEN`, `DO`, `:`).
        let between = || ctx.range_text(s + 1, e.saturating_sub(1));
        let blocks = &mut self.blocks;
        match upper {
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
                self.handler = Some(format!(
                    "the {} handler of routine {} (line {line}), run only when it is entered",
                    upper, self.routine
                ));
            }
            "ENDPROC" | "ENDFUNC" | "ENDTRAP" => {
                self.out.params.clear();
                self.out.displaced = None;
                blocks.clear();
                self.handler = None;
            }
            _ => {}
        }
    }

    /// Program displacement and external axis offsets (`PDispOn`, `EOffsSet`, ..) shift
    /// every motion after them; `PDispOff`/`EOffsOff` end that. Returns whether the
    /// instruction `lower` (at token `s`) is one of them.
    fn displacement(&mut self, ctx: &Ctx, s: usize, lower: &str) -> bool {
        let head = &ctx.tokens[s];
        if matches!(lower, "pdispon" | "pdispset" | "eoffson" | "eoffsset") {
            self.out.displaced = Some(format!(
                "{} at line {} displaces the motions after it at run time; the correction does \
                 not include the displacement",
                ctx.tok_text(head),
                head.line
            ));
            self.out.not_understood.push(ctx.not_understood(head.line));
            return true;
        }
        if matches!(lower, "pdispoff" | "eoffsoff") {
            self.out.displaced = None;
            return true;
        }
        false
    }

    /// An assignment `name[.component..] := value;` to a work object or a target declared
    /// in the program (`lower` is the name, `depth` the blocks and handlers it is inside):
    /// recorded, and the line listed unless it is a `uframe` that `main` assigns at its
    /// start. Returns whether the statement is one.
    fn assignment(&mut self, ctx: &Ctx, s: usize, lower: &str, depth: usize) -> Result<bool> {
        let tokens = ctx.tokens;
        let Some(a) = tokens[s..].iter().position(|t| t.kind == TokKind::Assign) else {
            return Ok(false);
        };
        if self.out.params.contains_key(lower) {
            return Ok(false);
        }
        let line = tokens[s].line;
        let at = (ctx.index, line);
        match self.out.data.get(lower) {
            Some(Data::Wobj(d)) => {
                let lvalue: Vec<String> = tokens[s..s + a]
                    .iter()
                    .map(|t| ctx.tok_text(t).to_ascii_lowercase())
                    .collect();
                let whole_uframe = lvalue.len() == 3 && lvalue[2] == "uframe";
                let read = whole_uframe
                    && d.is_some()
                    && depth == 0
                    && self.routine == "main"
                    && !self.moved_in_routine
                    && !self.wobj_assigned.contains_key(lower)
                    && !self.wobj_runtime.contains_key(lower)
                    && self.uframe_assignment(ctx, s, s + a + 1)?;
                if !read {
                    self.wobj_assigned.remove(lower);
                    self.wobj_runtime.entry(lower.to_string()).or_insert(at);
                    self.out.not_understood.push(ctx.not_understood(line));
                }
            }
            Some(Data::Opaque(DataType::WobjData)) => {
                self.wobj_runtime.entry(lower.to_string()).or_insert(at);
                self.out.not_understood.push(ctx.not_understood(line));
            }
            Some(Data::Rob(_) | Data::Joint(_)) => {
                self.target_runtime.entry(lower.to_string()).or_insert(at);
                self.out.not_understood.push(ctx.not_understood(line));
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// `wobj.uframe := [[x,y,z],[q1,q2,q3,q4]];` (the value from token `from`): the frame it
    /// assigns is recorded; `false` when the value is not such a constant.
    fn uframe_assignment(&mut self, ctx: &Ctx, s: usize, from: usize) -> Result<bool> {
        let e = ctx.tokens.len();
        let head = &ctx.tokens[s];
        let word = ctx.tok_text(head);
        let mut pos = from;
        let node = parse_node(ctx.src(), ctx.tokens, &mut pos, e - 1, &ctx.file.name, 0)?;
        if pos == e - 1
            && let Some(items) = parts(ctx, &node, 2, &|| "the uframe".into())?
            && let Some((pose, fields)) = pose_node(ctx, &items[0], &items[1], &|| {
                format!("the uframe of {word}")
            })?
        {
            self.out.frames.push(PoseDecl {
                name: word.to_string(),
                pose,
                encoding: RAPID_ENCODING,
                fields,
                file: ctx.index,
                line: head.line,
            });
            self.wobj_assigned
                .insert(word.to_ascii_lowercase(), self.out.frames.len() - 1);
            return Ok(true);
        }
        Ok(false)
    }

    /// Whether the statement from token `s` names a target, tool or work object of the
    /// program (it is then listed, when nothing else reads it).
    fn uses_geometry(&self, ctx: &Ctx, s: usize) -> bool {
        ctx.tokens[s..].iter().any(|t| {
            t.kind == TokKind::Ident
                && matches!(
                    self.out.data.get(&ctx.tok_text(t).to_ascii_lowercase()),
                    Some(
                        Data::Rob(_)
                            | Data::Joint(_)
                            | Data::Tool(_)
                            | Data::Wobj(_)
                            | Data::Opaque(_)
                    )
                )
        })
    }

    /// A motion instruction not read here (from token `s`): listed, and a motion whose target
    /// is its text, so that it has a verdict.
    fn unmodelled_motion(&mut self, ctx: &Ctx, s: usize) -> Result<()> {
        let e = ctx.tokens.len();
        let head = &ctx.tokens[s];
        let word = ctx.tok_text(head);
        let mut m = Motion::new(
            MoveKind::Linear,
            Target::Unknown(ctx.range_text(s, e.saturating_sub(1))),
            ctx.index,
            head.line,
        );
        let (args, leading) = split_args(ctx, s + 1, e.saturating_sub(1));
        m.frame = args
            .iter()
            .flat_map(|a| a.options.iter())
            .chain(leading.iter())
            .find(|(n, _, _)| n == "wobj")
            .and_then(|(_, a, b)| frame_ref(ctx, *a, *b, "wobj0", &self.out.data));
        m.frame_source = FrameSource::of(&m.frame);
        m.form = MotionForm::Process;
        m.issues
            .push(format!("the motion instruction {word} is not modelled"));
        m.condition = self.out.condition.clone();
        crate::limits::check_motion_count(self.out.motions.len(), ctx.file, head.line)?;
        self.out.motions.push(m);
        self.out.not_understood.push(ctx.not_understood(head.line));
        self.moved_in_routine = true;
        Ok(())
    }

    /// A call of another routine of the program (`lower`, at token `s`) may move the robot:
    /// recorded with its plain-name arguments. True when it is such a call and every argument
    /// is a plain name.
    fn call(&mut self, ctx: &Ctx, s: usize, lower: &str) -> bool {
        if !self.routines.iter().any(|r| r == lower) {
            return false;
        }
        let tokens = ctx.tokens;
        self.moved_in_routine = true;
        let (args, _) = split_args(ctx, s + 1, tokens.len().saturating_sub(1));
        let args: Vec<Option<String>> = args
            .iter()
            .map(|a| {
                (a.to - a.from == 1 && tokens[a.from].kind == TokKind::Ident)
                    .then(|| ctx.tok_text(&tokens[a.from]).to_string())
            })
            .collect();
        let plain = args.iter().all(Option::is_some);
        self.calls
            .events
            .entry(self.routine.clone())
            .or_default()
            .push(Event::Call {
                callee: lower.to_string(),
                args,
                file: ctx.index,
                line: tokens[s].line,
            });
        plain
    }

    /// Work objects assigned once, unconditionally, at the start of `main`: the motions in
    /// them use the assigned value. Motions in a work object assigned otherwise, or to a
    /// target assigned at run time, get an issue naming the assignment.
    fn flag_run_time_assignments(&mut self, files: &[SourceFile]) {
        let file_name = |f: usize| files.get(f).map_or("", |x| x.name.as_str()).to_string();
        for m in &mut self.out.motions {
            let Some(f) = &mut m.frame else { continue };
            let key = f.name.to_ascii_lowercase();
            if let Some(&d) = self.wobj_assigned.get(&key) {
                f.decl = Some(d);
                m.frame_source = FrameSource::Assigned;
            } else if let Some((fi, l)) = self.wobj_runtime.get(&key) {
                m.issues.push(format!(
                    "the work object {} is assigned at run time at {}:{l} (inside a block, after \
                     a motion or a call, or not a constant): its declared value is not the one \
                     every motion uses",
                    f.name,
                    file_name(*fi)
                ));
            }
        }
        // The same for the work object each call passes to a motion whose frame is a
        // routine parameter.
        for per_call in &mut self.out.parameter_frames {
            for c in &mut per_call.calls {
                let Some(f) = &mut c.frame else { continue };
                let key = f.name.to_ascii_lowercase();
                if let Some(&d) = self.wobj_assigned.get(&key) {
                    f.decl = Some(d);
                } else if let Some((fi, l)) = self.wobj_runtime.get(&key)
                    && let Some(m) = self.out.motions.get_mut(per_call.motion)
                {
                    m.issues.push(format!(
                        "the work object {} that the call at {}:{} passes is assigned at run \
                         time at {}:{l}: its declared value is not the one the motion uses",
                        f.name,
                        file_name(c.file),
                        c.line,
                        file_name(*fi)
                    ));
                }
            }
        }
        for m in &mut self.out.motions {
            for t in std::iter::once(&m.target).chain(m.via.iter()) {
                let name = match t {
                    Target::Cartesian(c) => c.name.clone(),
                    Target::Joints(j) => j.name.clone(),
                    Target::Unknown(_) => None,
                };
                if let Some(n) = name
                    && let Some((fi, l)) = self.target_runtime.get(&n.to_ascii_lowercase())
                {
                    m.issues.push(format!(
                        "{n} (or a component of it, such as {n}.trans.z) is assigned at {}:{l}: \
                         the robot goes where that assignment says, which the correction of its \
                         declaration does not change",
                        file_name(*fi)
                    ));
                }
            }
        }
    }
}
