//! Output that cannot be written: a reader that closes the pipe early (`robocal ... | head`)
//! ends the run quietly with exit 0; a full device is an error that names stdout (exit 2).
//! Neither panics with a backtrace.
#![allow(clippy::unwrap_used)]

use crate::common;
use common::{TempDir, s};

use std::io::Read;
use std::process::{Command, Stdio};

/// A URScript program with `n` linear moves: its `program show --json` is far larger than a
/// pipe's buffer, so the writer meets the closed pipe.
fn big_program(n: usize) -> String {
    let mut text = String::from("def big():\n");
    for k in 0..n {
        let x = 0.3 + 1e-5 * k as f64;
        text.push_str(&format!(
            "  movel(p[{x:.6}, 0.1, 0.4, 3.14159, 0, 0], a=1.2, v=0.25)\n"
        ));
    }
    text.push_str("end\n");
    text
}

#[test]
fn a_closed_pipe_ends_the_run_quietly() {
    let dir = TempDir::new("closed-pipe");
    let file = dir.path("big.script");
    std::fs::write(&file, big_program(20_000)).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_robocal"))
        .args(["program", "show", "--program", s(&file), "--json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Read a little, as `head -c 100` would, then close the pipe.
    let mut stdout = child.stdout.take().unwrap();
    let mut first = [0u8; 100];
    stdout.read_exact(&mut first).unwrap();
    drop(stdout);
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(0), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.is_empty(), "nothing on stderr: {err}");
}

#[test]
fn a_closed_pipe_ends_a_table_written_piece_by_piece_quietly() {
    let dir = TempDir::new("closed-pipe-table");
    let file = dir.path("big.script");
    std::fs::write(&file, big_program(20_000)).unwrap();
    // The table of `program show` is written line by line through a buffer, not in one print.
    let mut child = Command::new(env!("CARGO_BIN_EXE_robocal"))
        .args(["program", "show", "--program", s(&file)])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = child.stdout.take().unwrap();
    let mut first = [0u8; 100];
    stdout.read_exact(&mut first).unwrap();
    drop(stdout);
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    assert!(String::from_utf8_lossy(&first).starts_with("urscript program: "));
    assert_eq!(status.code(), Some(0), "{err}");
    assert!(err.is_empty(), "nothing on stderr: {err}");
}

#[test]
fn a_full_device_is_an_error_naming_stdout() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        eprintln!("no /dev/full here; skipped");
        return;
    };
    let out = Command::new(env!("CARGO_BIN_EXE_robocal"))
        .args(["fk", "--robot", "indy7", "--joints", "0,0,0,0,0,0"])
        .stdout(Stdio::from(full))
        .output()
        .unwrap();
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("error: writing to stdout"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}
