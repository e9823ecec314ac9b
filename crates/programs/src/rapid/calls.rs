//! The procedure calls from `main`: execution order and work objects passed as parameters.

use super::*;

/// One step of a routine, in its order.
#[derive(Debug, Clone)]
pub(super) enum Event {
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
pub(super) struct CallGraph {
    /// Lower-case routine name -> its motions and calls in order.
    pub(super) events: HashMap<String, Vec<Event>>,
    /// Lower-case routine name -> its positional (non-optional) parameter names, lower case.
    pub(super) params: HashMap<String, Vec<String>>,
    /// Motions already assigned to a routine.
    pub(super) taken: usize,
}

impl CallGraph {
    /// The motions read since the last call belong to `routine`.
    pub(super) fn take_motions(&mut self, routine: &str, n_motions: usize) {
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
pub(super) fn positional_params(ctx: &Ctx, from: usize, to: usize) -> Vec<String> {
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

/// Follows the procedure calls from `main`: each motion reached gets its rank in execution
/// order, a work object that is a routine parameter is resolved through the chain of calls
/// (one frame when every call passes the same, else an issue naming each call), and calls
/// not followed (recursive, too deep) are listed.
pub(super) fn follow_calls(calls: &CallGraph, files: &[SourceFile], out: &mut Collected) {
    if !calls.events.contains_key("main") {
        return;
    }
    let mut w = Walk {
        calls,
        order: Vec::new(),
        seen: vec![false; out.motions.len()],
        passed: HashMap::new(),
        targets: HashMap::new(),
        stopped: Vec::new(),
        stack: Vec::new(),
        steps: 0,
    };
    w.walk(
        "main",
        &HashMap::new(),
        None,
        &out.motions,
        &out.target_params,
    );
    for (rank, &i) in w.order.iter().enumerate() {
        out.motions[i].execution = Some(rank);
    }
    for (i, passed) in w.passed {
        parameter_frame(i, &passed, files, out);
    }
    let mut targets: Vec<_> = w.targets.into_iter().collect();
    targets.sort_by_key(|(i, _)| *i);
    for (i, passed) in targets {
        parameter_target(i, &passed, files, out);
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

/// Steps of the call graph followed at most (a bound on the time for call chains that
/// branch out).
const MAX_STEPS: usize = 1_000_000;

/// A walk through the call graph from `main`.
struct Walk<'a> {
    calls: &'a CallGraph,
    /// The motions in the order first reached.
    order: Vec<usize>,
    seen: Vec<bool>,
    /// Per motion: the work object each call passes, and the call's place.
    passed: HashMap<usize, Vec<Passed>>,
    /// Per motion whose end point is a parameter: the target each call passes, and the
    /// call's place.
    targets: HashMap<usize, Vec<Passed>>,
    /// Calls not followed (recursive or too deep): file and line.
    stopped: Vec<(usize, usize)>,
    /// The routines being walked, outermost first.
    stack: Vec<String>,
    steps: usize,
}

impl Walk<'_> {
    /// Walks `routine`, called from `site` with its parameters bound to the names the
    /// callers pass (`None`: an expression).
    fn walk(
        &mut self,
        routine: &str,
        bindings: &HashMap<String, Option<String>>,
        site: Option<(usize, usize)>,
        motions: &[Motion],
        target_params: &HashMap<usize, (String, String)>,
    ) {
        let Some(events) = self.calls.events.get(routine) else {
            return;
        };
        self.stack.push(routine.to_string());
        for ev in events {
            self.steps += 1;
            if self.steps > MAX_STEPS {
                break;
            }
            match ev {
                Event::Motion(i) => {
                    self.motion(*i, bindings, site, motions);
                    if let (Some((name, _)), Some((file, line))) = (target_params.get(i), site) {
                        let passed = bindings.get(name).cloned().flatten();
                        self.targets
                            .entry(*i)
                            .or_default()
                            .push((passed, file, line));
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
                    if self.stack.contains(callee) || self.stack.len() >= MAX_CALL_DEPTH {
                        self.stopped.push((*file, *line));
                        continue;
                    }
                    let inner = self.bind(callee, args, bindings);
                    self.walk(callee, &inner, Some((*file, *line)), motions, target_params);
                }
            }
        }
        self.stack.pop();
    }

    /// Motion `i` reached: ranked if it is the first time, and the work object the call
    /// passes recorded when its frame is a parameter.
    fn motion(
        &mut self,
        i: usize,
        bindings: &HashMap<String, Option<String>>,
        site: Option<(usize, usize)>,
        motions: &[Motion],
    ) {
        if let Some(seen) = self.seen.get_mut(i)
            && !*seen
        {
            *seen = true;
            self.order.push(i);
        }
        let Some(m) = motions.get(i) else { return };
        if m.frame_source == FrameSource::Parameter
            && let Some(f) = &m.frame
            && let Some((file, line)) = site
        {
            let passed = bindings
                .get(&f.name.to_ascii_lowercase())
                .cloned()
                .flatten();
            self.passed.entry(i).or_default().push((passed, file, line));
        }
    }

    /// The parameters of `callee` bound to the arguments of a call, through the caller's own
    /// `bindings`.
    fn bind(
        &self,
        callee: &str,
        args: &[Option<String>],
        bindings: &HashMap<String, Option<String>>,
    ) -> HashMap<String, Option<String>> {
        let names = self.calls.params.get(callee).cloned().unwrap_or_default();
        names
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
            .collect()
    }
}

/// The frame of motion `i`, whose work object is a routine parameter, from what the calls
/// that reach it pass: the one work object when all pass the same; else an issue naming each
/// call and, when every call names its work object, the frame per call
/// ([`ParameterFrames`]).
fn parameter_frame(i: usize, passed: &[Passed], files: &[SourceFile], out: &mut Collected) {
    let Some(param) = out.motions[i].frame.as_ref().map(|f| f.name.clone()) else {
        return;
    };
    let names = distinct_names(passed);
    let calls = distinct_calls(passed);
    let sites = sites_text(&calls, files);
    out.motions[i]
        .issues
        .retain(|x| !x.starts_with(&format!("the work object '{param}' is a ")));
    if let [Some(name)] = names.as_slice() {
        let m = &mut out.motions[i];
        m.frame = passed_frame(name, &out.data);
        m.frame_source = FrameSource::of(&m.frame);
        return;
    }
    if names.iter().any(Option::is_none) {
        out.motions[i].issues.push(format!(
            "the work object '{param}' is a routine parameter and the calls pass different \
             frames or an expression ({sites}): one target cannot be right in each"
        ));
        return;
    }
    let issue = format!(
        "the work object '{param}' is a routine parameter and the calls pass different frames \
         ({sites}): one target cannot be right in each (frame mode corrects each call through \
         its own frame)"
    );
    let calls = calls
        .iter()
        .map(|(p, file, line)| CallFrame {
            frame: p.as_deref().and_then(|n| passed_frame(n, &out.data)),
            file: *file,
            line: *line,
        })
        .collect();
    out.motions[i].issues.push(issue.clone());
    out.parameter_frames.push(ParameterFrames {
        motion: i,
        calls,
        issue,
    });
}

/// What one call passes to a motion's parameter (the name, `None` for an expression) and the
/// call's file index and line.
type Passed = (Option<String>, usize, usize);

/// The names the calls pass, each once (compared without case, the first spelling kept).
fn distinct_names(passed: &[Passed]) -> Vec<Option<String>> {
    let mut names: Vec<Option<String>> = Vec::new();
    for (p, _, _) in passed {
        let key = p.as_ref().map(|n| n.to_ascii_lowercase());
        if !names
            .iter()
            .any(|n| n.as_ref().map(|x| x.to_ascii_lowercase()) == key)
        {
            names.push(p.clone());
        }
    }
    names
}

/// Each call once, in the order the walk made them.
fn distinct_calls(passed: &[Passed]) -> Vec<&Passed> {
    let mut calls: Vec<&Passed> = Vec::new();
    for c in passed {
        if !calls.iter().any(|d| (d.1, d.2) == (c.1, c.2)) {
            calls.push(c);
        }
    }
    calls
}

/// The calls as messages name them: `wA at m.mod:9, an expression at m.mod:10`.
fn sites_text(calls: &[&Passed], files: &[SourceFile]) -> String {
    calls
        .iter()
        .map(|(p, f, l)| {
            let file = files.get(*f).map_or("", |x| x.name.as_str());
            format!("{} at {file}:{l}", p.as_deref().unwrap_or("an expression"))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The end point of motion `i`, a target parameter of its routine, from what the calls that
/// reach it pass: the declared target when every call passes the same one (filled in with the
/// other declared targets, [`fill_declared_targets`]); else the issue names each call.
fn parameter_target(i: usize, passed: &[Passed], files: &[SourceFile], out: &mut Collected) {
    let Some((_, ty)) = out.target_params.get(&i).cloned() else {
        return;
    };
    let Some(m) = out.motions.get_mut(i) else {
        return;
    };
    let Target::Unknown(text) = &m.target else {
        return;
    };
    let issue = target_parameter_issue(text, &ty);
    let names: Vec<Option<String>> = distinct_names(passed)
        .into_iter()
        .map(|n| n.map(|n| n.to_ascii_lowercase()))
        .collect();
    let declared = |key: &str| match out.data.get(key) {
        Some(Data::Rob(_)) => ty == "robtarget",
        Some(Data::Joint(_)) => ty == "jointtarget",
        _ => false,
    };
    if let [Some(key)] = names.as_slice()
        && declared(key)
    {
        m.issues.retain(|x| *x != issue);
        out.pending.push(PendingTarget {
            motion: i,
            via: false,
            key: key.clone(),
        });
        return;
    }
    let sites = sites_text(&distinct_calls(passed), files);
    let why = if names.len() > 1 {
        "the calls pass different targets"
    } else {
        "the call passes no declared target of this module"
    };
    let text = text.clone();
    if let Some(x) = m.issues.iter_mut().find(|x| **x == issue) {
        *x = format!(
            "the target '{text}' is a {ty} parameter of the routine and {why} ({}): the \
             target per call is not resolved",
            sites
        );
    }
}

/// The frame a call passes by name: `None` for `wobj0` (the robot base frame), else the work
/// object with its declaration, if the program declares it.
fn passed_frame(name: &str, data: &HashMap<String, Data>) -> Option<FrameRef> {
    if name.eq_ignore_ascii_case("wobj0") {
        return None;
    }
    let decl = match data.get(&name.to_ascii_lowercase()) {
        Some(Data::Wobj(d)) => *d,
        _ => None,
    };
    Some(FrameRef {
        name: name.to_string(),
        decl,
    })
}

/// The parameters of a routine header `(PERS wobjdata w, robtarget p, \num n)` in
/// `tokens[from..to]`: lower-case name -> type name.
pub(super) fn routine_params(ctx: &Ctx, from: usize, to: usize) -> HashMap<String, String> {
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
