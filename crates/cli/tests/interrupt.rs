//! SIGINT and SIGTERM during `robocal regenerate`: the output set is all or nothing.
//!
//! A run that rewrites `--out` with a larger set is signalled the moment its temporary
//! directory appears beside `--out` (it is writing the set then), or at a fixed time while it
//! is still computing. The signal can land anywhere in the write, or after it when the run
//! was faster than the poll, so the test asserts only what must hold in every interleaving:
//! nothing but `--out` is left beside it, and `--out` holds exactly the set it held before or
//! exactly the complete new set.
#![cfg(unix)]
#![allow(clippy::unwrap_used)]

use crate::common;

use std::collections::BTreeMap;
use std::os::unix::process::ExitStatusExt as _;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{TempDir, entries, robocal, s};

const START: &str = "0,-20,-60,10,-50,20";

/// A joint move to the pose at START and a linear move of about 210 mm (indy7, flange).
const PATH: &str = "x,y,z,u,v,w,move\n\
678.3072696106265,-153.39075228567071,608.4012610495861,146.40264419392494,40.71677707337082,144.35393854566834,J\n\
645.3058855695996,54.466501165117464,619.215852104524,148.77433973624915,34.58269531047446,158.88446608426915,L\n";

/// The step of the set already in `--out` (small) and of the one that replaces it (large:
/// about 21,000 samples, some megabytes of output, so writing it takes a while).
const OLD_STEP_MM: &str = "1";
const NEW_STEP_MM: &str = "0.01";

/// Every file of a directory by name (hidden ones included) with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    entries(dir)
        .into_iter()
        .map(|name| {
            let bytes = std::fs::read(dir.join(&name)).unwrap();
            (name, bytes)
        })
        .collect()
}

fn regenerate_args<'a>(path: &'a str, out: &'a str, step_mm: &'a str) -> Vec<&'a str> {
    vec![
        "regenerate",
        "--robot",
        "indy7",
        "--path",
        path,
        "--start-joints",
        START,
        "--step-mm",
        step_mm,
        "--quiet",
        "--out",
        out,
    ]
}

/// When to send the signal.
#[derive(Debug, Clone, Copy)]
enum When {
    /// As soon as a temporary entry of the run appears beside `--out`.
    Writing,
    /// After this long (the run is still following the path then).
    After(Duration),
}

/// Starts the run that replaces `out`, signals it (`kill -s SIGNAL`), waits for it and
/// returns whether the signal was sent while a temporary entry existed, and how it ended.
fn interrupted_run(path: &Path, out: &Path, signal: &str, when: When) -> (bool, String) {
    let parent = out.parent().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_robocal"))
        .args(regenerate_args(s(path), s(out), NEW_STEP_MM))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let mut during_write = false;
    loop {
        // The child is not reaped before it is signalled, so its pid is still its own.
        if child.try_wait().unwrap().is_some() {
            break;
        }
        let due = match when {
            When::Writing => {
                let temp = entries(parent).iter().any(|n| n.starts_with(".out."));
                during_write = temp;
                temp
            }
            When::After(d) => t0.elapsed() >= d,
        };
        if due {
            let status = Command::new("kill")
                .args(["-s", signal, &child.id().to_string()])
                .status()
                .unwrap();
            assert!(status.success(), "kill -s {signal} failed");
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the run neither finished nor wrote within 60 s"
        );
        std::thread::sleep(Duration::from_micros(100));
    }
    let output = child.wait_with_output().unwrap();
    let status = output.status;
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    // Killed by the signal, or finished (exit 0) before it arrived.
    assert!(
        status.signal().is_some() || status.code() == Some(0),
        "{signal}: unexpected end {status:?}: {stderr}"
    );
    (during_write, format!("{status:?}"))
}

#[test]
fn a_signal_while_writing_leaves_the_old_set_or_the_new_one_and_no_temporary() {
    let inputs = TempDir::new("interrupt-in");
    let path = inputs.file("path.csv", PATH);
    // The complete new set, written without interruption elsewhere.
    let reference = inputs.path("new");
    let (code, _, err) = robocal(&regenerate_args(s(&path), s(&reference), NEW_STEP_MM));
    assert_eq!(code, 0, "{err}");
    let new_set = snapshot(&reference);

    let work = TempDir::new("interrupt-out");
    let out = work.path("out");
    let (code, _, err) = robocal(&regenerate_args(s(&path), s(&out), OLD_STEP_MM));
    assert_eq!(code, 0, "{err}");
    assert_ne!(snapshot(&out), new_set, "the two sets must differ");

    let trials = [
        ("TERM", When::Writing),
        ("INT", When::Writing),
        ("TERM", When::After(Duration::from_millis(150))),
    ];
    for (signal, when) in trials {
        let before = snapshot(&out);
        let (during_write, end) = interrupted_run(&path, &out, signal, when);
        assert_eq!(
            work.entries(),
            ["out"],
            "SIG{signal} ({when:?}, sent while writing: {during_write}, {end}): only --out may \
             be left beside --out"
        );
        let after = snapshot(&out);
        // For `--nocapture`: which interleaving this trial met.
        eprintln!(
            "SIG{signal} {when:?}: sent while writing: {during_write}, {end}, --out holds the {} set",
            if after == new_set { "new" } else { "old" }
        );
        assert!(
            after == before || after == new_set,
            "SIG{signal} ({when:?}, sent while writing: {during_write}, {end}): --out holds \
             neither the set it held before nor the complete new set: {:?}",
            after.keys().collect::<Vec<_>>()
        );
    }
}
