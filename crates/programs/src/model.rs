//! The dialect-neutral model of a robot program.
//!
//! # Units and conventions
//!
//! - Every pose in the model is an `Isometry3<f64>` in **metres**; joint values are in
//!   **radians**. The numbers as the file prints them (mm, deg, quaternion, rotation vector)
//!   are kept beside, in [`NumberField`], with their [`Span`] and printed precision, so that a
//!   changed pose can be written back in place (see [`crate::rewrite`]).
//! - A Cartesian target is `frame_from_tcp`: the tool centre point in the frame the motion
//!   names ([`Motion::frame`]; `None` = the robot base / world frame of the controller).
//! - A frame declaration is `base_from_frame`; a tool declaration is `flange_from_tcp`.
//! - How the file's numbers map to the pose is stated per target by a [`PoseEncoding`]: a
//!   [`PoseConvention`] of `robocal_kinematics::pose` (KUKA `A,B,C` = `Rz(A) Ry(B) Rx(C)`, ABB
//!   quaternion `q1..q4` = `w,x,y,z`, UR rotation vector, Fanuc `W,P,R` = `Rz(R) Ry(P) Rx(W)`)
//!   plus the length and angle units.
//! - Lines are 1-based; columns are 1-based byte offsets in the line (files are handled as
//!   bytes, so Latin-1 comments and CRLF line endings are kept as they are).

use nalgebra::Isometry3;
use robocal_kinematics::pose::{AngleUnit, LengthUnit, PoseConvention};

use crate::error::Location;

/// Largest program file read (bytes); a larger one is an error, not a memory exhaustion.
pub const MAX_FILE_BYTES: usize = 256 * 1024 * 1024;

/// One file of a program, with its original bytes.
#[derive(Debug, Clone)]
pub struct SourceFile {
    /// The file name as given (the main file) or as found (a KRL `.dat` beside its `.src`).
    pub name: String,
    /// The bytes exactly as read.
    pub bytes: Vec<u8>,
    line_starts: Vec<usize>,
}

impl SourceFile {
    /// A file from its name and bytes.
    pub fn new(name: impl Into<String>, bytes: Vec<u8>) -> SourceFile {
        let mut line_starts = vec![0];
        for (i, b) in bytes.iter().enumerate() {
            if *b == b'\n' {
                line_starts.push(i + 1);
            }
        }
        SourceFile {
            name: name.into(),
            bytes,
            line_starts,
        }
    }

    /// Number of lines (a final line without newline counts).
    pub fn line_count(&self) -> usize {
        if self.bytes.ends_with(b"\n") {
            self.line_starts.len() - 1
        } else {
            self.line_starts.len()
        }
    }

    /// The byte range of 1-based line `line`, without its `\n` or `\r\n`.
    pub fn line_range(&self, line: usize) -> std::ops::Range<usize> {
        let start = self
            .line_starts
            .get(line.saturating_sub(1))
            .copied()
            .unwrap_or(self.bytes.len());
        let mut end = self
            .line_starts
            .get(line)
            .map(|s| s - 1)
            .unwrap_or(self.bytes.len());
        if end > start && self.bytes[end - 1] == b'\r' {
            end -= 1;
        }
        start..end
    }

    /// The bytes of 1-based line `line`, without its line ending.
    pub fn line_bytes(&self, line: usize) -> &[u8] {
        &self.bytes[self.line_range(line)]
    }

    /// 1-based line and column of a byte offset.
    pub fn line_col(&self, byte: usize) -> (usize, usize) {
        let idx = match self.line_starts.binary_search(&byte) {
            Ok(i) => i,
            Err(i) => i - 1,
        };
        (idx + 1, byte - self.line_starts[idx] + 1)
    }

    /// The [`Location`] of a byte offset, for error messages.
    pub fn location(&self, byte: usize) -> Location {
        let (line, column) = self.line_col(byte);
        Location {
            file: self.name.clone(),
            line,
            column,
        }
    }

    /// The [`Span`] of the byte range `start..end` (within one line) of file number `file`.
    pub fn span(&self, file: usize, start: usize, end: usize) -> Span {
        let (line, col_start) = self.line_col(start);
        Span::new(
            file,
            line,
            (col_start, col_start + (end - start)),
            (start, end),
        )
    }
}

/// Where a piece of text is: file index into [`Program::files`], 1-based line, 1-based
/// column range (end exclusive) and byte range (end exclusive) in the file.
///
/// Held in 32 bits each (24 bytes, where six `usize` took 48): a program has a span for every
/// number it prints, and no file is over [`MAX_FILE_BYTES`], so no offset, line or column
/// needs more.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub struct Span {
    file: u32,
    line: u32,
    col_start: u32,
    col_end: u32,
    byte_start: u32,
    byte_end: u32,
}

/// `v` in 32 bits; every value a [`Span`] holds is bounded by [`MAX_FILE_BYTES`] (or by the
/// number of files), so the saturation never happens for a file the readers accept.
fn narrow(v: usize) -> u32 {
    u32::try_from(v).unwrap_or(u32::MAX)
}

impl Span {
    /// A span of bytes `byte_start..byte_end` of file `file`, at 1-based `line` and columns
    /// `col_start..col_end`.
    pub fn new(
        file: usize,
        line: usize,
        (col_start, col_end): (usize, usize),
        (byte_start, byte_end): (usize, usize),
    ) -> Span {
        Span {
            file: narrow(file),
            line: narrow(line),
            col_start: narrow(col_start),
            col_end: narrow(col_end),
            byte_start: narrow(byte_start),
            byte_end: narrow(byte_end),
        }
    }

    /// Index into [`Program::files`].
    pub fn file(&self) -> usize {
        self.file as usize
    }

    /// 1-based line.
    pub fn line(&self) -> usize {
        self.line as usize
    }

    /// 1-based first column.
    pub fn col_start(&self) -> usize {
        self.col_start as usize
    }

    /// 1-based column after the last one.
    pub fn col_end(&self) -> usize {
        self.col_end as usize
    }

    /// Byte offset of the first byte in the file.
    pub fn byte_start(&self) -> usize {
        self.byte_start as usize
    }

    /// Byte offset after the last byte.
    pub fn byte_end(&self) -> usize {
        self.byte_end as usize
    }

    /// The bytes it covers, as a range of the file's bytes.
    pub fn bytes(&self) -> std::ops::Range<usize> {
        self.byte_start()..self.byte_end()
    }
}

/// A number as the file prints it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NumberField {
    /// Where it is.
    pub span: Span,
    /// Its value in the file's unit (mm, deg, m, rad, or unitless).
    pub value: f64,
    /// Digits printed after the decimal point (0 for `100` or `100.`).
    pub decimals: u16,
}

/// How a pose is printed in the file: which numbers, in which units.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PoseEncoding {
    /// The parameterisation (the numbers' order is the convention's).
    pub convention: PoseConvention,
    /// Unit of `x, y, z`.
    pub length: LengthUnit,
    /// Unit of the angles (ignored for quaternions).
    pub angle: AngleUnit,
}

impl PoseEncoding {
    /// How far a written number of kind `index` (0..3 position, 3.. rotation) may be from the
    /// corrected value, in the file's unit: 0.001 mm (1e-6 m) for a position, 0.001 deg
    /// (1.745e-5 rad) for an angle or rotation-vector component. A changed number keeps the
    /// decimals the program printed it with unless rounding to them loses more than this; then
    /// it gets as many more as needed ([`crate::rewrite::number_edit_within`]). A quaternion
    /// component has no tolerance here: it is written with at least
    /// [`PoseEncoding::min_decimals`] so that the written quaternion stays unit.
    pub fn tolerance(&self, index: usize) -> Option<f64> {
        if index < 3 {
            Some(match self.length {
                LengthUnit::Mm => 1e-3,
                LengthUnit::M => 1e-6,
            })
        } else if self.convention == PoseConvention::Quaternion {
            None
        } else {
            Some(match self.angle {
                AngleUnit::Deg => 1e-3,
                AngleUnit::Rad => 1e-3_f64.to_radians(),
            })
        }
    }

    /// Fewest decimals a changed number of kind `index` (0..3 position, 3.. rotation) is
    /// written with, so that a correction is not lost to rounding: 1 um, 1e-5 deg, 1e-7 rad,
    /// 1e-8 for a quaternion component. Only quaternion components are written with it (see
    /// [`PoseEncoding::tolerance`]).
    pub fn min_decimals(&self, index: usize) -> u16 {
        if index < 3 {
            match self.length {
                LengthUnit::Mm => 3,
                LengthUnit::M => 6,
            }
        } else if self.convention == PoseConvention::Quaternion {
            8
        } else {
            match self.angle {
                AngleUnit::Deg => 5,
                AngleUnit::Rad => 7,
            }
        }
    }
}

/// Controller configuration data carried by a Cartesian target.
#[derive(Debug, Clone, PartialEq)]
pub enum Configuration {
    /// None in the file (UR, or a KUKA target without `S`/`T`).
    None,
    /// KUKA `S` (status) and `T` (turn) bits.
    Kuka {
        /// Status `S` (bit 0 overhead area, bit 1 A3 side, bit 2 A5 <= 0).
        s: Option<u32>,
        /// Turn `T` (bit i set when axis i+1 is negative).
        t: Option<u32>,
        /// Where `S` is printed.
        s_span: Option<Span>,
        /// Where `T` is printed.
        t_span: Option<Span>,
    },
    /// ABB `confdata` `[cf1, cf4, cf6, cfx]`.
    Abb {
        /// The four values.
        cf: [i32; 4],
        /// Where each is printed.
        spans: [Span; 4],
    },
    /// Fanuc `CONFIG : 'N U T, 0, 0, 0'` string (without quotes).
    Fanuc {
        /// The string as printed.
        text: String,
        /// Where it is printed.
        span: Span,
    },
    /// Configuration data stated apart from the target and shared with others (Yaskawa
    /// `///RCONF`, which applies to every position after it): kept as printed; the dialect's
    /// [`crate::Dialect::recheck_configuration`] says whether the reached joints agree.
    Stated {
        /// The values as printed.
        text: String,
        /// Where they are printed.
        span: Span,
    },
}

/// A Cartesian target: TCP pose in the motion's frame, plus how it is printed.
#[derive(Debug, Clone, PartialEq)]
pub struct CartesianTarget {
    /// `frame_from_tcp`, metres.
    pub pose: Isometry3<f64>,
    /// Configuration data as printed.
    pub config: Configuration,
    /// How the numbers encode the pose.
    pub encoding: PoseEncoding,
    /// The numbers, in the convention's order (`convention.len()` of them).
    pub fields: Vec<NumberField>,
    /// The variable name when the target is declared by name (`p1`, `XP1`, `P[3]`).
    pub name: Option<String>,
    /// Where the target's numbers are (the declaration line for a named target).
    pub decl_line: usize,
    /// File index of `decl_line`.
    pub decl_file: usize,
}

/// A joint target: robot axis values, plus how they are printed.
#[derive(Debug, Clone, PartialEq)]
pub struct JointTarget {
    /// Robot axes, radians (external axes are not included).
    pub joints: Vec<f64>,
    /// Unit of the printed numbers.
    pub unit: AngleUnit,
    /// The printed numbers, one per robot axis.
    pub fields: Vec<NumberField>,
    /// The variable name when declared by name.
    pub name: Option<String>,
    /// Where the numbers are.
    pub decl_line: usize,
    /// File index of `decl_line`.
    pub decl_file: usize,
}

/// What a motion moves to.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// A TCP pose in a frame.
    Cartesian(Box<CartesianTarget>),
    /// Joint values. Boxed, as the Cartesian target is: inline, every motion would hold two
    /// joint targets' worth of bytes (its target and its via point) whatever its kind.
    Joints(Box<JointTarget>),
    /// Nothing the program states (`PTP $AXIS_ACT`, `movej(get_actual_joint_positions())`):
    /// the text as written.
    Unknown(String),
}

impl Target {
    /// The Cartesian target, if it is one.
    pub fn cartesian(&self) -> Option<&CartesianTarget> {
        match self {
            Target::Cartesian(c) => Some(c),
            _ => None,
        }
    }
}

/// The kind of a motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MoveKind {
    /// Interpolated in joint space (`PTP`, `movej`, `MoveJ`, `J`).
    Joint,
    /// Straight line (`LIN`, `movel`, `movep`, `MoveL`, `L`).
    Linear,
    /// Circular arc through a via point (`CIRC`, `movec`, `MoveC`, `C`).
    Circular,
}

impl MoveKind {
    /// `"joint"`, `"linear"` or `"circular"`.
    pub fn as_str(self) -> &'static str {
        match self {
            MoveKind::Joint => "joint",
            MoveKind::Linear => "linear",
            MoveKind::Circular => "circular",
        }
    }
}

/// What kind of target a motion states, beyond its interpolation ([`MoveKind`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionForm {
    /// An absolute target in the motion's frame (the ordinary case).
    #[default]
    Absolute,
    /// A target relative to where the robot is (KRL `LIN_REL`/`PTP_REL`, Fanuc `INC`).
    Relative,
    /// A target shifted by a register or function (RAPID `Offs`/`RelTool`, Fanuc `Offset`,
    /// `Tool_Offset`, `VOFFSET`).
    Offset,
    /// A motion with triggers on the way (RAPID `TriggL`/`TriggJ`/`TriggC`).
    Triggered,
    /// A search motion (RAPID `SearchL`/`SearchC`): where it stops is found at run time.
    Search,
    /// A process motion (RAPID `ArcL`/`ArcC`, `SpotL`, `PaintL`, ...).
    Process,
    /// A spline segment (KRL `SPL`/`SLIN`/`SCIRC`/`SPTP`, also inside `SPLINE ... ENDSPLINE`).
    Spline,
}

impl MotionForm {
    /// `absolute`, `relative`, `offset`, `triggered`, `search`, `process` or `spline`.
    pub fn as_str(self) -> &'static str {
        match self {
            MotionForm::Absolute => "absolute",
            MotionForm::Relative => "relative",
            MotionForm::Offset => "offset",
            MotionForm::Triggered => "triggered",
            MotionForm::Search => "search",
            MotionForm::Process => "process",
            MotionForm::Spline => "spline",
        }
    }
}

/// How a motion's frame was found.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum FrameSource {
    /// No frame: the robot base (world) frame of the controller.
    #[default]
    Base,
    /// A declaration in the program ([`Program::frames`]).
    Declared,
    /// An assignment executed before the motion on every path through the program (the
    /// declaration it overrides is not used); the assignment is in [`Program::frames`].
    Assigned,
    /// Named by the program, its value not in the program (controller tables, another
    /// module): the caller gives it.
    External,
    /// A routine parameter: the frame each call passes.
    Parameter,
}

impl FrameSource {
    /// The source of `frame` as read from a declaration: [`FrameSource::Base`] without a
    /// frame, [`FrameSource::Declared`] with a declaration, else [`FrameSource::External`].
    pub fn of(frame: &Option<FrameRef>) -> FrameSource {
        match frame {
            None => FrameSource::Base,
            Some(FrameRef { decl: Some(_), .. }) => FrameSource::Declared,
            Some(FrameRef { decl: None, .. }) => FrameSource::External,
        }
    }

    /// `base`, `declared`, `assigned`, `external` or `parameter`.
    pub fn as_str(&self) -> &'static str {
        match self {
            FrameSource::Base => "base",
            FrameSource::Declared => "declared",
            FrameSource::Assigned => "assigned",
            FrameSource::External => "external",
            FrameSource::Parameter => "parameter",
        }
    }
}

/// A constant shift of a motion's target that the program applies at run time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TargetOffset {
    /// Translation by `d` in the motion's frame, orientation kept (RAPID `Offs(p, dx, dy,
    /// dz)`): `frame_from_tcp = Translation(d) * p`. Metres.
    InFrame(nalgebra::Vector3<f64>),
    /// A displacement `d` in the target's own tool frame (RAPID `RelTool(p, ..)`):
    /// `frame_from_tcp = p * d`. A rigid correction of `p` (`M * p * d`) is exact for it
    /// whatever `d` is, so its value is not kept.
    InTool,
}

/// The axes an increment (KRL `LIN_REL`/`PTP_REL`, Fanuc `INC`) is expressed in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IncrementFrame {
    /// The motion's frame (KRL `#BASE`, the default; Fanuc's user frame): the robot moves by
    /// the increment along the frame's axes from where it is.
    Frame,
    /// The tool frame (KRL `#TOOL`): `frame_from_tcp = start * Translation(d)`.
    Tool,
}

/// A Cartesian increment from where the robot is, as the program prints it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Increment {
    /// The axes it is expressed in.
    pub frame: IncrementFrame,
    /// The printed translation components x, y, z (file unit); `None` for one the program does
    /// not print (zero).
    pub translation: [Option<NumberField>; 3],
    /// Metres per printed unit of [`Increment::translation`] (0.001 for mm).
    pub metres_per_unit: f64,
    /// Whether it also turns the tool (a printed non-zero orientation component).
    pub rotates: bool,
}

impl Increment {
    /// The translation, metres.
    pub fn vector(&self) -> nalgebra::Vector3<f64> {
        let c = |k: usize| self.translation[k].map_or(0.0, |f| f.value) * self.metres_per_unit;
        nalgebra::Vector3::new(c(0), c(1), c(2))
    }
}

/// Which frame or tool a motion uses: its name as `program show` prints it and, when the
/// program declares it, the declaration.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FrameRef {
    /// `$BASE`, `BASE_DATA[1]`, `UF1`, a RAPID wobjdata name, `reference`, ...
    pub name: String,
    /// Index into [`Program::frames`] (or [`Program::tools`]) when declared in the program.
    pub decl: Option<usize>,
}

/// The work object one call of a routine passes to a motion whose frame is a parameter of
/// that routine (RAPID `PROC work(PERS wobjdata wo)` called as `work wobjA;`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CallFrame {
    /// The work object the call passes (`None`: the robot base frame, `wobj0`).
    pub frame: Option<FrameRef>,
    /// File index of the call.
    pub file: usize,
    /// 1-based line of the call.
    pub line: usize,
}

/// A motion whose frame is a routine parameter that the calls reaching it set to different
/// work objects, each of them named: its frame per call. A targets-mode correction cannot be
/// right in every call (one program line, several frames); a frame-mode one can, since it
/// moves each frame and leaves the line as it is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParameterFrames {
    /// Index in [`Program::motions`].
    pub motion: usize,
    /// The calls in the order the program's entry routine makes them, each once; the first
    /// is the call the checked path follows.
    pub calls: Vec<CallFrame>,
    /// The reader's issue in the motion's [`Motion::issues`] that says so.
    pub issue: String,
}

/// One motion instruction.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// Joint, linear or circular.
    pub kind: MoveKind,
    /// The end point.
    pub target: Target,
    /// The via (auxiliary) point of a circular motion.
    pub via: Option<Target>,
    /// The frame the target is relative to (`None`: the robot base frame).
    pub frame: Option<FrameRef>,
    /// The tool (`None`: the flange, or whatever the controller has active).
    pub tool: Option<FrameRef>,
    /// Programmed TCP speed, m/s, when the program states one for this motion.
    pub speed_m_s: Option<f64>,
    /// File index of the motion instruction.
    pub file: usize,
    /// 1-based line of the motion instruction.
    pub line: usize,
    /// Absolute, relative, offset, triggered, search, process or spline.
    pub form: MotionForm,
    /// How [`Motion::frame`] was found.
    pub frame_source: FrameSource,
    /// A constant shift the program applies to [`Motion::target`] at run time (the target is
    /// then the unshifted base target).
    pub offset: Option<TargetOffset>,
    /// Why a correction of this motion's target (or frame) cannot be exact, as found by the
    /// reader (a frame assigned at run time, a component assignment to its target, an
    /// increment, a register offset, ...). Empty for a motion the model understands fully.
    pub issues: Vec<String>,
    /// When the motion runs only under a condition the program decides at run time (a RAPID
    /// `IF cond MoveL ..;`, a branch of `IF`/`TEST`, an `ERROR` handler): that condition and
    /// its line, as verdicts state it. `None` for a motion on the program's straight path.
    pub condition: Option<String>,
    /// Position in execution order: the rank of the first time the program's entry routine
    /// reaches this motion through its procedure calls (RAPID `main`). `None` when the dialect
    /// runs the file top to bottom, or for a motion the entry routine never reaches.
    pub execution: Option<usize>,
    /// A Cartesian increment the motion moves by from where the robot is (its form is then
    /// [`MotionForm::Relative`]), when the reader could read it. Boxed: few motions have one,
    /// and inline it would add about 230 bytes to every motion of a program.
    pub increment: Option<Box<Increment>>,
}

impl Motion {
    /// A motion of `kind` to `target` at `file:line`, absolute, without frame, tool, speed,
    /// via point or issues.
    pub fn new(kind: MoveKind, target: Target, file: usize, line: usize) -> Motion {
        Motion {
            kind,
            target,
            via: None,
            frame: None,
            tool: None,
            speed_m_s: None,
            file,
            line,
            form: MotionForm::Absolute,
            frame_source: FrameSource::Base,
            offset: None,
            issues: Vec::new(),
            condition: None,
            execution: None,
            increment: None,
        }
    }

    /// The kind as reports print it: `joint`, `linear` or `circular` for an absolute motion,
    /// else the form (`relative`, `offset`, `triggered`, `search`, `process`, `spline`).
    pub fn kind_label(&self) -> &'static str {
        match self.form {
            MotionForm::Absolute => self.kind.as_str(),
            other => other.as_str(),
        }
    }

    /// The target's name (`p10`, `XP1`, `P[3]`), else its text when the program does not
    /// state it, else `""` for an inline target.
    pub fn target_name(&self) -> String {
        match &self.target {
            Target::Cartesian(c) => c.name.clone().unwrap_or_default(),
            Target::Joints(j) => j.name.clone().unwrap_or_default(),
            Target::Unknown(text) => text.clone(),
        }
    }
}

/// A frame or tool declared in the program.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseDecl {
    /// The name motions refer to it by.
    pub name: String,
    /// `base_from_frame` (frames) or `flange_from_tcp` (tools), metres.
    pub pose: Isometry3<f64>,
    /// How it is printed.
    pub encoding: PoseEncoding,
    /// The printed numbers, in the convention's order.
    pub fields: Vec<NumberField>,
    /// File index.
    pub file: usize,
    /// 1-based line.
    pub line: usize,
}

/// A line the dialect did not understand; it is kept byte for byte and listed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NotUnderstood {
    /// File index.
    pub file: usize,
    /// 1-based line.
    pub line: usize,
    /// The line's text (lossy UTF-8 for display only).
    pub text: String,
}

/// A parsed program.
#[derive(Debug, Clone)]
pub struct Program {
    /// The dialect it was read with (prints as its name: `urscript`, `krl`, ...).
    pub dialect: crate::dialect::DialectRef,
    /// The files, main file first, with their original bytes.
    pub files: Vec<SourceFile>,
    /// Motion instructions in program order.
    pub motions: Vec<Motion>,
    /// Frame declarations (base_from_frame).
    pub frames: Vec<PoseDecl>,
    /// Tool declarations (flange_from_tcp).
    pub tools: Vec<PoseDecl>,
    /// Lines passed through without being understood.
    pub not_understood: Vec<NotUnderstood>,
    /// The motions whose frame each call sets to another work object, ordered by motion.
    pub parameter_frames: Vec<ParameterFrames>,
}

impl Program {
    /// An empty program of `dialect` over `files`.
    pub fn new(dialect: crate::dialect::DialectRef, files: Vec<SourceFile>) -> Program {
        Program {
            dialect,
            files,
            motions: Vec::new(),
            frames: Vec::new(),
            tools: Vec::new(),
            not_understood: Vec::new(),
            parameter_frames: Vec::new(),
        }
    }

    /// The frame per call of motion `motion`, when the calls reaching it pass different work
    /// objects ([`Program::parameter_frames`]).
    pub fn parameter_frames_of(&self, motion: usize) -> Option<&ParameterFrames> {
        self.parameter_frames
            .binary_search_by_key(&motion, |p| p.motion)
            .ok()
            .map(|k| &self.parameter_frames[k])
    }

    /// One call of a [`ParameterFrames`] as messages name it: `wA at m.mod:9` (`wobj0` for
    /// the robot base frame).
    pub fn call_site(&self, call: &CallFrame) -> String {
        let frame = call.frame.as_ref().map_or("wobj0", |f| f.name.as_str());
        let file = self.files.get(call.file).map_or("", |f| f.name.as_str());
        format!("{frame} at {file}:{}", call.line)
    }

    /// The calls of `calls` as [`Program::call_site`] names them, comma-separated.
    pub fn call_sites<'a>(&self, calls: impl IntoIterator<Item = &'a CallFrame>) -> String {
        calls
            .into_iter()
            .map(|c| self.call_site(c))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The frame the checked path takes motion `motion` in: its own, or for a frame each call
    /// sets, that of the first call (where the path follows the routine).
    pub fn checked_frame(&self, motion: usize) -> Option<&Option<FrameRef>> {
        match self.parameter_frames_of(motion) {
            Some(p) => p.calls.first().map(|c| &c.frame),
            None => self.motions.get(motion).map(|m| &m.frame),
        }
    }

    /// Gives back the spare capacity the readers' growing lists left (a list grown by
    /// doubling holds up to twice its length): the model of a 100,000-motion program is kept
    /// for the whole run.
    pub fn shrink_to_fit(&mut self) {
        self.motions.shrink_to_fit();
        self.frames.shrink_to_fit();
        self.tools.shrink_to_fit();
        self.not_understood.shrink_to_fit();
        self.parameter_frames.shrink_to_fit();
    }

    /// The location of a motion's line, for messages.
    pub fn motion_location(&self, motion: &Motion) -> Location {
        self.line_location(motion.file, motion.line)
    }

    /// The location `file:line:1`.
    pub fn line_location(&self, file: usize, line: usize) -> Location {
        Location {
            file: self
                .files
                .get(file)
                .map(|f| f.name.clone())
                .unwrap_or_default(),
            line,
            column: 1,
        }
    }

    /// The location of a span.
    pub fn span_location(&self, span: &Span) -> Location {
        Location {
            file: self
                .files
                .get(span.file())
                .map(|f| f.name.clone())
                .unwrap_or_default(),
            line: span.line(),
            column: span.col_start(),
        }
    }

    /// The frame names the motions use, in first-use order, without repeats.
    pub fn used_frames(&self) -> Vec<&FrameRef> {
        let mut out: Vec<&FrameRef> = Vec::new();
        for m in &self.motions {
            if let Some(f) = &m.frame
                && !out.iter().any(|o| o == &f)
            {
                out.push(f);
            }
        }
        out
    }
}
