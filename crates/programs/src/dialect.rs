//! The [`Dialect`] trait and how a dialect is chosen for a file.
//!
//! Selection order: the name given (`--dialect`), else the file extension (any case:
//! `.script`/`.urscript` URScript, `.src`/`.dat` KUKA KRL, `.mod`/`.modx`/`.prg` ABB RAPID,
//! `.ls` Fanuc), else the content ([`Dialect::detect`]); a file that matches none is an error.

use std::path::Path;

use nalgebra::Isometry3;

use crate::error::{ProgramError, Result};
use crate::export::Export;
use crate::model::{MAX_FILE_BYTES, Program, SourceFile};
use crate::path::PathMotion;

/// One controller language: everything that differs between robot languages (reading,
/// writing back, the neutral export, configuration data, the controller's notation) is
/// behind this trait, so that a new language is one module plus one line in
/// [`all_dialects`].
pub trait Dialect: Sync {
    /// The name used by `--dialect` and printed in `program show` (`urscript`, `krl`, ...).
    fn name(&self) -> &'static str;

    /// Other names `--dialect` and `--to` accept for this dialect (lower case).
    fn aliases(&self) -> &'static [&'static str] {
        &[]
    }

    /// File extensions (lower case, without the dot) that select this dialect.
    fn extensions(&self) -> &'static [&'static str];

    /// Whether the text looks like this dialect (used when the extension says nothing).
    fn detect(&self, text: &[u8]) -> bool;

    /// Read the files that make up the program whose main file is `main` (the main file
    /// first). The default reads `main` alone; KRL also reads the `.dat` beside a `.src`.
    ///
    /// # Errors
    /// A file cannot be read, is too large, or a companion file is missing.
    fn load(&self, main: &Path) -> Result<Vec<SourceFile>> {
        Ok(vec![read_file(main)?])
    }

    /// Parse the files (as returned by [`Dialect::load`]) into a [`Program`].
    ///
    /// # Errors
    /// Malformed numbers, unbalanced brackets, undeclared targets, missing companion files,
    /// with file:line:column.
    fn parse(&self, files: Vec<SourceFile>) -> Result<Program>;

    /// A frame (or tool) pose in this controller's notation, ready to type on the pendant:
    /// KUKA `{X .., Y .., Z .., A .., B .., C ..}`, UR `p[x, y, z, rx, ry, rz]`, ...
    fn notation(&self, pose: &Isometry3<f64>) -> String;

    /// Whose notation [`Dialect::notation`] is and in which units, for a table of a frame in
    /// every controller's notation (the human report): `("KUKA (BASE_DATA frame)", "mm, deg
    /// (A about Z, B about Y, C about X)")`.
    fn notation_label(&self) -> (&'static str, &'static str);

    /// A neutral program in this language with `motions` (robot base frame) and `tool`
    /// (`flange_from_tcp`), see [`mod@crate::export`]. The default: this dialect has no exporter.
    ///
    /// # Errors
    /// [`ProgramError::InvalidInput`] naming `--to` when there is no exporter; a motion the
    /// language cannot express.
    fn export(
        &self,
        motions: &[PathMotion],
        tool: Option<&Isometry3<f64>>,
        source: &str,
    ) -> Result<Export> {
        let _ = (motions, tool, source);
        Err(ProgramError::InvalidInput {
            field: "--to".into(),
            reason: format!("no exporter for '{}'", self.name()),
        })
    }

    /// What the configuration data printed as `printed` (a
    /// [`crate::model::Configuration::Stated`]) says about the controller joints `q` (rad)
    /// with which a corrected target is reached: one sentence for the target's note. Nothing
    /// is rewritten. The default re-checks nothing.
    fn recheck_configuration(&self, printed: &str, q: &[f64]) -> String {
        let _ = (printed, q);
        "configuration kept as printed (not re-checked)".into()
    }
}

/// Every dialect this crate knows, in detection order.
pub fn all_dialects() -> Vec<&'static dyn Dialect> {
    // One line per dialect module.
    vec![
        &crate::urscript::UrScript,
        &crate::krl::Krl,
        &crate::rapid::Rapid,
        &crate::fanuc::FanucLs,
        &crate::inform::Inform,
    ]
}

/// A dialect as a value: a copyable handle on one of [`all_dialects`], what
/// [`Program::dialect`], `program show --json`'s `dialect`, [`load_program`]'s forced dialect
/// and [`crate::export()`]'s target are. It dereferences to the [`Dialect`], compares and prints
/// by [`Dialect::name`], and parses from a name or alias ([`dialect_by_name`]). There is no
/// enum of dialects: a new one is its module and its line in [`all_dialects`].
#[derive(Clone, Copy)]
pub struct DialectRef(&'static dyn Dialect);

impl DialectRef {
    /// The handle on `dialect`.
    pub const fn new(dialect: &'static dyn Dialect) -> DialectRef {
        DialectRef(dialect)
    }

    /// The dialect's name ([`Dialect::name`]): `urscript`, `krl`, ...
    pub fn name(self) -> &'static str {
        self.0.name()
    }

    /// The dialect itself.
    pub fn get(self) -> &'static dyn Dialect {
        self.0
    }

    /// Every dialect ([`all_dialects`]), as handles.
    pub fn all() -> Vec<DialectRef> {
        all_dialects().into_iter().map(DialectRef).collect()
    }
}

impl std::ops::Deref for DialectRef {
    type Target = dyn Dialect;
    fn deref(&self) -> &(dyn Dialect + 'static) {
        self.0
    }
}

impl PartialEq for DialectRef {
    fn eq(&self, other: &DialectRef) -> bool {
        self.name() == other.name()
    }
}

impl Eq for DialectRef {}

/// A dialect equals its name (`program.dialect == "krl"`); aliases are not names.
impl PartialEq<&str> for DialectRef {
    fn eq(&self, other: &&str) -> bool {
        self.name() == *other
    }
}

impl std::fmt::Debug for DialectRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "DialectRef({})", self.name())
    }
}

impl std::fmt::Display for DialectRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for DialectRef {
    type Err = ProgramError;
    fn from_str(name: &str) -> Result<DialectRef> {
        dialect_by_name(name)
    }
}

impl serde::Serialize for DialectRef {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// A pose in one controller's notation.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Notation {
    /// The controller and the kind of frame (`KUKA (BASE_DATA frame)`).
    pub controller: &'static str,
    /// The units of `text`.
    pub units: &'static str,
    /// The pose as the controller writes it ([`Dialect::notation`]).
    pub text: String,
}

/// `pose` in the notation of every dialect, in [`all_dialects`] order.
pub fn notations(pose: &Isometry3<f64>) -> Vec<Notation> {
    all_dialects()
        .into_iter()
        .map(|d| {
            let (controller, units) = d.notation_label();
            Notation {
                controller,
                units,
                text: d.notation(pose),
            }
        })
        .collect()
}

/// The dialect called `name` (case-insensitive; the aliases of [`Dialect::aliases`], such as
/// `kuka` or `ur`, accepted).
///
/// # Errors
/// [`ProgramError::UnknownDialect`] listing the known names.
pub fn dialect_by_name(name: &str) -> Result<DialectRef> {
    let n = name.trim().to_ascii_lowercase();
    DialectRef::all()
        .into_iter()
        .find(|d| d.name() == n || d.aliases().contains(&n.as_str()))
        .ok_or_else(|| ProgramError::UnknownDialect {
            file: "--dialect".into(),
            reason: format!("unknown dialect '{name}' (known: {})", known_names()),
        })
}

/// The names of every dialect, comma-separated, for messages.
pub fn known_names() -> String {
    all_dialects()
        .iter()
        .map(|d| d.name())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Choose the dialect for `path`: `forced` (a `--dialect` value), else the extension, else
/// the content (`content` is the file's bytes when already read).
///
/// # Errors
/// [`ProgramError::UnknownDialect`] when nothing matches.
pub fn select_dialect(
    path: &Path,
    forced: Option<DialectRef>,
    content: Option<&[u8]>,
) -> Result<DialectRef> {
    if let Some(dialect) = forced {
        return Ok(dialect);
    }
    if let Some(ext) = path.extension().and_then(|e| e.to_str()) {
        let ext = ext.to_ascii_lowercase();
        if let Some(d) = DialectRef::all()
            .into_iter()
            .find(|d| d.extensions().contains(&ext.as_str()))
        {
            return Ok(d);
        }
    }
    if let Some(text) = content
        && let Some(d) = DialectRef::all().into_iter().find(|d| d.detect(text))
    {
        return Ok(d);
    }
    Err(ProgramError::UnknownDialect {
        file: path.display().to_string(),
        reason: format!(
            "neither the extension nor the content says which robot language this is; \
             give --dialect ({})",
            known_names()
        ),
    })
}

/// Read one file, bounded by [`MAX_FILE_BYTES`].
///
/// # Errors
/// [`ProgramError::Io`].
pub fn read_file(path: &Path) -> Result<SourceFile> {
    let name = path.display().to_string();
    let meta = std::fs::metadata(path).map_err(|e| ProgramError::Io {
        file: name.clone(),
        reason: e.to_string(),
    })?;
    if meta.len() > MAX_FILE_BYTES as u64 {
        return Err(ProgramError::Io {
            file: name,
            reason: format!(
                "{} bytes is more than the {} bytes a program file may have",
                meta.len(),
                MAX_FILE_BYTES
            ),
        });
    }
    let bytes = std::fs::read(path).map_err(|e| ProgramError::Io {
        file: name.clone(),
        reason: e.to_string(),
    })?;
    Ok(SourceFile::new(name, bytes))
}

/// Read and parse the program whose main file is `path`, choosing the dialect as
/// [`select_dialect`] does.
///
/// # Errors
/// As [`select_dialect`], [`Dialect::load`], [`crate::limits::check_files`] and
/// [`Dialect::parse`].
pub fn load_program(path: &Path, forced: Option<DialectRef>) -> Result<Program> {
    let dialect = match select_dialect(path, forced, None) {
        Ok(d) => d,
        Err(e) => {
            let first = read_file(path)?;
            match select_dialect(path, forced, Some(&first.bytes)) {
                Ok(d) => d,
                Err(_) => return Err(e),
            }
        }
    };
    let files = dialect.load(path)?;
    crate::limits::check_files(&files)?;
    let mut program = dialect.parse(files)?;
    program.shrink_to_fit();
    Ok(program)
}

/// Parse in-memory files with the named dialect (the main file first).
///
/// # Errors
/// As [`dialect_by_name`], [`crate::limits::check_files`] and [`Dialect::parse`].
pub fn parse_program(dialect: &str, files: Vec<SourceFile>) -> Result<Program> {
    let dialect = dialect_by_name(dialect)?;
    crate::limits::check_files(&files)?;
    let mut program = dialect.parse(files)?;
    program.shrink_to_fit();
    Ok(program)
}
