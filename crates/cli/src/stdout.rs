//! Standard output as a fallible writer. Everything the tool prints goes through `out!` and
//! `outln!` (or [`write_with`]), which return a [`StdoutError`] instead of panicking as
//! `print!` does; it travels up the error chain like any other error, and `main` turns it
//! into the exit status: quiet success on a closed pipe (`robocal ... | head -1`: the reader
//! has what it wanted), an error naming stdout otherwise (a full device).

use std::fmt;
use std::io::{self, Write as _};

/// A write to standard output that failed.
#[derive(Debug)]
pub(crate) struct StdoutError(pub io::Error);

impl StdoutError {
    /// Whether the reader closed the pipe (`EPIPE`): the run ends quietly, exit 0.
    pub(crate) fn is_closed_pipe(&self) -> bool {
        self.0.kind() == io::ErrorKind::BrokenPipe
    }
}

impl fmt::Display for StdoutError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "writing to stdout: {}", self.0)
    }
}

impl std::error::Error for StdoutError {}

/// Writes `args` to stdout (what `out!` expands to).
///
/// # Errors
/// The write failed.
pub(crate) fn write(args: fmt::Arguments<'_>) -> Result<(), StdoutError> {
    io::stdout().lock().write_fmt(args).map_err(StdoutError)
}

/// Writes `args` and a newline to stdout (what `outln!` expands to).
///
/// # Errors
/// The write failed.
pub(crate) fn write_line(args: fmt::Arguments<'_>) -> Result<(), StdoutError> {
    let mut lock = io::stdout().lock();
    lock.write_fmt(args)
        .and_then(|()| lock.write_all(b"\n"))
        .map_err(StdoutError)
}

/// Runs `f` on a buffered, locked stdout and flushes it, for output written piece by piece
/// (a table of many lines).
///
/// # Errors
/// A write or the flush failed.
pub(crate) fn write_with(
    f: impl FnOnce(&mut dyn io::Write) -> io::Result<()>,
) -> Result<(), StdoutError> {
    let mut out = io::BufWriter::new(io::stdout().lock());
    f(&mut out).and_then(|()| out.flush()).map_err(StdoutError)
}

/// Flushes stdout at the end of a run.
///
/// # Errors
/// The flush failed.
pub(crate) fn flush() -> Result<(), StdoutError> {
    io::stdout().flush().map_err(StdoutError)
}

/// `print!` that returns `Result<(), StdoutError>` instead of panicking when stdout fails.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::stdout::write(format_args!($($arg)*))
    };
}

/// `println!` that returns `Result<(), StdoutError>` instead of panicking when stdout fails.
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::stdout::write_line(format_args!($($arg)*))
    };
}
