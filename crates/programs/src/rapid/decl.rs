//! Data declarations: `robtarget`, `jointtarget`, `tooldata`, `wobjdata`, `speeddata`.

use super::*;

/// The RAPID data types this dialect reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum DataType {
    RobTarget,
    JointTarget,
    ToolData,
    WobjData,
    SpeedData,
}

impl DataType {
    pub(super) fn from_name(name: &str) -> Option<DataType> {
        match name.to_ascii_lowercase().as_str() {
            "robtarget" => Some(DataType::RobTarget),
            "jointtarget" => Some(DataType::JointTarget),
            "tooldata" => Some(DataType::ToolData),
            "wobjdata" => Some(DataType::WobjData),
            "speeddata" => Some(DataType::SpeedData),
            _ => None,
        }
    }

    pub(super) fn name(self) -> &'static str {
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
pub(super) enum Data {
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
    pub(super) fn type_name(&self) -> &'static str {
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

/// Reads a declaration statement `[LOCAL|TASK] CONST|PERS|VAR type name [{..}] [:= value];`.
/// Returns `false` when the statement is not a declaration.
pub(super) fn declaration(ctx: &Ctx, s: usize, e: usize, out: &mut Collected) -> Result<bool> {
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
    let d = Declared {
        ctx,
        ty,
        name,
        key,
        line,
    };
    let Some(node) = value else {
        // `VAR robtarget p;` (set at run time) or an array: nothing to read. An array is
        // listed; a plain runtime variable is listed only when a motion uses it.
        d.opaque(out, is_array);
        return Ok(true);
    };
    match ty {
        DataType::RobTarget => match robtarget(ctx, &node, Some(&d.name), line)? {
            Some(t) => {
                out.data.insert(d.key, Data::Rob(Box::new(t)));
            }
            None => d.opaque(out, true),
        },
        DataType::JointTarget => match jointtarget(ctx, &node, Some(&d.name), line)? {
            Some(t) => {
                out.data.insert(d.key, Data::Joint(t));
            }
            None => d.opaque(out, true),
        },
        DataType::ToolData => d.tooldata(&node, out)?,
        DataType::WobjData => d.wobjdata(&node, out)?,
        DataType::SpeedData => d.speeddata(&node, out),
    }
    Ok(true)
}

/// A declaration being read: its file, type, name (as written and in lower case) and line.
struct Declared<'c, 'a> {
    ctx: &'c Ctx<'a>,
    ty: DataType,
    name: String,
    key: String,
    line: usize,
}

impl Declared<'_, '_> {
    /// Records the name as declared with a value that is not read, listing the line when
    /// `why` (never for a `speeddata`).
    fn opaque(&self, out: &mut Collected, why: bool) {
        if why && self.ty != DataType::SpeedData {
            out.not_understood.push(self.ctx.not_understood(self.line));
        }
        out.data.insert(self.key.clone(), Data::Opaque(self.ty));
    }

    /// A `speeddata` value `[v_tcp,v_ori,v_leax,v_reax]`: its TCP speed, m/s.
    fn speeddata(self, node: &Node, out: &mut Collected) {
        let speed = match node {
            Node::List { items, .. } => match items.first() {
                Some(Node::Num(v)) => Some(v.value * 1e-3),
                _ => None,
            },
            _ => None,
        };
        match speed {
            Some(v) => {
                out.data.insert(self.key, Data::Speed(v));
            }
            None => self.opaque(out, false),
        }
    }

    /// A `tooldata` value `[robhold,[[x,y,z],[q1,q2,q3,q4]],[mass,..]]`: a robot-held tool is
    /// a tool declaration; a stationary one is listed.
    fn tooldata(self, node: &Node, out: &mut Collected) -> Result<()> {
        let (ctx, name, line) = (self.ctx, &self.name, self.line);
        let what = format!("tooldata {name} [robhold,[[x,y,z],[q1,q2,q3,q4]],[mass,..]]");
        let Some(items) = parts(ctx, node, 3, &|| what.clone())? else {
            self.opaque(out, true);
            return Ok(());
        };
        let Some(tframe) = parts(ctx, &items[1], 2, &|| {
            format!("the tframe of tooldata {name}")
        })?
        else {
            self.opaque(out, true);
            return Ok(());
        };
        let robhold = bool_node(ctx, &items[0]);
        match (
            robhold,
            pose_node(ctx, &tframe[0], &tframe[1], &|| format!("tooldata {name}"))?,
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
                out.data
                    .insert(self.key, Data::Tool(Some(out.tools.len() - 1)));
            }
            _ => {
                // A stationary tool (robhold FALSE) is a frame in the room, not on the
                // flange: not modelled.
                out.not_understood.push(ctx.not_understood(line));
                out.data.insert(self.key, Data::Tool(None));
            }
        }
        Ok(())
    }

    /// A `wobjdata` value `[robhold,ufprog,ufmec,uframe,oframe]`: a fixed work object with an
    /// identity object frame is a frame declaration (its user frame); any other is listed.
    fn wobjdata(self, node: &Node, out: &mut Collected) -> Result<()> {
        let (ctx, name, line) = (self.ctx, &self.name, self.line);
        let what = format!("wobjdata {name} [robhold,ufprog,ufmec,uframe,oframe]");
        let Some(items) = parts(ctx, node, 5, &|| what.clone())? else {
            self.opaque(out, true);
            return Ok(());
        };
        let uframe = parts(ctx, &items[3], 2, &|| {
            format!("the uframe of wobjdata {name}")
        })?;
        let oframe = parts(ctx, &items[4], 2, &|| {
            format!("the oframe of wobjdata {name}")
        })?;
        let (Some(uframe), Some(oframe)) = (uframe, oframe) else {
            self.opaque(out, true);
            return Ok(());
        };
        let u = pose_node(ctx, &uframe[0], &uframe[1], &|| {
            format!("the uframe of wobjdata {name}")
        })?;
        let o = pose_node(ctx, &oframe[0], &oframe[1], &|| {
            format!("the oframe of wobjdata {name}")
        })?;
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
                out.data
                    .insert(self.key, Data::Wobj(Some(out.frames.len() - 1)));
            }
            _ => {
                // A work object held by the robot, moved by a mechanical unit, or with an
                // object frame on top of its user frame is not modelled as one frame: its
                // motions use it by name, without a value.
                out.not_understood.push(ctx.not_understood(line));
                out.data.insert(self.key, Data::Wobj(None));
            }
        }
        Ok(())
    }
}
